"""Pruning short strokes: the stubs that texture leaves, kept only where they show a real detail.

An edge filter tuned to find faint outlines (a cartoon jaw a few grey levels off the skin) also
traces texture: hair strands, folds of clothes, shading on a cheek. Those come out as many short
strokes, each a pen lift for the robot. A short stroke is worth drawing when it marks a small
feature (a nostril, a pupil): inside the region where such features are (an avatar's facial
area) and on a clear local contrast. Everything else shorter than the limit is dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.strokes.extract import polyline_length


@dataclass(frozen=True)
class ShortStrokeConfig:
    """Which short strokes :func:`prune_short_strokes` keeps.

    Attributes
    ----------
    min_length : float
        Strokes at least this long (px) are always kept (0: keep every stroke).
    detail_area : tuple of float or None
        ``(x0, y0, x1, y1)`` as fractions of the image size: a short stroke with a point in
        this box may be kept (None: no short stroke is kept).
    min_contrast : float
        ... if the median local contrast along it (grey-level range over 5×5 pixels of the
        lightly blurred image) is at least this.
    """

    min_length: float = 10.0
    detail_area: tuple[float, float, float, float] | None = None
    min_contrast: float = 20.0

    def __post_init__(self) -> None:
        values = (self.min_length, self.min_contrast, *(self.detail_area or ()))
        if not all(np.isfinite(v) and v >= 0 for v in values):
            raise RobocodrawError("short-stroke pruning: min_length, min_contrast and detail_area must be finite and >= 0")


def local_contrast(gray: np.ndarray) -> np.ndarray:
    """Grey-level range (max − min) over 5×5 pixels of ``gray`` blurred with σ = 1 (float32)."""
    blurred = cv2.GaussianBlur(np.asarray(gray, np.uint8), (0, 0), 1.0)
    kernel = np.ones((5, 5), np.uint8)
    return cv2.dilate(blurred, kernel).astype(np.float32) - cv2.erode(blurred, kernel)


def prune_short_strokes(strokes: list[np.ndarray], gray: np.ndarray, config: ShortStrokeConfig) -> list[bool]:
    """Which strokes to keep: the long ones, and short ones that mark a clear detail.

    Parameters
    ----------
    strokes : list of ndarray, shape (N, 2)
        ``(x, y)`` polylines in the pixels of ``gray``.
    gray : ndarray of uint8, shape (H, W)
        The image the strokes were traced from.
    config : ShortStrokeConfig

    Returns
    -------
    list of bool
        ``True`` for each stroke kept (so that the caller can keep its layers too).

    Examples
    --------
    >>> import numpy as np
    >>> gray = np.full((64, 64), 255, np.uint8)
    >>> prune_short_strokes([np.array([[5.0, 5.0], [40.0, 5.0]]), np.array([[5.0, 30.0], [9.0, 30.0]])],
    ...                     gray, ShortStrokeConfig(min_length=10))
    [True, False]
    """
    if config.min_length <= 0:
        return [True] * len(strokes)
    height, width = gray.shape
    contrast = local_contrast(gray) if config.detail_area is not None else None
    keep = []
    for stroke in strokes:
        points = np.asarray(stroke, np.float64)
        if polyline_length(points) >= config.min_length:
            keep.append(True)
            continue
        if contrast is None:
            keep.append(False)
            continue
        x0, y0, x1, y1 = config.detail_area
        x, y = points[:, 0], points[:, 1]
        inside = bool(((x >= x0 * width) & (x <= x1 * width) & (y >= y0 * height) & (y <= y1 * height)).any())
        columns = np.clip(np.rint(x).astype(int), 0, width - 1)
        rows = np.clip(np.rint(y).astype(int), 0, height - 1)
        keep.append(inside and float(np.median(contrast[rows, columns])) >= config.min_contrast)
    return keep
