# Over 450 lines: the paper's three experiments and their shared held-out data, to be read beside the paper's Section 5.
"""The paper's experiments: held-out data, Table 1, Table 2 and the timings, and :func:`run_paper`."""

from __future__ import annotations

import itertools
import math
import os
import statistics
import subprocess  # runs this package's own command line with fixed arguments, no shell  # nosec B404
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.evaluation.reproduction.figures import group_figure
from robocodraw.planning import Solver

#: The paper's Table 1: mean cycle loss per input domain (face, avatar, real facial area, avatar facial area).
PAPER_TABLE1 = {"CycleGAN": (0.0355, 0.0167, 0.2620, 0.3298), "AvatarGAN": (0.0367, 0.0252, 0.0329, 0.0252)}
#: The paper's Table 2: improvement over greedy (%) for G1..G5 and the average.
PAPER_TABLE2 = {
    Solver.GREEDY_2OPT: (16.4, 20.2, 5.5, 8.8, 9.8, 12.1),
    Solver.GREEDY_LK: (16.9, 22.5, 14.7, 11.0, 10.3, 15.1),
    Solver.RKGA_2OPT: (18.0, 22.5, 19.8, 12.2, 11.3, 16.8),
    Solver.RKGA_LK: (19.1, 22.9, 20.4, 12.4, 11.9, 17.3),
}
PAPER_STROKES = 74
PAPER_COMPUTE_S = 9.9
PAPER_DRAWING_S = 43.2
#: Solvers compared with greedy in Table 2; the randomised ones run once per trial seed.
TABLE2_SOLVERS = (Solver.GREEDY_2OPT, Solver.GREEDY_LK, Solver.RKGA_2OPT, Solver.RKGA_LK, Solver.AUTO, Solver.LKH)
RANDOMISED = frozenset({Solver.RKGA_2OPT, Solver.RKGA_LK, Solver.AUTO, Solver.LKH})
LABELS = {
    Solver.GREEDY: "Greedy",
    Solver.GREEDY_2OPT: "Greedy w/ 2-opt",
    Solver.GREEDY_LK: "Greedy w/ 2-opt, LK",
    Solver.RKGA_2OPT: "RKGA w/ 2-opt",
    Solver.RKGA_LK: "RKGA w/ 2-opt, LK",
    Solver.AUTO: "auto (sparse engine, default)",
    Solver.LKH: "LKH-3 (elkai, optional)",
}
DOMAINS = ("face", "avatar", "real_facial_area", "avatar_facial_area")
COMPUTE_STAGES = ("align", "avatar", "contours", "strokes", "plan", "program")


@dataclass(frozen=True)
class PaperConfig:
    """What ``robocodraw bench paper`` measures.

    Attributes
    ----------
    faces : Path
        Folder of face photos; the AvatarGAN model's recorded test people are used from it.
    model : Path or None
        AvatarGAN model or run folder (None: the shipped model).
    cyclegan : Path or None
        CycleGAN model or run folder for Table 1 (None: that row is reported missing).
    avatars : Path or None
        Avatars not used in training, for Table 1 (None: ``n_avatars`` fresh ones are rendered
        with ``avatar_seed``, a seed the training set does not use).
    trials : int
        Seeds per group for the randomised planners (the paper: 10).
    groups : int
        Avatar groups (the paper: 5).
    target_strokes : int
        Wanted strokes per group (the paper: 74 on average).
    max_people : int or None
        Use at most this many held-out people (None: all).
    timing_photos : int
        Photos timed in the warm process.
    cold_runs : int
        Cold ``robocodraw draw`` processes timed.
    prime : bool
        Run one untimed ``robocodraw draw`` process before the timed cold ones.
    exact_time_limit : float
        Seconds for the exact MILP per group; unproved groups fall back to a lower bound.
    n_avatars : int
        Avatars rendered for Table 1 when ``avatars`` is None.
    avatar_seed : int
        Seed of those avatars.
    """

    faces: Path
    model: Path | None = None
    cyclegan: Path | None = None
    avatars: Path | None = None
    trials: int = 10
    groups: int = 5
    target_strokes: int = PAPER_STROKES
    max_people: int | None = None
    timing_photos: int = 5
    cold_runs: int = 2
    prime: bool = True
    exact_time_limit: float = 60.0
    n_avatars: int = 100
    avatar_seed: int = 2020

    def __post_init__(self) -> None:
        for name in ("trials", "groups", "target_strokes", "timing_photos", "cold_runs", "n_avatars"):
            if getattr(self, name) < 1:
                raise RobocodrawError(f"{name.replace('_', '-')} must be at least 1, got {getattr(self, name)}")
        if not self.exact_time_limit > 0:
            raise RobocodrawError(f"exact time limit must be positive, got {self.exact_time_limit}")

    def quick(self) -> PaperConfig:
        """A few photos, groups and trials: the same report in well under a minute."""
        return replace(self, trials=1, groups=2, target_strokes=40, max_people=min(self.max_people or 3, 3), timing_photos=1,
                       cold_runs=1, prime=False, exact_time_limit=1.0, n_avatars=4)


