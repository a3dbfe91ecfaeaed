"""Drawing plans: which stroke to draw when and in which direction, saved as ``plan.json``.

``plan.json`` = ``{"solver", "seed", "seconds", "cost", "lifts", "travel_px", "home": [x, y],
"order": [...], "reversed": [...], "objective", "width", "height", "strokes"}``: ``order`` indexes
the input ``strokes``, ``reversed[i]`` says whether the i-th drawn stroke runs end to start.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape

import numpy as np

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json, write_atomic, write_json
from robocodraw.planning.problem import TransitionCost, drawing_problem, pixel_cost
from robocodraw.planning.rkga import RKGAConfig
from robocodraw.planning.solvers import DEFAULT_SOLVER, Solver, solve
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
        Seconds for the solver (``None``: its own stopping rule; ``exact`` then stops at 60 s).
    rkga : RKGAConfig
        Parameters of the genetic algorithm.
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

    def __post_init__(self) -> None:
        for name in ("lift_cost", "lift_threshold"):
            setattr(self, name, finite_float(getattr(self, name), name.replace("_", "-"), 0.0, MAX_COORDINATE_PX))
        self.seed = whole_number(self.seed, "seed", 0, MAX_SEED)
        if self.time_limit is not None:
            self.time_limit = finite_float(self.time_limit, "time limit (seconds)", 0.0, MAX_TIME_LIMIT_S, low_open=True)
        if self.home is not None:
            self.home = finite_vector(self.home, "home", 2, MAX_COORDINATE_PX)  # type: ignore[assignment]


@dataclass
class Plan:
    """A drawing order with directions, its cost and where it came from.

    Attributes
    ----------
    drawing : Drawing
        The input strokes (unordered, as given).
    order : list of int
        Input stroke indices in drawing order.
    reversed : list of bool
        Per drawn stroke, whether it runs end to start.
    cost : float
        Objective value (pixels with the paper's cost: travel + lift_cost per lift).
    lifts : int
        Transitions longer than the lift threshold, home legs included.
    travel_px : float
        Pen-up travel, home legs included, pixels.
    seconds : float
        Time the solver took.
    solver : str
        Solver name.
    seed : int or None
        Seed used.
    home : tuple of 2 floats
        Start and end point.
    objective : str
        Unit of ``cost``.
    """

    drawing: Drawing
    order: list[int]
    reversed: list[bool]
    cost: float
    lifts: int
    travel_px: float
    seconds: float
    solver: str
    seed: int | None
    home: tuple[float, float]
    objective: str = "pixels"

    def ordered_strokes(self) -> list[np.ndarray]:
        """The strokes in drawing order, each oriented as drawn."""
        return [self.drawing.strokes[i][::-1] if r else self.drawing.strokes[i] for i, r in zip(self.order, self.reversed)]

    def transitions(self) -> tuple[np.ndarray, np.ndarray]:
        """Start and end points of every pen-up transition (home -> first ... last -> home), ``(K + 1, 2)`` each."""
        strokes = self.ordered_strokes()
        home = np.asarray(self.home, float)
        a = np.vstack([home] + [s[-1] for s in strokes])
        b = np.vstack([s[0] for s in strokes] + [home])
        return a, b

    def to_dict(self) -> dict[str, Any]:
        """The ``plan.json`` form (self-contained: it holds the input strokes too)."""
        return {
            "solver": self.solver,
            "seed": self.seed,
            "seconds": round(float(self.seconds), 4),
            "cost": float(self.cost),
            "lifts": int(self.lifts),
            "travel_px": float(self.travel_px),
            "home": [float(self.home[0]), float(self.home[1])],
            "order": [int(i) for i in self.order],
            "reversed": [bool(r) for r in self.reversed],
            "objective": self.objective,
            **self.drawing.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "plan") -> "Plan":
        """Read the ``plan.json`` form, checking every field (one-line :class:`RobocodrawError`)."""
        drawing = Drawing.from_dict(data, source=source)
        for key in ("order", "reversed", "home"):
            if key not in data:
                raise RobocodrawError(f"{source}: missing field '{key}' (not a plan.json? run robocodraw plan)")
        order, rev, home = data["order"], data["reversed"], data["home"]
        n = len(drawing.strokes)
        if not isinstance(order, list) or not all(isinstance(i, int) and not isinstance(i, bool) for i in order):
            raise RobocodrawError(f"{source}: 'order' must be a list of stroke indices")
        if sorted(order) != list(range(n)):
            raise RobocodrawError(f"{source}: 'order' must list every one of the {n} strokes exactly once")
        if not isinstance(rev, list) or len(rev) != n or not all(isinstance(r, bool) for r in rev):
            raise RobocodrawError(f"{source}: 'reversed' must be {n} booleans")
        home = finite_vector(home, f"{source}: 'home'", 2, MAX_COORDINATE_PX)
        numbers = {key: finite_float(data.get(key, 0.0), f"{source}: {key}", 0.0) for key in ("cost", "travel_px", "seconds")}
        lifts = whole_number(data.get("lifts", 0), f"{source}: lifts", 0)
        seed = data.get("seed")
        if seed is not None:
            seed = whole_number(seed, f"{source}: seed")
        return cls(drawing, list(order), list(rev), numbers["cost"], lifts, numbers["travel_px"], numbers["seconds"],
                   str(data.get("solver", "")), seed, (home[0], home[1]), str(data.get("objective", "pixels")))


MAX_STROKES = 4000  # the cost matrix has (2K + 1)^2 entries: 0.5 GB at 4000 strokes


def _check_drawing(drawing: Drawing) -> None:
    if not isinstance(drawing, Drawing):
        raise RobocodrawError("plan_drawing needs a Drawing")
    if len(drawing.strokes) > MAX_STROKES:
        raise RobocodrawError(f"{len(drawing.strokes)} strokes is more than the planner takes ({MAX_STROKES}); "
                              "simplify the drawing (fewer, longer strokes)")
    for i, s in enumerate(drawing.strokes):
        if s.size == 0:
            raise RobocodrawError(f"stroke {i} is empty")
        if not np.isfinite(s).all():
            raise RobocodrawError(f"stroke {i} has a NaN or infinite coordinate")


def plan_drawing(
    drawing: Drawing,
    solver: Solver = DEFAULT_SOLVER,
    config: PlanConfig | None = None,
    transition_cost: TransitionCost | None = None,
) -> Plan:
    """Plan the order and directions of a drawing's strokes.

    Parameters
    ----------
    drawing : Drawing
        Strokes to draw (any number, single points allowed).
    solver : Solver
        Algorithm (default: the paper's RKGA with 2-opt and Lin–Kernighan).
    config : PlanConfig, optional
        Lift cost and threshold, home, seed, time limit.
    transition_cost : callable, optional
        Replaces the pixel cost: ``f(from_xy (M, 2), to_xy (M, 2)) -> (M,)`` costs of moving from
        one stroke's end to the next one's start (e.g. robot seconds); must be symmetric.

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
    problem = drawing_problem(starts, ends, home, cost_fn)
    result = solve(problem, solver, seed=config.seed, time_limit=config.time_limit, rkga_config=config.rkga)
    tour = result.tour[1:] if k else result.tour[:0]
    order = (problem.citem[tour] - 1).tolist()
    rev = ((tour - problem.item_start[problem.citem[tour]]) == 0).tolist()
    plan = Plan(drawing, order, rev, result.cost, 0, 0.0, result.seconds, solver.value, config.seed, home,
                config.objective)
    a, b = plan.transitions()
    d = np.hypot(*(b - a).T)
    plan.lifts = int((d > config.lift_threshold).sum())
    plan.travel_px = float(d.sum())
    return plan


def time_transition_cost(width: int, height: int) -> TransitionCost:
    """Robot seconds per transition (lift, travel, lower) from :mod:`robocodraw.robot.motion` with the
    default board, layout and pen."""
    from robocodraw.robot.board import default_board
    from robocodraw.robot.motion import transition_seconds

    board = default_board()
    px_to_m = board.layout.size_m / max(width, height)

    def cost(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return transition_seconds(a, b, None, board.motion, px_to_m, board.pen.lift_m, board.pen.depth_m,
                                  board.pen.lift_threshold_m)

    return cost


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


def plan_to_svg(plan: Plan) -> str:
    """SVG of the plan: strokes in black, pen-up travel dashed red, drawn strokes numbered from 1."""
    w, h = plan.drawing.width, plan.drawing.height
    sw = max(w, h) / 400.0
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">',
        f"<title>{escape(plan.solver)} plan: cost {plan.cost:.1f}, {plan.lifts} lifts, "
        f"{plan.travel_px:.1f} px pen-up travel</title>",
        '<rect width="100%" height="100%" fill="white"/>',
        f'<g fill="none" stroke="black" stroke-width="{2 * sw:.3g}" stroke-linecap="round" stroke-linejoin="round">',
    ]
    strokes = plan.ordered_strokes()
    for s in strokes:
        if len(s) == 1:
            parts.append(f'<circle cx="{s[0, 0]:.2f}" cy="{s[0, 1]:.2f}" r="{sw:.3g}" fill="black"/>')
        else:
            pts = " ".join(f"{x:.2f},{y:.2f}" for x, y in s)
            parts.append(f'<polyline points="{pts}"/>')
    parts.append("</g>")
    a, b = plan.transitions()
    parts.append(f'<g stroke="red" stroke-width="{sw:.3g}" stroke-dasharray="{4 * sw:.3g},{3 * sw:.3g}" fill="none">')
    for (x0, y0), (x1, y1) in zip(a, b):
        parts.append(f'<line x1="{x0:.2f}" y1="{y0:.2f}" x2="{x1:.2f}" y2="{y1:.2f}"/>')
    parts.append("</g>")
    parts.append(f'<g fill="blue" font-family="sans-serif" font-size="{8 * sw:.3g}">')
    for i, s in enumerate(strokes):
        parts.append(f'<text x="{s[0, 0] + sw:.2f}" y="{s[0, 1] - sw:.2f}">{i + 1}</text>')
    parts.append("</g>")
    hx, hy = plan.home
    parts.append(f'<circle cx="{hx:.2f}" cy="{hy:.2f}" r="{3 * sw:.3g}" fill="green"><title>home</title></circle>')
    parts.append("</svg>")
    return "\n".join(parts) + "\n"
