"""The data types that every stage after contours shares: a drawing made of polylines, and a plan.

A :class:`Plan` says which stroke of a :class:`Drawing` to draw when and in which direction; its
``plan.json`` form = ``{"solver", "seed", "seconds", "cost", "lifts", "travel_px", "home": [x, y],
"order": [...], "reversed": [...], "objective", "width", "height", "strokes", "layers", "layer_order"}``:
``order`` indexes the input ``strokes``, ``reversed[i]`` says whether the i-th drawn stroke runs end
to start. Every stroke belongs to a layer (a pen): ``layers[i]`` of input stroke ``i``, 1 (contours)
when a file has no ``layers``; ``layer_order`` lists the layers in the order they are drawn.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from enum import IntEnum
from html import escape
from pathlib import Path
from typing import Any

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json, write_json
from robocodraw.validation import MAX_COORDINATE_PX, finite_float, finite_vector, whole_number

#: Largest image side of a drawing, pixels (the image loader's limit).
MAX_SIDE_PX = 20000
#: Largest layer number (a pen; vpype numbers layers from 1).
MAX_LAYER = 1000


class Layer(IntEnum):
    """The layers the sketch stage makes; any number from 1 to :data:`MAX_LAYER` is a layer."""

    CONTOURS = 1
    SHADING = 2


def layer_name(layer: int) -> str:
    """``"contours"``, ``"shading"`` or ``"layer N"``."""
    return Layer(layer).name.lower() if layer in Layer._value2member_map_ else f"layer {layer}"


#: RGB colour of a layer in previews (contours black, shading blue, then red, green, ...).
LAYER_COLOURS = ((20, 20, 20), (31, 95, 191), (200, 40, 40), (30, 140, 60), (150, 60, 170), (220, 130, 20))


def layer_colour(layer: int) -> tuple[int, int, int]:
    """Preview colour of a layer."""
    return LAYER_COLOURS[(layer - 1) % len(LAYER_COLOURS)]


def hex_colour(rgb: tuple[int, int, int]) -> str:
    """An RGB colour as ``#rrggbb``."""
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def layer_hex(layer: int) -> str:
    """Preview colour of a layer as ``#rrggbb``."""
    return hex_colour(layer_colour(layer))


def check_layers(layers: Any, n: int, source: str) -> list[int]:
    """``n`` layer numbers (whole numbers from 1 to :data:`MAX_LAYER`) as a list of ints."""
    if not isinstance(layers, list) or len(layers) != n:
        raise RobocodrawError(f"{source}: 'layers' must list one layer number per stroke ({n})")
    return [whole_number(v, f"{source}: layers[{i}]", 1, MAX_LAYER) for i, v in enumerate(layers)]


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
    layers : list of int
        The layer (pen) of each stroke: :attr:`Layer.CONTOURS`, :attr:`Layer.SHADING`, ...;
        empty means every stroke is on layer 1.
    """

    width: int
    height: int
    strokes: list[np.ndarray] = field(default_factory=list)
    layers: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.strokes = [np.asarray(s, dtype=np.float64).reshape(-1, 2) for s in self.strokes]
        self.layers = check_layers(list(self.layers) or [int(Layer.CONTOURS)] * len(self.strokes), len(self.strokes), "drawing")

    def layer_ids(self) -> list[int]:
        """The layers that hold strokes, ascending."""
        return sorted(set(self.layers))

    def layer(self, layer: int) -> tuple[Drawing, list[int]]:
        """The strokes of one layer as a drawing of their own, and their indices in this drawing."""
        index = [i for i, v in enumerate(self.layers) if v == layer]
        return Drawing(self.width, self.height, [self.strokes[i] for i in index], [layer] * len(index)), index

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
        """The ``strokes.json`` form: ``{"width", "height", "strokes": [[[x, y], ...], ...], "layers": [...]}``."""
        return {
            "width": int(self.width),
            "height": int(self.height),
            "strokes": [np.round(s, 3).tolist() for s in self.strokes],
            "layers": [int(v) for v in self.layers],
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "drawing") -> Drawing:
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
        layers = check_layers(data["layers"], len(strokes), source) if "layers" in data else []
        return cls(width, height, strokes, layers)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the drawing as ``strokes.json`` (atomically)."""
        return write_json(path, self.to_dict())

    @classmethod
    def load(cls, path: str | os.PathLike) -> Drawing:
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
    layer_order : list of int
        The drawing's layers in the order they are drawn (empty: ascending); ``order`` draws
        each layer's strokes together when the plan comes from :func:`robocodraw.planning.layers.plan_layers`.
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
    layer_order: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        present = self.drawing.layer_ids()
        self.layer_order = list(self.layer_order) or present
        if sorted(self.layer_order) != present:
            raise RobocodrawError(f"plan: layer_order {self.layer_order} must list each of the drawing's layers {present} once")

    def ordered_layers(self) -> list[int]:
        """The layer of each drawn stroke, in drawing order."""
        return [self.drawing.layers[i] for i in self.order]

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
            "layer_order": [int(v) for v in self.layer_order],
            **self.drawing.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "plan") -> Plan:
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
        layer_order = data.get("layer_order", [])
        if not isinstance(layer_order, list):
            raise RobocodrawError(f"{source}: 'layer_order' must be a list of layer numbers")
        layer_order = [whole_number(v, f"{source}: layer_order[{i}]", 1, MAX_LAYER) for i, v in enumerate(layer_order)]
        if layer_order and sorted(layer_order) != drawing.layer_ids():
            raise RobocodrawError(f"{source}: 'layer_order' must list each of the layers {drawing.layer_ids()} once")
        return cls(drawing, list(order), list(rev), numbers["cost"], lifts, numbers["travel_px"], numbers["seconds"],
                   str(data.get("solver", "")), seed, (home[0], home[1]), str(data.get("objective", "pixels")),
                   layer_order or drawing.layer_ids())


def plan_to_svg(plan: Plan) -> str:
    """SVG of the plan: strokes in their layer's colour (contours black, shading blue), pen-up travel
    dashed red, drawn strokes numbered from 1."""
    w, h = plan.drawing.width, plan.drawing.height
    sw = max(w, h) / 400.0
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">',
        f"<title>{escape(plan.solver, quote=False)} plan: cost {plan.cost:.1f}, {plan.lifts} lifts, "
        f"{plan.travel_px:.1f} px pen-up travel</title>",
        '<rect width="100%" height="100%" fill="white"/>',
        f'<g fill="none" stroke-width="{2 * sw:.3g}" stroke-linecap="round" stroke-linejoin="round">',
    ]
    strokes = plan.ordered_strokes()
    for s, layer in zip(strokes, plan.ordered_layers()):
        colour = layer_hex(layer)
        if len(s) == 1:
            parts.append(f'<circle cx="{s[0, 0]:.2f}" cy="{s[0, 1]:.2f}" r="{sw:.3g}" fill="{colour}"/>')
        else:
            pts = " ".join(f"{x:.2f},{y:.2f}" for x, y in s)
            parts.append(f'<polyline stroke="{colour}" points="{pts}"/>')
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
