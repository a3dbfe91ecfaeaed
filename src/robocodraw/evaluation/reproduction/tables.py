"""The report: the experiments' tables as markdown, written with their raw numbers and the figure."""

from __future__ import annotations

import math
import statistics
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from robocodraw.evaluation.reproduction.experiments import (
    COMPUTE_STAGES,
    DOMAINS,
    LABELS,
    PAPER_COMPUTE_S,
    PAPER_DRAWING_S,
    PAPER_TABLE1,
    PAPER_TABLE2,
    Reproduction,
    Table1,
    Table2,
    Timings,
)
from robocodraw.evaluation.reproduction.figures import figure_path
from robocodraw.files import write_atomic, write_json


def _shown(path: str | Path) -> str:
    """``path`` relative to the working folder when it lies inside it."""
    resolved = Path(path).resolve()
    try:
        return str(resolved.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _f(value: float, digits: int = 1) -> str:
    return "–" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def _table1_markdown(t1: Table1) -> str:
    head = ("| Method | Face | Avatar | Real facial area | Avatar facial area | likeness top-1 (chance) |\n"
            "|---|---:|---:|---:|---:|---:|\n")
    lines = []
    for row in t1.rows:
        ours = " | ".join(_f(row.losses[d], 4) for d in DOMAINS)
        lines.append(f"| {row.name} (ours, {row.steps} steps) | {ours} | {row.likeness_top1:.0%} ({1 / max(t1.people, 1):.0%}) |")
    for name, why in t1.missing.items():
        lines.append(f"| {name} (ours) | missing: {why} | | | | |")
    for name, values in PAPER_TABLE1.items():
        lines.append(f"| {name} (paper) | " + " | ".join(f"{v:.4f}" for v in values) + " | – |")
    return head + "\n".join(lines) + "".join("\n\n" + note for note in t1.notes)


def _table2_markdown(t2: Table2) -> str:
    names = [g.name for g in t2.groups]
    head = ("| Method | " + " | ".join(names) + " | Avg. | paper Avg. | gap to optimum/bound | est. drawing (s) | solve (s) |\n"
            "|---|" + "---:|" * (len(names) + 5) + "\n")
    lines = []
    for row in t2.rows:
        cells = " | ".join(_f(v) for v in row.improvement)
        paper = _f(row.paper[-1]) if row.paper else "–"
        runs = "" if row.trials > 1 else " ¹"
        lines.append(f"| {row.label}{runs} | {cells} | **{row.mean_improvement:.1f}** | {paper} | {np.mean(row.gap):.2f} % | "
                     f"{np.mean(row.drawing_s):.1f} | {np.mean(row.seconds):.3f} |")
    opt = [100.0 * (g.greedy_cost - g.best_cost) / g.greedy_cost for g in t2.groups]
    opt_gap = np.mean([100.0 * (g.best_cost - g.lower_bound) / g.lower_bound for g in t2.groups])
    proved = sum(g.optimal for g in t2.groups)
    label = ("Optimum (exact MILP, proved)" if proved == len(t2.groups)
             else f"Best known (exact MILP ≤ {t2.exact_time_limit:g} s; optimal on {proved}/{len(t2.groups)})")
    lines.append(f"| {label} | " + " | ".join(_f(v) for v in opt)
                 + f" | **{np.mean(opt):.1f}** | – | {opt_gap:.2f} % | – | {np.mean([g.exact_s for g in t2.groups]):.1f} |")
    greedy_gap = np.mean([100.0 * (g.greedy_cost - g.lower_bound) / g.lower_bound for g in t2.groups])
    greedy = ("| Greedy (baseline) | " + " | ".join("0" for _ in names) + f" | 0 | 0 | {greedy_gap:.2f} % | "
              f"{np.mean([g.greedy_drawing_s for g in t2.groups]):.1f} | – |")
    lines.insert(0, greedy)
    paper = ["", "The paper's Table 2 (improvement over greedy, %):", "",
             "| Method | G1 | G2 | G3 | G4 | G5 | Avg. |", "|---|---:|---:|---:|---:|---:|---:|"]
    paper += [f"| {LABELS[s]} | " + " | ".join(f"{v:.1f}" for v in values) + " |" for s, values in PAPER_TABLE2.items()]
    return head + "\n".join(lines) + "\n" + "\n".join(paper)


def _groups_markdown(t2: Table2) -> str:
    head = ("| Group | avatars (held-out people) | strokes | image (px) | greedy cost (px) | optimum (px) | lower bound (px) | exact MILP (s) |\n"
            "|---|---|---:|---:|---:|---:|---:|---:|\n")
    lines = [f"| {g.name} | {', '.join(g.people)} | {g.strokes} | {g.width}×{g.height} | {g.greedy_cost:.0f} | "
             f"{g.best_cost:.0f}{'' if g.optimal else ' (not proved)'} | {g.lower_bound:.0f} | {g.exact_s:.1f} |"
             for g in t2.groups]
    return head + "\n".join(lines)


def _timings_markdown(t: Timings) -> str:
    head = "| Stage | median (s) |\n|---|---:|\n"
    lines = [f"| {stage} | {t.stage_s[stage]:.3f} |" for stage in COMPUTE_STAGES]
    lines.append(f"| **photo → robot program, warm process** | **{t.warm_s:.2f}** (range {min(t.compute_s):.2f}–{max(t.compute_s):.2f}; "
                 f"target ≤ 2; paper {PAPER_COMPUTE_S}) |")
    lines.append(f"| **cold `robocodraw draw` process, wall** | **{statistics.median(t.cold_wall_s):.2f}** "
                 f"(compute inside it {statistics.median(t.cold_compute_s):.2f}; target ≤ 6) |")
    if t.priming_wall_s is not None:
        lines.append(f"| first `robocodraw draw` process (priming: fills the compiled-kernel cache if stale) | {t.priming_wall_s:.2f} |")
    lines.append(f"| estimated physical drawing, {t.solver} plan | {statistics.median(t.drawing_s):.1f} "
                 f"(greedy plan {statistics.median(t.greedy_drawing_s):.1f}; paper measured {PAPER_DRAWING_S}) |")
    return head + "\n".join(lines)


def reproduction_markdown(rep: Reproduction, figure: str | None = None) -> str:
    """The report as markdown; every number comes from ``rep``."""
    c, t1, t2, t = rep.config, rep.table1, rep.table2, rep.timings
    trials = f"{t2.trials} trials (seeds 0–{t2.trials - 1})" if t2.trials > 1 else "1 trial (seed 0)"
    quick = "\n**Quick mode** (few photos, groups and trials): a smoke test, not the reproduction.\n" if rep.quick else ""
    people = ("the AvatarGAN model's recorded test people (never seen in training)" if rep.held_out_recorded
              else "every person of the folder (the model records no held-out people: some may have been seen in training)")
    groups_caption = (f" (each row of the figure: a group's avatars, then its tiled strokes, which are planned):\n\n![groups]({figure})"
                      if figure else ":")
    return f"""# Reproduction of the paper's experiments

Written by `{rep.command}` at revision {rep.revision} in {rep.seconds:.0f} s on: {rep.machine}
(load average {rep.load_end:.1f} at the end: other work on the machine slows the timings).
Every number below was measured by that command; the paper's numbers are quoted next to them.
{quick}
Held-out data: {len(rep.held_out_people)} photos (one per person) of {people}, from `{c.faces}`;
AvatarGAN: `{_shown(t1.rows[-1].source) if t1.rows else c.model}`{"" if len(t1.rows) < 2 else f"; CycleGAN: `{_shown(t1.rows[0].source)}`"}.

## Table 1: mean cycle-consistency loss on the held-out test sets

Mean L1 distance on [0, 1] intensities between an input and its round trip through both generators, per
input domain: {t1.people} held-out photos and {rep.avatar_source}, at the networks' {t1.size} px. The facial areas are the
fixed facial crop of the aligned frame. Likeness top-1: each held-out photo's avatar matched back to its
photo by Hungarian assignment on image features (an automatic stand-in for the paper's user study, 98 %).

{_table1_markdown(t1)}

## Table 2: path optimisation on groups of avatars

Each group tiles the stroke drawings (AvatarGAN → FDoG → strokes) of several held-out people's avatars
into one image, the avatars chosen so that a group has close to {c.target_strokes} strokes: here
{np.mean([g.strokes for g in t2.groups]):.0f} on average (the paper: 74).
Cost: pen-up travel in pixels plus 30 per pen lift (the paper's fitness), home at the bottom-left corner.
Cells: mean improvement of the path cost over greedy (%), {trials} for the randomised planners.
Gap: mean excess over the proved optimum (or, where the exact MILP ran out of its {t2.exact_time_limit:g} s, over the
larger of its lower bound and the Held–Karp bound). Estimated drawing: the robot motion model on the default
board (drawing 0.25 m across), mean over groups. ¹ deterministic: one run (every seed gives the same path).
{"" if not t2.unsketched else chr(10) + "Avatars that gave no stroke: " + ", ".join(t2.unsketched) + "." + chr(10)}
{_table2_markdown(t2)}

Groups{groups_caption}

{_groups_markdown(t2)}

## Timings: photo to robot program

`draw_photo` with URScript output: per stage, median of {t.photos} held-out photos in one warm process (after one
untimed run that loads the model and compiled kernels); and {len(t.cold_wall_s)} fresh `robocodraw draw` process(es)
on the first photo{" after one priming process" if t.priming_wall_s is not None else ""}, wall time from start to exit.
Torch threads: {t.torch_threads}. Planner: the default (`{t.solver}`); {statistics.median(t.strokes):.0f} strokes per avatar (median).
The drawing time is the motion model's estimate on the default board (no robot here); the paper measured 43.2 s of
physical drawing and 9.9 s of computation over 20 integrated trials.

{_timings_markdown(t)}
"""


def write_reproduction(path: str | Path, rep: Reproduction) -> Path:
    """Write the markdown report to ``path``, its raw numbers to the ``.json`` and the group figure beside it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure = None
    if rep.figure is not None:
        from robocodraw.images import save_gray

        save_gray(figure_path(path), rep.figure)
        figure = figure_path(path).name
    write_atomic(path, reproduction_markdown(rep, figure))
    data = asdict(rep)
    data.pop("figure")
    write_json(path.with_suffix(".json"), _plain(data))
    return path


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float) and math.isnan(value):
        return None
    return value