# ----------------------------------------------------------------------------- held-out data


@dataclass
class HeldOut:
    """Held-out people of a model: one aligned frame and one photo file per person."""

    people: list[str]
    frames: np.ndarray
    paths: list[Path]
    recorded: bool


def held_out(faces: str | Path, test_people: Sequence[str], max_people: int | None = None) -> HeldOut:
    """The first photo (sorted) of each held-out person in ``faces``, aligned.

    When none of ``test_people`` is in ``faces`` (or the model records none), every person is
    used and ``recorded`` is False.
    """
    from robocodraw.face.align import AlignConfig
    from robocodraw.style.data import align_photos, list_images, person_id

    root = Path(faces)
    paths = list_images(root, "face photo")
    first: dict[str, Path] = {}
    for path in paths:
        if person_id(path, root) in test_people:
            first.setdefault(person_id(path, root), path)
    recorded = bool(first)
    if not recorded:
        for path in paths:
            first.setdefault(person_id(path, root), path)
    people = sorted(first)[:max_people]
    frames, kept = align_photos([first[p] for p in people], AlignConfig())
    keep = set(kept)
    people = [p for p in people if first[p] in keep]
    return HeldOut(people, frames, [first[p] for p in people], recorded)


def render_held_out_avatars(n: int, seed: int, size: int = 256) -> np.ndarray:
    """``n`` fresh random avatars (py-avataaars), gray, ``(n, size, size)`` uint8."""
    from robocodraw.style.avatars import render_avatar, sample_avatar

    rng = np.random.default_rng(seed)
    return np.stack([render_avatar(sample_avatar(rng), size) for _ in range(n)])


# ----------------------------------------------------------------------------- Table 1


@dataclass
class ModelRow:
    """One model of Table 1: its cycle losses per domain and its automatic likeness top-1."""

    name: str
    source: str
    steps: int | None
    losses: dict[str, float]
    likeness_top1: float
    paper: tuple[float, ...]


@dataclass
class Table1:
    """The paper's Table 1 rerun; ``missing`` names models that could not be evaluated and why."""

    rows: list[ModelRow]
    people: int
    avatars: int
    size: int
    missing: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def table1(models: dict[str, Path | None], photos: np.ndarray, avatars: np.ndarray,
           people: Sequence[str] = ()) -> Table1:
    """Mean L1 cycle losses (Table 1) and likeness of each model on held-out photos and avatars.

    Parameters
    ----------
    models : dict
        ``{"CycleGAN": path or None, "AvatarGAN": path}``; None marks a model as missing.
    photos, avatars : ndarray of uint8, (N, S, S)
        Aligned held-out photos and avatars not used in training.
    people : sequence of str, optional
        Who the photos show; a model that records other test people gets a note saying how
        many of them it was trained on.
    """
    from robocodraw.evaluation import gan as ev
    from robocodraw.style.torch_generator import load_torch_generator

    rows, missing, notes, size = [], {}, [], 0
    for name, path in models.items():
        if path is None:
            missing[name] = "no model given (pass `cyclegan`, a model folder)" if name == "CycleGAN" else "no model given"
            continue
        g_xy, g_yx = load_torch_generator(path, "xy"), load_torch_generator(path, "yx")
        size = g_xy.size
        recorded = g_xy.info.get("test_people") or []
        seen = sorted(set(people) - set(recorded))
        if recorded and seen:
            notes.append(f"{name} was trained on {len(seen)} of the {len(people)} evaluation people ({', '.join(seen)}).")
        losses = ev.cycle_losses(g_xy, g_yx, photos, avatars)
        top1 = ev.likeness(photos, ev.translate(photos, g_xy)).top1 if len(photos) >= 2 else float("nan")
        rows.append(ModelRow(name, str(path), g_xy.info.get("step", g_xy.info.get("steps")), asdict(losses), top1, PAPER_TABLE1.get(name, ())))
    return Table1(rows, len(photos), len(avatars), size, missing, notes)


