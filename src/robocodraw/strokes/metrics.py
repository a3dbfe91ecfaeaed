"""How well strokes trace a line image: both directions of coverage."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robocodraw.drawing import Drawing


@dataclass(frozen=True)
class Coverage:
    """Coverage of a line image by strokes, within a tolerance.

    Attributes
    ----------
    ink_covered : float
        Fraction of ink pixels within the tolerance of some stroke.
    strokes_on_ink : float
        Fraction of points sampled along the strokes within the tolerance of some ink pixel.
    """

    ink_covered: float
    strokes_on_ink: float


def sample_polyline(points: np.ndarray, step: float = 0.25) -> np.ndarray:
    """Points along a polyline at most ``step`` px apart, its vertices included."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 2:
        return pts
    out = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.vstack(out)


def coverage(lines: np.ndarray, drawing: Drawing, tolerance: float = 1.5, step: float = 0.25) -> Coverage:
    """Measure how completely and how faithfully ``drawing`` traces ``lines``.

    Parameters
    ----------
    lines : ndarray of bool, shape (H, W)
        The line image (True = ink).
    drawing : Drawing
        Strokes in pixel coordinates (x = column, y = row).
    tolerance : float
        Distance in pixels (between pixel centres and stroke points) that counts as covered.
    step : float
        Sampling step along the strokes in pixels.

    Returns
    -------
    Coverage
    """
    from scipy.spatial import cKDTree

    ys, xs = np.nonzero(np.asarray(lines, dtype=bool))
    ink = np.column_stack([xs, ys]).astype(np.float64)
    samples = [sample_polyline(s, step) for s in drawing.strokes if len(s)]
    traced = np.vstack(samples) if samples else np.zeros((0, 2))
    if len(ink) == 0 or len(traced) == 0:
        return Coverage(float(len(ink) == 0), float(len(traced) == 0))
    d_ink, _ = cKDTree(traced).query(ink, distance_upper_bound=tolerance + 1e-9)
    d_traced, _ = cKDTree(ink).query(traced, distance_upper_bound=tolerance + 1e-9)
    return Coverage(float(np.mean(d_ink <= tolerance)), float(np.mean(d_traced <= tolerance)))
