"""Small measures of polylines and point sets shared by the tracer and the gap bridging."""

from __future__ import annotations

import numpy as np

#: Up to this many points, :func:`close_pairs` compares every pair (no k-d tree, no SciPy import).
BRUTE_FORCE_PAIRS = 3000


def close_pairs(points: np.ndarray, distance: float) -> np.ndarray:
    """Index pairs ``(i, j)``, ``i < j``, of points at most ``distance`` apart, as an ``(n, 2)`` array sorted by ``(i, j)``."""
    points = np.asarray(points, np.float64).reshape(-1, 2)
    if len(points) > BRUTE_FORCE_PAIRS:
        from scipy.spatial import cKDTree

        pairs = cKDTree(points).query_pairs(distance, output_type="ndarray")
        return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))] if len(pairs) else pairs.reshape(0, 2)
    d2 = ((points[:, None, :] - points[None, :, :]) ** 2).sum(axis=2)
    i, j = np.nonzero(np.triu(d2 <= distance * distance, k=1))
    return np.column_stack([i, j]).astype(np.int64)


def true_runs(keep: np.ndarray) -> list[tuple[int, int]]:
    """``(start, stop)`` (stop exclusive) of each run of consecutive True values of a 1-d mask, in order."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], np.asarray(keep).astype(np.int8), [0]])))
    return [(int(start), int(stop)) for start, stop in zip(edges[::2], edges[1::2])]


def longest_true_run(keep: np.ndarray) -> tuple[int, int] | None:
    """``(start, stop)`` of the longest run of True values of a 1-d mask (the first of equals), or None."""
    return max(true_runs(keep), key=lambda run: run[1] - run[0], default=None)


def polyline_length(points: np.ndarray) -> float:
    """Length of a polyline in pixels."""
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum()) if len(points) > 1 else 0.0


def end_direction(points: np.ndarray, at_start: bool, span: int) -> np.ndarray:
    """Unit vector pointing out of the chain at one of its ends."""
    pts = points if at_start else points[::-1]
    k = min(span, len(pts) - 1)
    vec = pts[0] - pts[k]
    norm = np.hypot(*vec)
    return vec / norm if norm > 0 else vec


#: A stroke end shared by this many stroke ends (within 2.5 px) is a hub where the tracer split a
#: tangle (curly hair) into rays; short rays from it are left out.
HUB_ENDS = 4


def hub_rays(strokes: list[np.ndarray], max_length: float = 25.0) -> set[int]:
    """Indices of short strokes (under ``max_length`` px) that start or end at a hub of many stroke ends.

    Where the tracer split a tangle (curly hair) into a star of rays, :data:`HUB_ENDS` or more
    stroke ends lie within 2.5 px of one another.
    """
    ends = np.array([p for s in strokes for p in (s[0], s[-1])], np.float64).reshape(-1, 2)
    if len(ends) == 0:
        return set()
    near = np.linalg.norm(ends[:, None] - ends[None, :], axis=2) <= 2.5
    crowded = near.sum(axis=1) >= HUB_ENDS
    return {i // 2 for i in np.flatnonzero(crowded) if polyline_length(strokes[i // 2]) < max_length}
