"""Bridging gaps: a line that the edge filter broke into dashes is drawn as one stroke.

Two free stroke ends are joined when they are close and each end points at the other (the gap
continues both strokes without a sharp turn). Pairs are joined best first, each end at most once.
"""

from __future__ import annotations

import numpy as np

from robocodraw.strokes.geometry import close_pairs, end_direction, polyline_length


def bridge_gaps(strokes: list[np.ndarray], distance: float, max_angle: float = 35.0) -> list[np.ndarray]:
    """Join open strokes whose free ends face each other across a small gap.

    Parameters
    ----------
    strokes : list of ndarray, shape (N, 2)
        Polylines; closed ones (last point = first) are left alone.
    distance : float
        Largest gap (px) bridged (0: return ``strokes`` unchanged).
    max_angle : float
        Largest angle (degrees) between each end's outward direction and the gap.

    Returns
    -------
    list of ndarray
        The strokes, joined pieces concatenated (a stroke whose two ends meet becomes closed).
    """
    if distance <= 0 or len(strokes) == 0:
        return strokes

    strokes = [np.asarray(s, np.float64) for s in strokes]
    closed = [len(s) > 3 and bool(np.allclose(s[0], s[-1])) for s in strokes]
    ends = [(i, start) for i, s in enumerate(strokes) if not closed[i] and len(s) >= 2 for start in (True, False)]
    if len(ends) < 2:
        return strokes
    points = np.array([strokes[i][0] if start else strokes[i][-1] for i, start in ends])
    tangents = np.array([end_direction(strokes[i], start, 6) for i, start in ends])
    cos_max = np.cos(np.radians(max_angle))
    candidates = []
    for a, b in close_pairs(points, distance):
        gap = points[b] - points[a]
        length = float(np.hypot(*gap))
        if length < 1e-9:
            continue
        direction = gap / length
        cos_a, cos_b = float(tangents[a] @ direction), float(-tangents[b] @ direction)
        if cos_a < cos_max or cos_b < cos_max:
            continue
        same = ends[a][0] == ends[b][0]
        if same and length * 4 > polyline_length(strokes[ends[a][0]]):
            continue  # a short hook, not a nearly closed loop
        candidates.append((length * (2.0 - cos_a - cos_b + 0.1), a, b))
    candidates.sort()
    # union of pieces: each stroke belongs to a chain; chain ends are the free ends
    parent = list(range(len(strokes)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    used = [False] * len(ends)
    links: dict[int, int] = {}
    for _, a, b in candidates:
        if used[a] or used[b]:
            continue
        ra, rb = root(ends[a][0]), root(ends[b][0])
        if ra == rb and ends[a][0] != ends[b][0]:
            continue  # would close a chain of several strokes: keep it simple, leave it open
        used[a] = used[b] = True
        links[a], links[b] = b, a
        if ra != rb:
            parent[rb] = ra
    return _walk_chains(strokes, ends, links, closed)


def _walk_chains(strokes: list[np.ndarray], ends: list[tuple[int, bool]], links: dict[int, int], closed: list[bool]) -> list[np.ndarray]:
    """Concatenate the strokes along the links between their ends (chains are paths, or one
    stroke whose two ends were linked)."""
    index = {end: k for k, end in enumerate(ends)}
    done = [False] * len(strokes)
    out: list[np.ndarray] = []
    for i, stroke in enumerate(strokes):
        if done[i]:
            continue
        done[i] = True
        if closed[i] or (i, True) not in index:
            out.append(stroke)
            continue
        if links.get(index[(i, True)]) == index[(i, False)]:
            out.append(np.vstack([stroke, stroke[:1]]))  # its own two ends met: a loop
            continue
        # go to the free end of the chain holding stroke i
        current, at_start = i, True
        while index[(current, at_start)] in links:
            current, other_start = ends[links[index[(current, at_start)]]]
            at_start = not other_start
        # walk the chain from that free end
        pieces = []
        while True:
            done[current] = True
            pieces.append(strokes[current] if at_start else strokes[current][::-1])
            exit_end = index[(current, not at_start)]
            if exit_end not in links:
                break
            current, at_start = ends[links[exit_end]]
        out.append(np.vstack(pieces))
    return out
