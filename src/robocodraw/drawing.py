"""The data type that every stage after contours shares: a drawing made of polylines."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json, write_json
from robocodraw.validation import MAX_COORDINATE_PX, whole_number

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


def _has_bool(raw: Any) -> bool:
    """Whether a JSON stroke (a list of ``[x, y]`` lists) holds ``true`` or ``false`` among its numbers."""
    return isinstance(raw, list) and any(isinstance(v, bool) for point in raw if isinstance(point, list) for v in point)
