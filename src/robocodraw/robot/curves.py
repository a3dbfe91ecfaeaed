"""Strokes as smooth arm motion: few waypoints with large blends, within a tolerance of the drawn line.

A stroke's board polyline is simplified (Ramer–Douglas–Peucker) to within half the tolerance,
then every interior waypoint gets the largest blend radius that keeps the blended corner within
the other half: a blend of radius ``r`` at a corner turning by ``φ`` cuts it by at most
``r tan(φ / 4)`` (a circular arc tangent at ``r`` from the corner; the controller's parabolic
blend cuts less). :func:`sample_path` samples the motion the controller makes, blends included,
for the simulator, the preview and the tolerance checks.
"""

from __future__ import annotations

import numpy as np

from robocodraw.validation import finite_float

BLEND_FRACTION = 0.45  # blend radius at most this fraction of each neighbouring segment (UR needs < 0.5)


def simplify(points: np.ndarray, tolerance: float) -> np.ndarray:
    """Ramer–Douglas–Peucker: the fewest of ``points`` whose polyline stays within ``tolerance`` of them.

    Parameters
    ----------
    points : ndarray (n, d)
    tolerance : float
        Largest distance of a dropped point from the kept polyline.

    Returns
    -------
    ndarray (m, d)
        The kept points, the ends always among them.
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) <= 2:
        return pts.copy()
    keep = np.zeros(len(pts), dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, len(pts) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        inner = pts[i + 1 : j]
        distance = _distance_to_segment(inner, pts[i], pts[j])
        k = int(np.argmax(distance))
        if distance[k] > tolerance:
            keep[i + 1 + k] = True
            stack += [(i, i + 1 + k), (i + 1 + k, j)]
    return pts[keep]


def _distance_to_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    span = float(ab @ ab)
    t = np.zeros(len(points)) if span <= 0 else np.clip((points - a) @ ab / span, 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def segments(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lengths ``(n - 1,)`` and unit directions ``(n - 1, d)`` of a polyline's segments (a zero-length segment's direction is 0)."""
    seg = np.diff(points, axis=0)
    length = np.linalg.norm(seg, axis=1)
    return length, seg / np.maximum(length, 1e-15)[:, None]


def turn_cosines(unit: np.ndarray) -> np.ndarray:
    """Cosine of the angle between each two consecutive directions of :func:`segments`, ``(n - 2,)``, within [-1, 1]."""
    return np.clip(np.einsum("ij,ij->i", unit[:-1], unit[1:]), -1.0, 1.0)


def corner_blends(points: np.ndarray, max_cut: float, max_radius: float) -> np.ndarray:
    """Largest blend radius at each waypoint of a polyline (0 at both ends).

    Each radius is at most ``max_radius``, at most :data:`BLEND_FRACTION` of both neighbouring
    segments (so neighbouring blends never overlap) and cuts its corner by at most ``max_cut``.

    Parameters
    ----------
    points : ndarray (n, d)
    max_cut, max_radius : float

    Returns
    -------
    ndarray (n,)
    """
    pts = np.asarray(points, dtype=float)
    radius = np.zeros(len(pts))
    if len(pts) < 3:
        return radius
    length, unit = segments(pts)
    phi = np.arccos(turn_cosines(unit))
    with np.errstate(divide="ignore"):
        by_cut = np.where(phi > 1e-9, max_cut / np.tan(np.minimum(phi, np.pi * (1 - 1e-9)) / 4), np.inf)
    radius[1:-1] = np.minimum.reduce([np.full(len(phi), max_radius), BLEND_FRACTION * length[:-1], BLEND_FRACTION * length[1:], by_cut])
    return radius


def fit_stroke(points: np.ndarray, tolerance: float, max_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints and blend radii that draw a stroke within ``tolerance`` of its polyline.

    Parameters
    ----------
    points : ndarray (n, 2)
        The stroke on the board (metres).
    tolerance : float
        Largest distance of the drawn line from the stroke (half for the simplification, half
        for the blends).
    max_radius : float
        Largest blend radius.

    Returns
    -------
    (waypoints (m, 2), blend (m,))
        The first and last points are the stroke's; the blends there are 0.
    """
    tolerance = finite_float(tolerance, "the curve tolerance", 0.0, None, low_open=True)
    waypoints = simplify(points, tolerance / 2)
    return waypoints, corner_blends(waypoints, tolerance / 2, max_radius)


def sample_path(points: np.ndarray, blend: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points along the path a controller makes through waypoints with blends.

    Each blended corner is the quadratic Bézier curve from ``r`` before the waypoint to ``r``
    after it (the waypoint its control point); the rest is straight.

    Parameters
    ----------
    points : ndarray (n + 1, d)
        The start, then the ``n`` targets.
    blend : ndarray (n,)
        Blend radius at each target (0: the path goes through it).
    step : float
        Largest distance between samples.

    Returns
    -------
    (samples (k, d), target (k,))
        The samples in order and, for each, the index of the target being moved to
        (a blend's samples count for the target after it once past the waypoint).
    """
    pts = np.asarray(points, dtype=float)
    r = np.asarray(blend, dtype=float).reshape(-1)
    n = len(r)
    if n == 0:
        return pts[:1].copy(), np.zeros(1, dtype=int)
    length, unit = segments(pts)
    cut = np.where(length[:-1] > 0, np.minimum(r[:-1], length[:-1] / 2), 0.0) if n > 1 else np.zeros(0)
    cut = np.minimum(cut, length[1:] / 2) if n > 1 else cut
    samples, target = [pts[:1]], [0]
    begin = pts[0]
    for j in range(n):
        end = pts[j + 1] - unit[j] * cut[j] if j < n - 1 else pts[j + 1]
        count = max(1, int(np.ceil(np.linalg.norm(end - begin) / step)))
        t = np.linspace(0, 1, count + 1)[1:, None]
        samples.append(begin + t * (end - begin))
        target.append(np.full(count, j))
        if j < n - 1 and cut[j] > 0:
            corner, after = pts[j + 1], pts[j + 1] + unit[j + 1] * cut[j]
            count = max(2, int(np.ceil(2 * cut[j] / step)))
            t = np.linspace(0, 1, count + 1)[1:, None]
            curve = (1 - t) ** 2 * end + 2 * t * (1 - t) * corner + t**2 * after
            samples.append(curve)
            target.append(np.where(t[:, 0] <= 0.5, j, j + 1))
            begin = after
        else:
            begin = end
    return np.vstack(samples), np.concatenate([np.asarray(x, dtype=int).reshape(-1) for x in target])