# ----------------------------------------------------------------------------- Table 2


@dataclass
class Sketched:
    """A held-out person's avatar traced into strokes."""

    person: str
    avatar: np.ndarray
    drawing: Drawing


def sketch_avatars(people: Sequence[str], frames: np.ndarray, model) -> tuple[list[Sketched], list[str]]:
    """AvatarGAN -> FDoG -> strokes for each frame; returns the sketches and the people that gave no stroke."""
    from robocodraw.pipeline.sketch import sketch_avatar
    from robocodraw.style import photo_to_avatar

    done, failed = [], []
    for person, frame in zip(people, frames):
        avatar = photo_to_avatar(frame, model)
        try:
            done.append(Sketched(person, avatar, sketch_avatar(avatar, source=f"the avatar of {person}")[1]))
        except RobocodrawError:
            failed.append(person)
    return done, failed


def choose_groups(counts: Sequence[int], n_groups: int, target: int, max_size: int = 6) -> list[list[int]]:
    """Split items (stroke counts) into ``n_groups`` groups whose totals are each close to ``target``.

    Each group is the subset (1 to ``max_size`` items) of the still unused items whose total is
    nearest to ``target`` (ties: fewer items). When the unused items are used up or total less
    than half the target, the group is drawn from all items instead (never repeating a group).
    """
    n = len(counts)
    if n == 0:
        raise RobocodrawError("no avatar gave any stroke: nothing to group")
    chosen: list[tuple[int, ...]] = []

    def nearest(pool: list[int]) -> tuple[int, ...] | None:
        candidates = (c for k in range(1, min(max_size, len(pool)) + 1) for c in itertools.combinations(pool, k)
                      if c not in chosen)
        return min(candidates, key=lambda c: (abs(sum(counts[i] for i in c) - target), len(c)), default=None)

    for _ in range(n_groups):
        unused = [i for i in range(n) if not any(i in g for g in chosen)]
        group = nearest(unused)
        if group is None or sum(counts[i] for i in group) < target / 2:
            group = nearest(list(range(n))) or group
        if group is None:
            raise RobocodrawError(f"{n} avatars cannot make {n_groups} different groups: use more held-out people")
        chosen.append(group)
    return [list(g) for g in chosen]


