"""The data type that every stage after contours shares: a drawing made of polylines."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json, write_json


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
            If a field is missing, of the wrong type, or a coordinate is not finite.
        """
        if not isinstance(data, dict):
            raise RobocodrawError(f"{source}: expected a JSON object with width, height and strokes")
        for key in ("width", "height", "strokes"):
            if key not in data:
                raise RobocodrawError(f"{source}: missing field '{key}'")
        width, height = data["width"], data["height"]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in (width, height)):
            raise RobocodrawError(f"{source}: width and height must be positive numbers")
        if not isinstance(data["strokes"], list):
            raise RobocodrawError(f"{source}: 'strokes' must be a list of polylines")
        strokes = []
        for i, raw in enumerate(data["strokes"]):
            try:
                arr = np.asarray(raw, dtype=np.float64)
            except (TypeError, ValueError):
                raise RobocodrawError(f"{source}: stroke {i} is not a list of [x, y] points") from None
            if arr.size == 0:
                raise RobocodrawError(f"{source}: stroke {i} is empty")
            if arr.ndim != 2 or arr.shape[1] != 2:
                raise RobocodrawError(f"{source}: stroke {i} is not a list of [x, y] points")
            if not np.isfinite(arr).all():
                raise RobocodrawError(f"{source}: stroke {i} has a NaN or infinite coordinate")
            strokes.append(arr)
        return cls(int(width), int(height), strokes)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the drawing as ``strokes.json`` (atomically)."""
        return write_json(path, self.to_dict())

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Drawing":
        """Read a ``strokes.json`` file (or any JSON holding width, height and strokes)."""
        return cls.from_dict(read_json(path, "strokes file"), source=str(path))
