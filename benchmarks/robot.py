"""Robot benchmark: time estimates of realistic avatar plans against the paper, and program build speed.

Avatars are rendered offline (py-avataaars), traced with ``robocodraw sketch``, ordered greedily
(nearest end, with flips, from the bottom-left home) and estimated with the motion model at the
UR defaults and at the paper's settings. Run: ``.venv/bin/python benchmarks/robot.py``.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT / "tests"))

from _report import git_revision, machine, write_section  # noqa: E402

from robocodraw.drawing import Drawing  # noqa: E402
from robocodraw.robot.backends import SimBackend  # noqa: E402
from robocodraw.robot.board import PenSettings, default_board  # noqa: E402
from robocodraw.robot.job import new_job, run_job  # noqa: E402
from robocodraw.robot.motion import MotionModel, transition_seconds  # noqa: E402
from robocodraw.robot.plan import PlanStrokes  # noqa: E402
from robocodraw.robot.preview import write_drawing_preview  # noqa: E402
from robocodraw.robot.program import build_program, check_program, estimate_time, stop_and_go_config  # noqa: E402
from robocodraw.robot.urscript import program_to_urscript, rtde_path  # noqa: E402

PAPER_SECONDS = 43.2
N_AVATARS = 8


def sketch_avatars(folder: Path, n: int) -> list[Drawing]:
    """Render ``n`` avatars and trace them with ``robocodraw sketch``."""
    from avatar_fixtures import render_avatar
    from PIL import Image

    drawings = []
    for seed in range(n):
        png = folder / f"avatar{seed}.png"
        Image.fromarray(render_avatar(seed)).save(png)
        subprocess.run([sys.executable, "-m", "robocodraw", "-q", "sketch", str(png), "--out", str(folder / f"s{seed}")], check=True)
        drawings.append(Drawing.load(folder / f"s{seed}" / "strokes.json"))
    return drawings


def greedy_plan(drawing: Drawing) -> PlanStrokes:
    """Nearest-end order with flips from the bottom-left corner (the paper's baseline)."""
    left = list(range(len(drawing.strokes)))
    here = np.array([0.0, drawing.height])
    order, rev = [], []
    while left:
        ends = np.array([[drawing.strokes[i][0], drawing.strokes[i][-1]] for i in left])
        d = np.linalg.norm(ends - here, axis=2)
        k, flip = np.unravel_index(np.argmin(d), d.shape)
        i = left.pop(int(k))
        order.append(i)
        rev.append(bool(flip))
        here = drawing.strokes[i][0 if flip else -1]
    strokes = [drawing.strokes[i][::-1] if r else drawing.strokes[i] for i, r in zip(order, rev)]
    return PlanStrokes(drawing.width, drawing.height, strokes, order, rev, (0.0, float(drawing.height)), "greedy")


def planned(drawing: Drawing, folder: Path) -> PlanStrokes | None:
    """The drawing ordered by ``robocodraw plan --solver lkh`` (None when that command fails)."""
    from robocodraw.robot.plan import load_plan_strokes

    folder.mkdir(parents=True, exist_ok=True)
    drawing.save(folder / "strokes.json")
    done = subprocess.run(
        [sys.executable, "-m", "robocodraw", "-q", "plan", str(folder / "strokes.json"), "--solver", "lkh", "--out", str(folder)],
        capture_output=True,
        text=True,
    )
    return load_plan_strokes(folder) if done.returncode == 0 else None


def grouped(drawings: list[Drawing]) -> Drawing:
    """Four avatars in a 2×2 grid of one 256 px image (as the paper's path-optimisation groups)."""
    strokes = []
    for k, d in enumerate(drawings[:4]):
        offset = np.array([(k % 2) * 128.0, (k // 2) * 128.0])
        strokes += [s * 0.5 + offset for s in d.strokes]
    return Drawing(256, 256, strokes)


def paper_config():
    """The paper's motion: its speeds, waypoints 5 mm apart, 1 mm blends, three stops per 15 mm lift."""
    config = stop_and_go_config(default_board())
    config.motion = MotionModel(draw_speed=0.3, draw_accel=0.4, travel_speed=0.3, travel_accel=0.4, z_speed=0.3, z_accel=0.4, blend_radius_m=0.001)
    config.pen = replace(config.pen, min_spacing_m=0.005)
    return config


def timed(fn, repeat: int = 5) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main() -> None:
    line = machine()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        drawings = sketch_avatars(tmp, N_AVATARS)
        drawings += [grouped(drawings[:4]), grouped(drawings[4:8])]
        names = [f"avatar {i}" for i in range(N_AVATARS)] + ["2×2 group A", "2×2 group B"]
        plans = [(name, greedy_plan(d)) for name, d in zip(names, drawings)]
        rows = []
        default, paper = default_board(), paper_config()
        for (name, plan), drawing in zip(plans, drawings):
            est_default = estimate_time(build_program(plan, default), default.motion)
            est_paper = estimate_time(build_program(plan, paper), paper.motion)
            lkh = planned(drawing, tmp / "plans" / name.replace(" ", "_"))
            lkh_s = f"{estimate_time(build_program(lkh, paper), paper.motion).total_s:.1f}" if lkh else "n/a"
            rows.append(
                f"| {name} | {len(plan.strokes)} | {est_paper.n_lifts} | {est_paper.drawing_m:.2f} | {est_paper.travel_m:.2f} | "
                f"{est_paper.total_s:.1f} ({est_paper.drawing_s:.1f} / {est_paper.travel_s:.1f} / {est_paper.lifts_s:.1f}) | {lkh_s} | "
                f"{est_default.total_s:.1f} ({est_default.drawing_s:.1f} / {est_default.travel_s:.1f} / {est_default.lifts_s:.1f}) |"
            )
        singles = [estimate_time(build_program(p, paper), paper.motion).total_s for _, p in plans[:N_AVATARS]]  # greedy
        big_name, big = plans[-1]
        t_build, program = timed(lambda: build_program(big, default))
        t_check, _ = timed(lambda: check_program(program))
        t_est, _ = timed(lambda: estimate_time(program, default.motion))
        t_script, _ = timed(lambda: program_to_urscript(program))
        t_path, _ = timed(lambda: rtde_path(program).toScriptCode())
        rng = np.random.default_rng(0)
        a, b = rng.uniform(0, 256, (1_000_000, 2)), rng.uniform(0, 256, (1_000_000, 2))
        t_trans, _ = timed(lambda: transition_seconds(a, b, None, default.motion, 0.25 / 256), repeat=3)
        job = new_job(tmp / "job", big, default, "sim")
        sim = SimBackend(default.motion, speed=0)
        t_sim, _ = timed(lambda: run_job(job, sim), repeat=1)
        t_prev, _ = timed(lambda: write_drawing_preview(sim.trace, default.board, tmp / "job"), repeat=1)

    pen, paper_pen, motion = PenSettings(), paper_config().pen, default_board().motion
    body = f"""## robot

`benchmarks/robot.py` at {git_revision()}; {line}.

Plans: {N_AVATARS} py-avataaars avatars traced by `robocodraw sketch` (FDoG defaults), plus two 2×2 groups
of four avatars in one 256 px image (the paper's path-optimisation setting: 74 lines on average there), each
ordered greedily (nearest end with flips from the bottom-left home; the paper's baseline) and by
`robocodraw plan --solver lkh` (pixel objective). Drawing 0.25 m across.
Paper settings (the motion before smooth curves): v = 0.3 m/s, a = 0.4 m/s², waypoints ≥ 5 mm apart, blend 1 mm, each pen
lift {paper_pen.lift_m * 1000:g} mm up, across and down in three stops. UR defaults (the default board): v = 0.25 m/s, a = 1.2 m/s²,
each stroke a smooth curve within {pen.curve_tolerance_m * 1000:g} mm (blends up to {motion.blend_radius_m * 1000:g} mm), lifts of
{pen.lift_m * 1000:g} mm as one blended arc. Both: {pen.depth_m * 1000:g} mm preload, no lift for gaps ≤
{pen.lift_threshold_m * 1000:g} mm, calibration 1.

| plan | strokes | pen lifts | drawn m | pen-up m | greedy, paper settings, s (draw / travel / lifts) | LKH plan, paper settings, s \
| greedy, UR defaults, s (draw / travel / lifts) |
|---|---:|---:|---:|---:|---:|---:|---:|
""" + "\n".join(rows) + f"""

Single avatars, greedy order, paper's settings: mean {np.mean(singles):.1f} s (range {min(singles):.1f}–{max(singles):.1f} s)
against the paper's measured **{PAPER_SECONDS} s** average physical drawing per avatar (20 trials, 18–29
segments per avatar in the authors' extraction). The model has not been fitted to a real arm (no
robot here): set `calibration` in the board file from one timed run. With a = 0.4 m/s² a rest-to-rest
17 mm lift or lower alone takes 0.41 s, so in the paper's motion pen lifts take a third or more of the time of plans with
many short strokes; the default motion (smooth curves, blended lifts) is compared with it on real portraits in
`benchmarks/drawing_time.py`.

Speed ({big_name}, {len(big.strokes)} strokes, {sum(len(m.targets) for m in program.moves)} waypoints; best of 5):
build_program {t_build * 1000:.1f} ms, check_program {t_check * 1000:.1f} ms, estimate_time {t_est * 1000:.1f} ms,
URScript text {t_script * 1000:.1f} ms, ur-rtde Path + toScriptCode {t_path * 1000:.1f} ms;
transition_seconds on 10⁶ pairs {t_trans * 1000:.0f} ms ({t_trans * 1e3:.0f} ns per transition);
simulated run at `--speed 0` with job.json after every stroke {t_sim:.2f} s; GIF + PNG preview {t_prev:.2f} s.
"""
    print(body)
    write_section("robot", body)


if __name__ == "__main__":
    main()