def tile(drawings: Sequence[Drawing]) -> Drawing:
    """Place drawings in one image, on a grid of ``ceil(sqrt(n))`` columns of equal cells."""
    cols = math.ceil(math.sqrt(len(drawings)))
    rows = math.ceil(len(drawings) / cols)
    cw, ch = max(d.width for d in drawings), max(d.height for d in drawings)
    strokes = []
    for k, d in enumerate(drawings):
        offset = np.array([(k % cols) * cw, (k // cols) * ch], float)
        strokes += [s + offset for s in d.strokes]
    return Drawing(cols * cw, rows * ch, strokes)


@dataclass
class GroupResult:
    """One group of Table 2: its avatars, greedy's cost and the optimum or a lower bound."""

    name: str
    people: list[str]
    strokes: int
    width: int
    height: int
    greedy_cost: float
    greedy_drawing_s: float
    best_cost: float
    optimal: bool
    lower_bound: float
    exact_s: float


@dataclass
class SolverRow:
    """One planner of Table 2, per group: means over trials of improvement, gap, seconds, drawing time."""

    solver: str
    label: str
    trials: int
    improvement: list[float]
    gap: list[float]
    cost: list[float]
    seconds: list[float]
    drawing_s: list[float]
    paper: tuple[float, ...] = ()

    @property
    def mean_improvement(self) -> float:
        return float(np.mean(self.improvement))


@dataclass
class Table2:
    """The paper's Table 2 rerun, plus the optimum and estimated drawing times."""

    groups: list[GroupResult]
    rows: list[SolverRow]
    trials: int
    exact_time_limit: float
    unsketched: list[str] = field(default_factory=list)


def drawing_seconds(plan, board) -> float:
    """Estimated robot seconds of a :class:`robocodraw.planning.Plan` on ``board`` (motion model)."""
    from robocodraw.robot import PlanStrokes, build_program, estimate_time

    strokes = PlanStrokes.from_plan(plan, plan.solver)
    return float(estimate_time(build_program(strokes, board), board.motion).total_s)


def optimum(drawing: Drawing, start_cost: float, time_limit: float) -> tuple[float, bool, float, float]:
    """Exact MILP within ``time_limit`` and the Held–Karp bound: ``(best cost, proved, lower bound, seconds)``."""
    from robocodraw.planning import PlanConfig, drawing_problem, pixel_cost, solve
    from robocodraw.planning.exact import held_karp_bound

    config = PlanConfig()
    problem = drawing_problem(np.array([s[0] for s in drawing.strokes]), np.array([s[-1] for s in drawing.strokes]),
                              (0.0, float(drawing.height)), pixel_cost(config.lift_cost, config.lift_threshold))
    start = time.perf_counter()
    result = solve(problem, Solver.EXACT, time_limit=time_limit)
    seconds = time.perf_counter() - start
    best = min(result.cost, start_cost)
    proved = bool(result.info.get("optimal"))
    bound = best if proved else max(float(result.info.get("lower_bound", 0.0)),
                                     held_karp_bound(problem, best, time_limit=time_limit))
    return best, proved, min(bound, best), seconds


def table2(groups: Sequence[tuple[str, list[str], Drawing]], trials: int, exact_time_limit: float,
           board=None, say: Callable[[str], None] = lambda _: None) -> Table2:
    """Improvement over greedy of each planner on each group (the paper's Table 2).

    Parameters
    ----------
    groups : sequence of (name, people, Drawing)
        The tiled groups.
    trials : int
        Seeds 0..trials-1 for the randomised planners (RKGA, LKH); the greedy-based ones are
        deterministic and run once.
    exact_time_limit : float
        Seconds for the exact MILP per group.
    board : BoardConfig, optional
        Board of the drawing-time estimates (default board).
    """
    from robocodraw.planning import PlanConfig, plan_drawing
    from robocodraw.planning.lkh import lkh_available
    from robocodraw.robot import default_board

    board = board or default_board()
    solvers = [s for s in TABLE2_SOLVERS if s is not Solver.LKH or lkh_available()]
    results, per_solver = [], {s: [] for s in solvers}
    for name, people, drawing in groups:
        greedy = plan_drawing(drawing, Solver.GREEDY, PlanConfig())
        runs: dict[Solver, list] = {}
        for solver in solvers:
            seeds = range(trials) if solver in RANDOMISED else range(1)
            runs[solver] = [plan_drawing(drawing, solver, PlanConfig(seed=seed)) for seed in seeds]
        found = min(p.cost for plans in runs.values() for p in plans)
        best, proved, bound, exact_s = optimum(drawing, min(found, greedy.cost), exact_time_limit)
        group = GroupResult(name, list(people), len(drawing), drawing.width, drawing.height, greedy.cost,
                            drawing_seconds(greedy, board), best, proved, bound, exact_s)
        results.append(group)
        for solver, plans in runs.items():
            per_solver[solver].append(plans)
        say(f"{name}: {group.strokes} strokes from {len(people)} avatars; greedy {greedy.cost:.0f} px, "
            f"{'optimum' if proved else 'best'} {best:.0f} px" + ("" if proved else f" (bound {bound:.0f})"))
    rows = []
    for solver, by_group in per_solver.items():
        row = SolverRow(solver.value, LABELS[solver], len(by_group[0]), [], [], [], [], [], PAPER_TABLE2.get(solver, ()))
        for group, plans in zip(results, by_group):
            costs = np.array([p.cost for p in plans])
            row.cost.append(float(costs.mean()))
            row.improvement.append(float(np.mean(100.0 * (group.greedy_cost - costs) / group.greedy_cost)))
            row.gap.append(float(np.mean(100.0 * (costs - group.lower_bound) / group.lower_bound)))
            row.seconds.append(float(np.mean([p.seconds for p in plans])))
            row.drawing_s.append(float(np.mean([drawing_seconds(p, board) for p in plans])))
        rows.append(row)
    return Table2(results, rows, trials, exact_time_limit)


# ----------------------------------------------------------------------------- timings


@dataclass
class Timings:
    """Seconds from photo to robot program, per stage (medians of the warm runs), and cold processes."""

    photos: int
    solver: str
    stage_s: dict[str, float]
    compute_s: list[float]
    cold_wall_s: list[float]
    cold_compute_s: list[float]
    priming_wall_s: float | None
    drawing_s: list[float]
    greedy_drawing_s: list[float]
    strokes: list[int]
    torch_threads: int

    @property
    def warm_s(self) -> float:
        return float(statistics.median(self.compute_s))


def timings(photos: Sequence[Path], model: Path | None, cold_runs: int, work: Path, prime: bool = True,
            say: Callable[[str], None] = lambda _: None) -> Timings:
    """Time :func:`robocodraw.pipeline.draw.draw_photo` (URScript output) warm, and cold ``robocodraw draw`` processes.

    The warm process first draws ``photos[0]`` once untimed (model load, compiled kernels), then
    each photo; a cold run is a fresh ``python -m robocodraw draw`` process on ``photos[0]``, timed
    after one untimed priming process when ``prime`` (it compiles numba's kernels if the code
    changed since their cache was written, as a first run after installing does).
    """
    import torch

    from robocodraw.files import read_json
    from robocodraw.images import load_rgb
    from robocodraw.pipeline.draw import SUMMARY, DrawConfig, draw_photo

    if not photos:
        raise RobocodrawError("no held-out photo to time")
    images = [load_rgb(p) for p in photos]
    work.mkdir(parents=True, exist_ok=True)

    def config(out: Path) -> DrawConfig:
        return DrawConfig(robot=f"urscript:{out / 'robot.urscript'}", model=model, avatar=True, compare=True)  # the paper's GAN included

    draw_photo(images[0], work / "warm-up", config=config(work / "warm-up"))
    summaries = []
    for i, image in enumerate(images):
        out = work / f"warm-{i}"
        summaries.append(draw_photo(image, out, config=config(out)).summary)
        say(f"warm photo {i + 1}/{len(images)}: {summaries[-1]['compute_s']:.2f} s")
    stage_s = {s: float(statistics.median(x["seconds"][s] for x in summaries)) for s in COMPUTE_STAGES}
    cold_wall, cold_compute = [], []
    for i in range(0 if prime else 1, cold_runs + 1):  # run 0 primes the caches (numba's kernels after a code change)
        out = work / f"cold-{i}"
        start = time.perf_counter()
        args = [str(photos[0]), "--out", str(out), "--robot", config(out).robot] + (["--model", str(model)] if model else [])
        done = subprocess.run([sys.executable, "-m", "robocodraw", "-q", "draw", *args],  # no shell, our own program  # nosec B603
                              capture_output=True, text=True)
        cold_wall.append(time.perf_counter() - start)
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["no output"])[-1]
            raise RobocodrawError(f"cold robocodraw draw failed: {last}")
        cold_compute.append(float(read_json(out / SUMMARY, "run summary")["compute_s"]))
        say(f"cold process {i}/{cold_runs}{' (priming)' if i == 0 else ''}: {cold_wall[-1]:.2f} s wall")
    skip = 1 if prime else 0
    return Timings(len(images), summaries[0]["plan"]["solver"], stage_s, [x["compute_s"] for x in summaries],
                   cold_wall[skip:], cold_compute[skip:], cold_wall[0] if prime else None,
                   [x["estimated_drawing_s"]["chosen"] for x in summaries],
                   [x["estimated_drawing_s"]["greedy"] for x in summaries], [x["strokes"] for x in summaries],
                   torch.get_num_threads())


# ----------------------------------------------------------------------------- whole report


@dataclass
class Reproduction:
    """Everything the report shows."""

    config: PaperConfig
    machine: str
    revision: str
    held_out_people: list[str]
    held_out_recorded: bool
    avatar_source: str
    table1: Table1
    table2: Table2
    timings: Timings
    seconds: float
    command: str = "robocodraw bench paper"
    quick: bool = False
    figure: np.ndarray | None = field(default=None, repr=False)
    load_end: float = float("nan")


@contextmanager
def _torch_threads(n: int):
    """Run the block with ``n`` torch threads, then restore the previous count."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def _model_folder(model: Path | None) -> Path:
    from robocodraw.style.inference import default_model_dir

    folder = Path(model) if model else default_model_dir()
    if not folder.exists():
        raise RobocodrawError(f"no AvatarGAN model at {folder}: pass `model`, a model or training-run folder")
    return folder


def run_paper(config: PaperConfig, say: Callable[[str], None] = lambda _: None, quick: bool = False,
              command: str = "robocodraw bench paper") -> Reproduction:
    """Run Table 1, Table 2 and the timings with ``config``; see :class:`PaperConfig`."""
    from robocodraw.machine import git_revision, machine
    from robocodraw.style import load_generator
    from robocodraw.style.data import list_images, load_frames

    start = time.perf_counter()
    line = machine()
    model_dir = _model_folder(config.model)
    avatargan = load_generator(model_dir, "xy")
    data = held_out(config.faces, avatargan.info.get("test_people", []), config.max_people)
    say(f"{len(data.people)} held-out people" + ("" if data.recorded else " (the model records none: every person)"))
    if config.avatars:
        avatars = load_frames(list_images(config.avatars, "avatar")[: config.n_avatars], data.frames.shape[-1])
        source = f"{len(avatars)} avatars from {config.avatars}"
    else:
        avatars = render_held_out_avatars(config.n_avatars, config.avatar_seed, data.frames.shape[-1])
        source = f"{len(avatars)} fresh py-avataaars avatars (seed {config.avatar_seed}; training used its own seed)"
    say(f"held-out data ready after {time.perf_counter() - start:.1f} s")
    with _torch_threads(1):  # untimed: one thread is many times faster on a busy 2-core machine
        t1 = table1({"CycleGAN": config.cyclegan, "AvatarGAN": model_dir}, data.frames, avatars, data.people)
        say(f"Table 1 done after {time.perf_counter() - start:.1f} s")
        for row in t1.rows:
            say(f"Table 1 {row.name}: " + ", ".join(f"{k} {v:.4f}" for k, v in row.losses.items()))

        sketches, failed = sketch_avatars(data.people, data.frames, avatargan)
        say(f"{len(sketches)} avatars sketched after {time.perf_counter() - start:.1f} s")
    picks = choose_groups([len(s.drawing) for s in sketches], config.groups, config.target_strokes)
    groups = [(f"G{g + 1}", [sketches[i].person for i in pick], tile([sketches[i].drawing for i in pick]))
              for g, pick in enumerate(picks)]
    t2 = table2(groups, config.trials, config.exact_time_limit, say=say)
    t2.unsketched = failed
    figure = group_figure([[sketches[i].avatar for i in pick] for pick in picks], [g[2] for g in groups])
    say(f"Table 2 done after {time.perf_counter() - start:.1f} s")

    with tempfile.TemporaryDirectory(prefix="robocodraw-bench-") as tmp:
        t3 = timings(data.paths[: config.timing_photos], config.model, config.cold_runs, Path(tmp), config.prime, say=say)
    return Reproduction(config, line, git_revision(), data.people, data.recorded, source, t1, t2, t3,
                        time.perf_counter() - start, command, quick, figure, os.getloadavg()[0])
