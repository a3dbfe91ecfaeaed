"""Moving a landmark curve onto the avatar's nearby lines, smoothly."""

from __future__ import annotations

import cv2
import numpy as np

from robocodraw.strokes.extract import resample_polyline

#: Offsets along the normal are tried every this many pixels (half a pixel: the line image's
#: distance map is interpolated, finer steps change nothing visible).
SNAP_STEP = 0.5
#: A move's cost is the distance left to a line plus this many pixels for a move of the full
#: radius (linearly less for a shorter one): of two lines about as near, the nearer one wins.
SNAP_PENALTY = 0.25
#: A point has found a line when the best offset leaves it within this many pixels of one (the
#: distance map is 0 on a line pixel and 1 beside it).
SNAP_HIT = 1.0


def line_distance(lines: np.ndarray) -> np.ndarray:
    """Distance (pixels, float32) from every pixel to the nearest line pixel of a bool line image."""
    return cv2.distanceTransform((~np.asarray(lines, bool)).astype(np.uint8), cv2.DIST_L2, 3)


def _normals(points: np.ndarray, closed: bool) -> np.ndarray:
    if closed:
        tangent = np.roll(points, -1, axis=0) - np.roll(points, 1, axis=0)
    else:
        tangent = np.gradient(points, axis=0)
    length = np.maximum(np.hypot(tangent[:, 0], tangent[:, 1]), 1e-9)
    return np.column_stack([-tangent[:, 1], tangent[:, 0]]) / length[:, None]


def _smooth(values: np.ndarray, sigma: float, closed: bool) -> np.ndarray:
    """Gaussian smoothing of a sequence (around the loop if ``closed``, its ends repeated if not)."""
    half = max(1, int(np.ceil(3 * sigma)))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(values, half, mode="wrap" if closed else "edge")
    return np.convolve(padded, kernel, mode="valid")


def _fill_gaps(values: np.ndarray, closed: bool) -> np.ndarray:
    """NaNs replaced by linear interpolation between the known values (around the loop if closed)."""
    known = np.flatnonzero(~np.isnan(values))
    if len(known) == 0:
        return np.zeros_like(values)
    index = np.arange(len(values))
    if closed:
        n = len(values)
        xs = np.concatenate([known - n, known, known + n])
        return np.interp(index, xs, np.tile(values[known], 3))
    return np.interp(index, known, values[known])


def snap_to_lines(curve: np.ndarray, distance: np.ndarray, radius: float, closed: bool = False,
                  smooth: float = 3.0) -> tuple[np.ndarray, float]:
    """Move each point of a curve along its normal onto the nearest line within ``radius``.

    Parameters
    ----------
    curve : ndarray, shape (N, 2)
        The landmark curve ``(x, y)``; a closed one without its first point repeated.
    distance : ndarray, shape (H, W)
        :func:`line_distance` of the avatar's lines.
    radius : float
        Farthest move, pixels.
    closed : bool
        The curve is a loop.
    smooth : float
        Gaussian sigma, in samples (one per pixel), of the moves along the curve: the moved
        curve keeps the landmark curve's smoothness.

    Returns
    -------
    (ndarray, float)
        The moved curve, one point per pixel (closed: first point repeated at the end), and the
        share of its points that found a line (0: the avatar has nothing there, the landmark
        curve is returned as it is).
    """
    loop = np.vstack([curve, curve[:1]]) if closed else np.asarray(curve, np.float64)
    points = resample_polyline(loop, 1.0)
    if closed:
        points = points[:-1]
    if len(points) < 3 or radius <= 0:
        return (np.vstack([points, points[:1]]) if closed else points), 0.0
    normals = _normals(points, closed)
    offsets = np.arange(-radius, radius + 1e-9, SNAP_STEP)
    samples = points[:, None, :] + offsets[None, :, None] * normals[:, None, :]
    near = cv2.remap(distance, samples[..., 0].astype(np.float32), samples[..., 1].astype(np.float32), cv2.INTER_LINEAR,
                     borderMode=cv2.BORDER_REPLICATE)
    best = np.argmin(near + SNAP_PENALTY * np.abs(offsets)[None, :] / radius, axis=1)
    hit = near[np.arange(len(points)), best] <= SNAP_HIT
    moves = np.where(hit, offsets[best], np.nan)
    share = float(hit.mean())
    moves = _smooth(_fill_gaps(moves, closed), smooth, closed)
    moved = points + np.clip(moves, -radius, radius)[:, None] * normals
    return (np.vstack([moved, moved[:1]]) if closed else moved), share
