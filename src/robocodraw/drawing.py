"""The data types that every stage after contours shares: a drawing made of polylines, and a plan.

A :class:`Plan` says which stroke of a :class:`Drawing` to draw when and in which direction; its
``plan.json`` form = ``{"solver", "seed", "seconds", "cost", "lifts", "travel_px", "home": [x, y],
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

from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json, write_json
from robocodraw.validation import MAX_COORDINATE_PX, finite_float, finite_vector, whole_number

#: Largest image side of a drawing, pixels (the image loader's limit).
MAX_SIDE_PX = 20000


@dataclass
class Drawing:
    """An image-sized drawing made of strokes.

    Attributes
    ----------
    width, height : int
        Size of the image the strokes live in, in pixels.
    strokes : list of ndarray
        Each stroke is a float ``(N, 2)`` array of ``(x, y)`` points, ``x`` the column and
        ``y`` the row, in pixels. A closed stroke repeats its first point at the end.
    """

    width: int
    height: int
    strokes: list[np.ndarray] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.strokes = [np.asarray(s, dtype=np.float64).reshape(-1, 2) for s in self.strokes]

    def __len__(self) -> int:
        return len(self.strokes)

    @property
    def n_points(self) -> int:
        """Total number of points over all strokes."""
        return int(sum(len(s) for s in self.strokes))

    def length(self) -> float:
        """Total pen-down length in pixels."""
        return float(sum(np.linalg.norm(np.diff(s, axis=0), axis=1).sum() for s in self.strokes))

    def to_dict(self) -> dict[str, Any]:
        """The ``strokes.json`` form: ``{"width", "height", "strokes": [[[x, y], ...], ...]}``."""
        return {
            "width": int(self.width),
            "height": int(self.height),
            "strokes": [np.round(s, 3).tolist() for s in self.strokes],
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "drawing") -> "Drawing":
        """Build a drawing from its JSON form, checking every field.

        Raises
        ------
        RobocodrawError
            If a field is missing, of the wrong type, a coordinate is not finite or beyond
            ±:data:`~robocodraw.validation.MAX_COORDINATE_PX`, or there is no stroke at all.
        """
        if not isinstance(data, dict):
            raise RobocodrawError(f"{source}: expected a JSON object with width, height and strokes")
        for key in ("width", "height", "strokes"):
            if key not in data:
                raise RobocodrawError(f"{source}: missing field '{key}'")
        width = whole_number(data["width"], f"{source}: width", 1, MAX_SIDE_PX)
        height = whole_number(data["height"], f"{source}: height", 1, MAX_SIDE_PX)
        if not isinstance(data["strokes"], list):
            raise RobocodrawError(f"{source}: 'strokes' must be a list of polylines")
        if not data["strokes"]:
            raise RobocodrawError(f"{source}: the drawing has no strokes; an empty drawing cannot be planned, drawn or exported")
        strokes = []
        for i, raw in enumerate(data["strokes"]):
            try:
                arr = np.asarray(raw)
            except (TypeError, ValueError):
                raise RobocodrawError(f"{source}: stroke {i} is not a list of [x, y] points") from None
            if arr.size and (arr.dtype.kind not in "iuf" or _has_bool(raw)):  # no booleans, texts or mixed lists
                raise RobocodrawError(f"{source}: stroke {i} is not a list of [x, y] points (numbers)")
            arr = arr.astype(np.float64)
            if arr.size == 0:
                raise RobocodrawError(f"{source}: stroke {i} is empty")
            if arr.ndim != 2 or arr.shape[1] != 2:
                raise RobocodrawError(f"{source}: stroke {i} is not a list of [x, y] points")
            if not np.isfinite(arr).all():
                raise RobocodrawError(f"{source}: stroke {i} has a NaN or infinite coordinate")
            if np.abs(arr).max() > MAX_COORDINATE_PX:
                raise RobocodrawError(f"{source}: stroke {i} has a coordinate beyond ±{MAX_COORDINATE_PX:g} px")
            strokes.append(arr)
        return cls(width, height, strokes)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the drawing as ``strokes.json`` (atomically)."""
        return write_json(path, self.to_dict())

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Drawing":
        """Read a ``strokes.json`` file (or any JSON holding width, height and strokes)."""
        return cls.from_dict(read_json(path, "strokes file"), source=str(path))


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


def _has_bool(raw: Any) -> bool:
    """Whether a JSON stroke (a list of ``[x, y]`` lists) holds ``true`` or ``false`` among its numbers."""
    return isinstance(raw, list) and any(isinstance(v, bool) for point in raw if isinstance(point, list) for v in point)
