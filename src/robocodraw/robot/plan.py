"""Reading a drawing plan (``plan.json`` from ``robocodraw plan``, or a bare ``strokes.json``)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robocodraw.drawing import Drawing, Layer, Plan, check_layers
from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json
from robocodraw.validation import MAX_COORDINATE_PX, finite_vector, whole_number


@dataclass
class PlanStrokes:
    """Strokes in drawing order, each already oriented the way it is drawn.

    Attributes
    ----------
    width, height : int
        Image size in pixels.
    strokes : list of ndarray (n, 2)
        Drawn strokes in order, image pixels.
    source_index : list of int
        Index of each drawn stroke in the input strokes.
    reversed : list of bool
        Whether each drawn stroke runs end to start of its input stroke.
    home : tuple of 2 floats
        Pen-up start and end point, image pixels (bottom-left corner when not given).
    source : str
        Where the plan came from.
    layers : list of int
        The layer (pen) of each drawn stroke; empty means every stroke is on layer 1.
    """

    width: int
    height: int
    strokes: list[np.ndarray]
    source_index: list[int] = field(default_factory=list)
    reversed: list[bool] = field(default_factory=list)
    home: tuple[float, float] = (0.0, 0.0)
    source: str = ""
    layers: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.strokes = [np.asarray(s, dtype=float).reshape(-1, 2) for s in self.strokes]
        if not self.source_index:
            self.source_index = list(range(len(self.strokes)))
        if not self.reversed:
            self.reversed = [False] * len(self.strokes)
        self.layers = check_layers(list(self.layers) or [int(Layer.CONTOURS)] * len(self.strokes), len(self.strokes), "plan")

    def layer_runs(self) -> list[tuple[int, int, int]]:
        """``(layer, first, end)`` of every run of consecutive drawn strokes on one layer: a pen change
        comes before each run but the first."""
        runs: list[tuple[int, int, int]] = []
        for k, layer in enumerate(self.layers):
            if runs and runs[-1][0] == layer:
                runs[-1] = (layer, runs[-1][1], k + 1)
            else:
                runs.append((layer, k, k + 1))
        return runs

    def to_dict(self) -> dict[str, Any]:
        """JSON form kept in ``job.json`` (drawn order, oriented)."""
        return {
            "width": self.width,
            "height": self.height,
            "home": list(self.home),
            "source": self.source,
            "source_index": list(self.source_index),
            "reversed": list(self.reversed),
            "strokes": [np.round(s, 4).tolist() for s in self.strokes],
            "layers": [int(v) for v in self.layers],
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "plan") -> PlanStrokes:
        """Inverse of :meth:`to_dict` (validated)."""
        drawing = Drawing.from_dict(data, source=source)
        n = len(drawing.strokes)
        home = finite_vector(data.get("home", (0.0, drawing.height)), f"{source}: home", 2, MAX_COORDINATE_PX)
        index, rev = data.get("source_index", list(range(n))), data.get("reversed", [False] * n)
        if not isinstance(index, list) or len(index) != n or not isinstance(rev, list) or len(rev) != n:
            raise RobocodrawError(f"{source}: source_index and reversed must list one entry per stroke ({n})")
        index = [whole_number(i, f"{source}: source_index", 0) for i in index]
        if not all(isinstance(r, bool) for r in rev):
            raise RobocodrawError(f"{source}: reversed must hold true or false per stroke")
        return cls(drawing.width, drawing.height, drawing.strokes, index, rev, home, str(data.get("source", source)), drawing.layers)

    @classmethod
    def from_plan(cls, plan: Plan, source: str = "") -> PlanStrokes:
        """The strokes of a :class:`~robocodraw.drawing.Plan` in its drawing order, oriented as drawn."""
        return cls(plan.drawing.width, plan.drawing.height, plan.ordered_strokes(), list(plan.order), list(plan.reversed),
                   plan.home, source, plan.ordered_layers())


def load_plan_strokes(path: str | os.PathLike) -> PlanStrokes:
    """Read a plan: a ``plan.json`` file, a ``strokes.json`` file, or a folder holding one of them.

    A ``plan.json`` (it has an ``order``) is read and checked by
    :meth:`robocodraw.drawing.Plan.from_dict`; a bare strokes file is drawn in its own
    order, no stroke reversed, home at the bottom-left corner.

    Raises
    ------
    RobocodrawError
        One line naming the file and the first bad field.
    """
    path = Path(path)
    if path.is_dir():
        for name in ("plan.json", "strokes.json"):
            if (path / name).is_file():
                path = path / name
                break
        else:
            raise RobocodrawError(f"{path} holds neither plan.json nor strokes.json; run robocodraw plan first")
    data = read_json(path, "plan file")
    if isinstance(data, dict) and "order" in data:
        return PlanStrokes.from_plan(Plan.from_dict(data, source=str(path)), str(path))
    drawing = Drawing.from_dict(data, source=str(path))
    n = len(drawing.strokes)
    return PlanStrokes(drawing.width, drawing.height, drawing.strokes, list(range(n)), [False] * n,
                       (0.0, float(drawing.height)), str(path), drawing.layers)
