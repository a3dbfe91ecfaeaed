"""Estimated drawing time of a default portrait: the motion of earlier versions against the smooth motion.

Each held-out person's first photo goes through ``rcd.draw`` (in memory, the default UR5 board and
motion model: 0.25 m/s, 1.2 m/s²), once as ``draw`` makes it (part-aware) and once with
``DrawConfig(parts=False)`` (the paper's line stage). Each plan is then timed with the stop-and-go
motion of earlier versions (waypoints every 2 mm, blends ≤ 1 mm, three stops per 15 mm lift) and
with the smooth motion (fitted curves within 0.3 mm, blended 5 mm lifts); the same strokes are also
planned with the time objective (:func:`robocodraw.robot.time_plan.plan_for_time`: seconds of the smooth
motion per transition, pen-down joins priced by their corners) instead of the default length
objective, and with that objective's transition prices alone (as before 2026-12-22). The drawn
line is measured on the simulated pen path: its Hausdorff distance from the planned strokes and how
far from a stroke end the pen comes lower than the lift height. The paper measured 43.2 s of physical drawing per portrait.

Run: ``.venv/bin/python benchmarks/drawing_time.py [--no-write]``; writes the ``drawing-time``
section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, publish, table  # noqa: E402

FACES = Path(__file__).resolve().parent.parent.parent / "shared/data/faces"
PAPER_S = 43.2


def measure(photo, parts: bool) -> dict[str, float]:
    """Seconds of one portrait under each motion and objective, the fidelity of the smooth motion, planning times."""
    import robocodraw as rcd
    from robocodraw.evaluation.motion import motion_fidelity
    from robocodraw.pipeline.draw import DrawConfig
    from robocodraw.planning import DEFAULT_SOLVER, PlanConfig
    from robocodraw.planning.layers import plan_layers
    from robocodraw.robot.board import default_board
    from robocodraw.robot.plan import PlanStrokes
    from robocodraw.robot.program import build_program, estimate_time, stop_and_go_config
    from robocodraw.robot.time_plan import plan_for_time, time_transition_cost

    result = rcd.draw(photo, config=DrawConfig(parts=parts))
    drawing, config = result.plan.drawing, default_board()
    before = stop_and_go_config(config)
    t0 = time.perf_counter()
    by_length = plan_layers(drawing, DEFAULT_SOLVER, config=PlanConfig())
    t1 = time.perf_counter()
    by_time = plan_for_time(drawing, DEFAULT_SOLVER)
    t2 = time.perf_counter()
    by_transition = plan_layers(drawing, DEFAULT_SOLVER, config=PlanConfig(objective="time"),
                                transition_cost=time_transition_cost(drawing.width, drawing.height))
    length_plan, time_plan = PlanStrokes.from_plan(by_length), PlanStrokes.from_plan(by_time)
    smooth = build_program(length_plan, config)
    fidelity = motion_fidelity(smooth, length_plan, config)
    return {
        "old": estimate_time(build_program(length_plan, before), before.motion).total_s,
        "new": estimate_time(smooth, config.motion).total_s,
        "new_time": estimate_time(build_program(time_plan, config), config.motion).total_s,
        "new_transition": estimate_time(build_program(PlanStrokes.from_plan(by_transition), config), config.motion).total_s,
        "hausdorff_mm": 1000 * fidelity.hausdorff_m,
        "low_offset_mm": 1000 * fidelity.low_offset_m,
        "plan_length_s": t1 - t0,
        "plan_time_s": t2 - t1,
        "strokes": len(drawing),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    import robocodraw as rcd
    from robocodraw.evaluation.gan import photos_by_person
    from robocodraw.style.inference import load_default_model

    start = time.time()
    people = load_default_model().info["test_people"]
    rows: dict[bool, list[dict[str, float]]] = {True: [], False: []}
    for _, paths in sorted(photos_by_person(FACES, people).items()):
        photo = rcd.load_photo(sorted(paths)[0])
        for parts in (True, False):
            rows[parts].append(measure(photo, parts))

    def stat(values: list[float]) -> str:
        return f"{np.mean(values):.1f} ({min(values):.1f} – {max(values):.1f})"

    body = []
    for parts, runs in rows.items():
        col = {k: [r[k] for r in runs] for k in runs[0]}
        faster = np.mean([r["new_time"] < r["new"] - 1e-6 for r in runs])
        slower = np.mean([r["new_time"] > r["new"] + 1e-6 for r in runs])
        body.append(
            f"| {'`draw` (part-aware)' if parts else 'the paper’s line stage (`--paper-lines`)'} | {np.mean(col['strokes']):.1f} | "
            f"{stat(col['old'])} | {np.mean(col['new']):.2f} ({min(col['new']):.1f} – {max(col['new']):.1f}) | "
            f"{np.mean(col['new_time']):.2f} ({min(col['new_time']):.1f} – {max(col['new_time']):.1f}) | "
            f"{faster:.0%} / {slower:.0%} | {np.mean(col['new_transition']):.2f} | "
            f"{max(col['hausdorff_mm']):.2f} | {max(col['low_offset_mm']):.3f} | "
            f"{np.mean(col['plan_length_s']):.3f} / {np.mean(col['plan_time_s']):.3f} |"
        )
    parts_new = np.mean([r["new"] for r in rows[True]])
    lines = [
        "## Drawing time of a default portrait (`benchmarks/drawing_time.py`)",
        "",
        f"{machine()}, git {git_revision()}, {time.time() - start:.0f} s. The first photo of each of the "
        f"{len(rows[True])} held-out people, UR5 motion model (0.25 m/s, 1.2 m/s²), the default solver; estimated "
        f"seconds, mean (min – max). The paper measured {PAPER_S} s of physical drawing per portrait.",
        "",
        *table(["drawing", "strokes", "stop-and-go motion (before)", "smooth motion (length objective)",
                "smooth, time objective", "time objective faster / slower than length", "time objective, transition prices only (before)",
                "Hausdorff, mm (max)", "pen low off a stroke end, mm (max)", "planning s, length / time objective"], body),
        "",
        "The time objective (`plan_for_time`, `plan --objective time`) prices lifts by the pen-up distance in the "
        "solver, then refines the order under `time_cost_matrix`, which also prices each pen-down join by the "
        "corner the arm runs through; *transition prices only* is that objective without the refinement.",
        "",
        f"Target: a default portrait in ≤ 30 s: {parts_new:.1f} s, {'met' if parts_new <= 30 else '**not met**'}; "
        f"drawn line within 0.3 mm of the plan: {'met' if max(r['hausdorff_mm'] for v in rows.values() for r in v) <= 0.3 else '**not met**'}.",
    ]
    publish("drawing-time", lines, not args.no_write)


if __name__ == "__main__":
    main()
