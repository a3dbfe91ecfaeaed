"""Planning a drawing: :func:`plan_drawing` orders and orients the strokes; ``plan.json`` files.

The :class:`~robocodraw.drawing.Plan` data type and :func:`~robocodraw.drawing.plan_to_svg` live
in :mod:`robocodraw.drawing`, beside :class:`~robocodraw.drawing.Drawing`, so that the robot stage
reads plans without depending on the optimiser; they are re-exported here.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robocodraw.drawing import Drawing, Plan, plan_to_svg
from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json, write_atomic, write_json
from robocodraw.planning.problem import TransitionCost, drawing_problem, pixel_cost
from robocodraw.planning.rkga import RKGAConfig
from robocodraw.planning.solvers import DEFAULT_SOLVER, Solver, default_time_limit, solve
from robocodraw.planning.sparse import Progress, SparseConfig, memory_needed, radial_cost, solve_sparse
from robocodraw.validation import MAX_COORDINATE_PX, MAX_SEED, finite_float, finite_vector, whole_number

#: Longest solver time limit, seconds (a day).
MAX_TIME_LIMIT_S = 86400.0


@dataclass
class PlanConfig:
    """Settings of :func:`plan_drawing`.

    Attributes
    ----------
    lift_cost : float
        Pixel cost of a pen lift (the paper: 30).
    lift_threshold : float
        Transitions up to this length (pixels) need no lift (the authors' code: 3).
    home : tuple of 2 floats or None
        Pen-up start and end point; ``None`` is the image's bottom-left corner ``(0, H)``.
    seed : int
        Seed of the randomised solvers.
    time_limit : float or None
        Seconds for the solver (``None``: :func:`~robocodraw.planning.solvers.default_time_limit`
        of the number of strokes; ``exact`` 60 s).
    rkga : RKGAConfig
        Parameters of the genetic algorithm.
    sparse : SparseConfig
        Parameters of the sparse engine.
    objective : str
        Name stored in ``plan.json`` for the cost's unit: ``"pixels"`` or, with a time objective,
        ``"time"``.
    """

    lift_cost: float = 30.0
    lift_threshold: float = 3.0
    home: tuple[float, float] | None = None
    seed: int = 0
    time_limit: float | None = None
    rkga: RKGAConfig = field(default_factory=RKGAConfig)
    objective: str = "pixels"
    sparse: SparseConfig = field(default_factory=SparseConfig)

    def __post_init__(self) -> None:
        for name in ("lift_cost", "lift_threshold"):
            setattr(self, name, finite_float(getattr(self, name), name.replace("_", "-"), 0.0, MAX_COORDINATE_PX))
        self.seed = whole_number(self.seed, "seed", 0, MAX_SEED)
        if self.time_limit is not None:
            self.time_limit = finite_float(self.time_limit, "time limit (seconds)", 0.0, MAX_TIME_LIMIT_S, low_open=True)
        if self.home is not None:
            self.home = finite_vector(self.home, "home", 2, MAX_COORDINATE_PX)  # type: ignore[assignment]


#: Bytes per cost-matrix entry of the dense solvers (the matrix and its temporaries).
DENSE_BYTES_PER_ENTRY = 24
#: Bytes per matrix entry of ``lkh`` (an integer matrix written and parsed as text).
LKH_BYTES_PER_ENTRY = 260


def _check_drawing(drawing: Drawing) -> None:
    if not isinstance(drawing, Drawing):
        raise RobocodrawError("plan_drawing needs a Drawing")
    for i, s in enumerate(drawing.strokes):
        if s.size == 0:
            raise RobocodrawError(f"stroke {i} is empty")
        if not np.isfinite(s).all():
            raise RobocodrawError(f"stroke {i} has a NaN or infinite coordinate")


def check_memory(n_strokes: int, solver: Solver) -> None:
    """Refuse a solve whose memory (an upper estimate) exceeds what this machine has available.

    Raises
    ------
    RobocodrawError
        Naming the bytes needed, the bytes available and the largest drawing that fits.
    """
    from robocodraw.machine import available_memory

    n = 2 * n_strokes + 1
    have = available_memory()
    if solver is Solver.SPARSE:
        need, largest = memory_needed(n), (have // memory_needed(1) - 1) // 2
    else:
        per_entry = LKH_BYTES_PER_ENTRY if solver is Solver.LKH else DENSE_BYTES_PER_ENTRY
        need, largest = per_entry * n * n, int((np.sqrt(have / per_entry) - 1) / 2)
    if need > have:
        raise RobocodrawError(f"{n_strokes} strokes need about {need / 2**30:.1f} GB with solver {solver.value}, "
                              f"{have / 2**30:.1f} GB is available (at most about {largest} strokes); "
                              "use the default solver or fewer strokes")


def plan_drawing(
    drawing: Drawing,
    solver: Solver = DEFAULT_SOLVER,
    config: PlanConfig | None = None,
    transition_cost: TransitionCost | None = None,
    progress: Progress | None = None,
) -> Plan:
    """Plan the order and directions of a drawing's strokes.

    Parameters
    ----------
    drawing : Drawing
        Strokes to draw (any number, single points allowed).
    solver : Solver
        Algorithm. ``auto`` (the default): the sparse engine when the cost depends on the pen-up
        distance only (the pixel and time objectives), else ``rkga-lk``.
    config : PlanConfig, optional
        Lift cost and threshold, home, seed, time limit.
    transition_cost : callable, optional
        Replaces the pixel cost: ``f(from_xy (M, 2), to_xy (M, 2)) -> (M,)`` costs of moving from
        one stroke's end to the next one's start (e.g. robot seconds); must be symmetric.
    progress : callable, optional
        ``progress(fraction of the time limit used, current cost)`` during long solves.

    Returns
    -------
    Plan
        The plan; ``lifts`` and ``travel_px`` are always measured in pixels with the config's
        lift threshold.
    """
    config = config or PlanConfig()
    _check_drawing(drawing)
    solver = Solver(solver)
    home = config.home if config.home is not None else (0.0, float(drawing.height))
    k = len(drawing.strokes)
    cost_fn = transition_cost or pixel_cost(config.lift_cost, config.lift_threshold)
    starts = np.array([s[0] for s in drawing.strokes]).reshape(-1, 2)
    ends = np.array([s[-1] for s in drawing.strokes]).reshape(-1, 2)
    points = np.vstack([np.asarray(home, np.float64).reshape(1, 2), np.column_stack([starts, ends]).reshape(-1, 2)])
    radial = radial_cost(cost_fn, points, config.seed) if solver in (Solver.AUTO, Solver.SPARSE) and k else None
    if solver is Solver.SPARSE and k and radial is None:
        raise RobocodrawError("solver sparse needs a transition cost of the pen-up distance only; use rkga-lk")
    engine = Solver.SPARSE if radial is not None else Solver.RKGA_LK if solver is Solver.AUTO else solver
    check_memory(k, engine)
    t0 = time.perf_counter()
    if engine is Solver.SPARSE:
        limit = config.time_limit if config.time_limit is not None else default_time_limit(k + 1)
        points_tour, _ = solve_sparse(points, radial, config.seed, limit, progress, config.sparse)
        entry = points_tour[1::2]
        order = ((entry - 1) // 2).tolist()
        rev = (entry % 2 == 0).tolist()
    else:
        problem = drawing_problem(starts, ends, home, cost_fn)
        result = solve(problem, engine, seed=config.seed, time_limit=config.time_limit, rkga_config=config.rkga,
                       progress=progress)
        if result.info.get("lkh_tour") is False:
            engine = Solver.GREEDY_LK  # LKH had no complete tour within the time limit: greedy + LK's was kept
        tour = result.tour[1:] if k else result.tour[:0]
        order = (problem.citem[tour] - 1).tolist()
        rev = ((tour - problem.item_start[problem.citem[tour]]) == 0).tolist()
    seconds = time.perf_counter() - t0
    plan = Plan(drawing, order, rev, 0.0, 0, 0.0, seconds, engine.value, config.seed, home, config.objective)
    a, b = plan.transitions()
    plan.cost = float(np.asarray(cost_fn(a, b), np.float64).sum()) if len(a) else 0.0
    measure_plan(plan, config.lift_threshold)
    return plan


def measure_plan(plan: Plan, lift_threshold: float) -> None:
    """Set a plan's ``lifts`` (transitions longer than ``lift_threshold``) and ``travel_px``, home legs included."""
    a, b = plan.transitions()
    gaps = np.hypot(*(b - a).T)
    plan.lifts = int((gaps > lift_threshold).sum())
    plan.travel_px = float(gaps.sum())


def save_plan(plan: Plan, out_dir: str | os.PathLike) -> Path:
    """Write ``out_dir/plan.json`` and ``out_dir/plan.svg``; returns the JSON path."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise RobocodrawError(f"{out} exists and is not a folder")
    path = write_json(out / "plan.json", plan.to_dict())
    write_atomic(out / "plan.svg", plan_to_svg(plan))
    return path


def load_plan(path: str | os.PathLike) -> Plan:
    """Read a ``plan.json`` file, or the one in a folder (validated; one-line errors)."""
    path = Path(path)
    if path.is_dir():
        path = path / "plan.json"
    return Plan.from_dict(read_json(path, "plan file"), source=str(path))
