# Over 450 lines: the tracing steps (skeleton graph, junction split, trace, join, smooth) work on one graph form.
"""From a binary line image to ordered, simplified strokes (a :class:`~robocodraw.drawing.Drawing`)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.strokes.bridge import bridge_gaps
from robocodraw.strokes.clean import _as_mask, clean_lines
from robocodraw.strokes.geometry import close_pairs, end_direction, polyline_length
from robocodraw.strokes.graph import Branch, merge_close_junctions, skeleton_graph
from robocodraw.strokes.thinning import medial_thin


@dataclass(frozen=True)
class StrokeConfig:
    """Parameters of stroke extraction.

    Attributes
    ----------
    speck_area : int
        Ink components smaller than this many pixels are dropped before thinning.
    hole_area : int
        Holes of at most this many pixels inside lines are filled before thinning.
    blob_width : int
        Solid regions at least this many pixels thick are replaced by their outline.
    spur_length : int
        Side branches (one free end, the other at a junction) shorter than this many pixels are pruned.
    junction_merge : int
        Junctions joined by a chain of at most this many pixels count as one junction.
    extend_length : int
        Free line ends are re-extended over ink by at most this many pixels, stepping to the
        ink neighbour most straight ahead (thinning and pruning leave ends short of the ink).
    join_distance : float
        Free stroke ends at most this far apart (px) are joined into one stroke.
    tangent_length : int
        Pixels along a chain used to estimate its direction at a junction or an end.
    max_turn : float
        At a junction of three or more chains, two chains are continued into one stroke only
        if that turns by at most this many degrees (at two chains they always are).
    min_length : float
        Strokes shorter than this (px) after joining are dropped.
    bridge_distance : float
        Free stroke ends at most this far apart (px) that point at each other (within
        ``bridge_angle``) are joined across the gap: a dashed line becomes one stroke (0: off).
    bridge_angle : float
        Largest angle (degrees) between an end's direction and the gap it bridges.
    fragment_length : float
        Open strokes shorter than this (px) -- stubs between nearby junctions -- are appended
        to the longest stroke that has an end where they have one (within ``join_distance``),
        or dropped when they only retrace other strokes or are spurs off another stroke's side
        with a free end (0 keeps them as they are).
    smoothing : float
        σ (in points along the chain) of a Gaussian that smooths the pixel staircase before
        simplification; the ends stay put (0 = none).
    simplify_tolerance : float
        Ramer–Douglas–Peucker tolerance in pixels (0 keeps every pixel).
    """

    speck_area: int = 6
    hole_area: int = 4
    blob_width: int = 5
    spur_length: int = 2
    junction_merge: int = 3
    extend_length: int = 4
    join_distance: float = 3.0
    tangent_length: int = 6
    max_turn: float = 60.0
    min_length: float = 3.0
    bridge_distance: float = 8.0
    bridge_angle: float = 35.0
    fragment_length: float = 10.0
    smoothing: float = 1.5
    simplify_tolerance: float = 0.25

    def __post_init__(self) -> None:
        if min(self.speck_area, self.hole_area, self.blob_width, self.spur_length, self.junction_merge, self.extend_length) < 0:
            raise RobocodrawError("stroke extraction sizes must be >= 0")
        lengths = (self.join_distance, self.min_length, self.simplify_tolerance, self.smoothing, self.fragment_length, self.bridge_distance)
        if min(lengths) < 0 or self.tangent_length < 1:
            raise RobocodrawError("join_distance, min_length, smoothing, simplify_tolerance must be >= 0 and tangent_length >= 1")


def thin(mask: np.ndarray) -> np.ndarray:
    """Thin a binary image to 1-px wide 8-connected lines along the middle of each line."""
    return medial_thin(mask)


def extract_strokes(lines: np.ndarray, config: StrokeConfig = StrokeConfig()) -> Drawing:
    """Turn a binary line image into ordered strokes.

    Steps: clean (specks, pin holes, solid blobs to outlines), thin, split at junctions
    (junction clusters and junctions a few pixels apart count as one), prune short spurs,
    re-extend free line ends over ink, continue each chain through a junction along its
    straightest partner, join free ends that touch, drop short strokes, simplify (RDP).

    Parameters
    ----------
    lines : ndarray of bool, shape (H, W)
        True on line pixels.
    config : StrokeConfig
        Sizes and tolerances.

    Returns
    -------
    Drawing
        Strokes as float ``(x, y)`` polylines; closed strokes end on their first point.
    """
    ink = clean_lines(_as_mask(lines), config.speck_area, config.hole_area, config.blob_width)
    return strokes_from_clean(ink, config)


def strokes_from_clean(ink: np.ndarray, config: StrokeConfig = StrokeConfig()) -> Drawing:
    """:func:`extract_strokes` on a line image that :func:`~robocodraw.strokes.clean.clean_lines` already cleaned."""
    h, w = ink.shape
    graph = skeleton_graph(thin(ink))
    graph = merge_close_junctions(graph, config.junction_merge)
    branches, centres = graph.branches, graph.centres
    branches = _prune_spurs(branches, config.spur_length)
    for branch in branches:
        _extend_free_ends(branch, ink, config)
    links = _pair_at_junctions(branches, centres, config.tangent_length, config.max_turn)
    _join_touching_ends(branches, links, config.join_distance)
    strokes = []
    chains = bridge_gaps(_assemble(branches, centres, links), config.bridge_distance, config.bridge_angle)
    for pts in merge_fragments(chains, config.fragment_length, config.join_distance):
        pts = simplify(smooth_polyline(pts, config.smoothing), config.simplify_tolerance)
        if polyline_length(pts) >= max(config.min_length, 1e-9):
            strokes.append(pts)
    return Drawing(w, h, strokes)


def merge_fragments(strokes: list[np.ndarray], max_length: float, distance: float) -> list[np.ndarray]:
    """Append short open strokes to a neighbour that ends where they end; drop retracing ones and spurs.

    Parameters
    ----------
    strokes : list of ndarray, shape (N, 2)
        Polylines (closed ones end on their first point).
    max_length : float
        Open strokes shorter than this (px) are fragments (0: return ``strokes`` unchanged).
    distance : float
        Ends at most this far apart (px) touch.

    Returns
    -------
    list of ndarray
    """
    if max_length <= 0:
        return strokes
    strokes = [np.asarray(s, np.float64) for s in strokes]
    closed = np.array([len(s) > 3 and same_point(s[0], s[-1]) for s in strokes], bool)
    order = sorted(range(len(strokes)), key=lambda i: polyline_length(strokes[i]))
    alive = np.ones(len(strokes), bool)
    # Every stroke's two ends and length, kept up to date as fragments are appended.
    firsts = np.array([s[0] for s in strokes], np.float64).reshape(-1, 2)
    lasts = np.array([s[-1] for s in strokes], np.float64).reshape(-1, 2)
    lengths = np.array([polyline_length(s) for s in strokes])
    for i in order:
        fragment = strokes[i]
        if closed[i] or lengths[i] >= max_length:
            continue
        free = alive & ~closed
        free[i] = False
        # (self end, other end) pairs in the order (0, 0), (0, -1), (-1, 0), (-1, -1)
        touch = np.stack([np.hypot(*(fragment[0] - firsts).T), np.hypot(*(fragment[0] - lasts).T),
                          np.hypot(*(fragment[-1] - firsts).T), np.hypot(*(fragment[-1] - lasts).T)]) <= distance
        touch &= free
        alive[i] = False
        near = np.flatnonzero(touch.any(axis=0))
        if len(near):
            best = int(near[np.argmax(lengths[near])])  # the longest; the first of equals
            end_self, end_other = ((0, 0), (0, -1), (-1, 0), (-1, -1))[int(np.argmax(touch[:, best]))]
            piece = fragment if end_self == 0 else fragment[::-1]  # starts at the touching end
            other = strokes[best]
            strokes[best] = np.vstack([other, piece]) if end_other == -1 else np.vstack([piece[::-1], other])
            firsts[best], lasts[best], lengths[best] = strokes[best][0], strokes[best][-1], polyline_length(strokes[best])
            continue
        others = [s for j, s in enumerate(strokes) if alive[j]]
        if others:
            rest = np.vstack(others)
            nearest = np.sqrt(((fragment[:, None, :] - rest[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
            if nearest.max() <= distance:
                continue  # retraces other strokes: dropped
            if (nearest[0] <= distance) != (nearest[-1] <= distance):
                continue  # a short spur off another stroke's side, free at its other end: dropped
        alive[i] = True
    return [s for s, keep in zip(strokes, alive) if keep]


def same_point(a: np.ndarray, b: np.ndarray) -> bool:
    """``np.allclose(a, b)`` for two 2-D points, without its overhead (called for every stroke)."""
    return abs(a[0] - b[0]) <= 1e-8 + 1e-5 * abs(b[0]) and abs(a[1] - b[1]) <= 1e-8 + 1e-5 * abs(b[1])


def resample_polyline(points: np.ndarray, step: float = 1.0) -> np.ndarray:
    """Points every ``step`` pixels along a polyline (evenly spaced, its ends kept)."""
    points = np.asarray(points, np.float64).reshape(-1, 2)
    if len(points) < 2:
        return points.copy()
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    if arc[-1] <= 0:
        return points[:1].copy()
    t = np.linspace(0.0, arc[-1], max(2, int(np.ceil(arc[-1] / step)) + 1))
    return np.stack([np.interp(t, arc, points[:, 0]), np.interp(t, arc, points[:, 1])], axis=1)


def smooth_polyline(points: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian smoothing of a polyline's points along its length; open ends stay fixed.

    A closed polyline (last point = first) is smoothed around the loop and stays closed.
    """
    n = len(points)
    if sigma <= 0 or n < 3:
        return points
    half = max(1, int(np.ceil(3 * sigma)))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    kernel /= kernel.sum()
    closed = n > 3 and same_point(points[0], points[-1])
    if closed:
        ring = points[:-1]
        if len(ring) <= half:
            return points
        padded = np.concatenate([ring[-half:], ring, ring[:half]])
        out = np.column_stack([np.convolve(padded[:, k], kernel, mode="valid") for k in (0, 1)])
        return np.vstack([out, out[:1]])
    # Reflect about the end points (odd reflection) so the ends stay fixed and straight.
    head = 2 * points[0] - points[1 : half + 1][::-1]
    tail = 2 * points[-1] - points[-half - 1 : -1][::-1]
    if len(head) < half or len(tail) < half:
        return points
    padded = np.concatenate([head, points, tail])
    return np.column_stack([np.convolve(padded[:, k], kernel, mode="valid") for k in (0, 1)])


def simplify(points: np.ndarray, tolerance: float) -> np.ndarray:
    """Ramer–Douglas–Peucker simplification; a closed polyline stays closed.

    Parameters
    ----------
    points : ndarray, shape (N, 2)
    tolerance : float
        Largest distance (px) of a dropped point from the simplified polyline.
    """
    if tolerance <= 0 or len(points) < 3:
        return points
    closed = len(points) > 3 and same_point(points[0], points[-1])
    if closed:
        far = int(np.argmax(((points - points[0]) ** 2).sum(axis=1)))
        first, second = _rdp(points[: far + 1], tolerance), _rdp(points[far:], tolerance)
        return np.vstack([first, second[1:]])
    return _rdp(points, tolerance)


def _rdp(points: np.ndarray, tolerance: float) -> np.ndarray:
    if len(points) < 3:
        return points
    out = cv2.approxPolyDP(points.astype(np.float32).reshape(-1, 1, 2), tolerance, False)
    return out.reshape(-1, 2).astype(np.float64)


def _junction_degrees(branches: list[Branch]) -> dict[int, int]:
    degree: dict[int, int] = {}
    for branch in branches:
        for e in branch.ends:
            if e >= 0:
                degree[e] = degree.get(e, 0) + 1
    return degree


def _prune_spurs(branches: list[Branch], spur_length: int) -> list[Branch]:
    """Repeatedly remove, at each junction of degree >= 3, its shortest spur below ``spur_length``."""
    alive = list(branches)
    while True:
        degree = _junction_degrees(alive)
        shortest: dict[int, Branch] = {}
        for branch in alive:
            a, b = branch.ends
            if (a >= 0) == (b >= 0) or branch.n_pixels >= spur_length:
                continue
            node = a if a >= 0 else b
            if degree.get(node, 0) >= 3 and (node not in shortest or branch.n_pixels < shortest[node].n_pixels):
                shortest[node] = branch
        if not shortest:
            return alive
        doomed = {id(b) for b in shortest.values()}
        alive = [b for b in alive if id(b) not in doomed]


_STEPS = [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)]


def _extend_free_ends(branch: Branch, ink: np.ndarray, config: StrokeConfig) -> None:
    """Grow free ends (``-1``) over the ink ahead of them, at most ``extend_length`` pixels."""
    if branch.closed or branch.n_pixels < 3 or config.extend_length <= 0:
        return
    h, w = ink.shape
    for side in (0, 1):
        if branch.ends[side] >= 0:
            continue
        end = branch.points[0] if side == 0 else branch.points[-1]
        direction = end_direction(branch.points, side == 0, config.tangent_length)
        grown = []
        here = np.rint(end).astype(int)
        for _ in range(config.extend_length):
            # Step to the ink neighbour most straight ahead (within 60° of the end direction).
            best, best_dot = None, 0.5
            for dx, dy in _STEPS:
                x, y = here[0] + dx, here[1] + dy
                dot = (dx * direction[0] + dy * direction[1]) / np.hypot(dx, dy)
                if dot > best_dot and 0 <= x < w and 0 <= y < h and ink[y, x]:
                    best, best_dot = (x, y), dot
            if best is None:
                break
            here = np.array(best)
            grown.append(here.astype(np.float64))
        if grown:
            grown = np.asarray(grown)
            if side == 0:
                branch.points = np.vstack([grown[::-1], branch.points])
            else:
                branch.points = np.vstack([branch.points, grown])


def _pair_at_junctions(branches: list[Branch], centres: np.ndarray, span: int, max_turn: float) -> dict:
    """Link, at every junction, the branch ends that continue each other most straightly.

    Returns a symmetric map ``(branch index, side) -> (branch index, side)``.
    """
    at_node: dict[int, list[tuple[int, int]]] = {}
    for i, branch in enumerate(branches):
        for side, node in enumerate(branch.ends):
            if node >= 0:
                at_node.setdefault(node, []).append((i, side))
    links: dict[tuple[int, int], tuple[int, int]] = {}
    for node, ends in at_node.items():
        if len(ends) < 2:
            continue
        centre = centres[node]
        dirs = []
        for i, side in ends:
            pts = branches[i].points if side == 0 else branches[i].points[::-1]
            k = min(span, len(pts)) - 1
            vec = pts[k] - centre
            norm = np.hypot(*vec)
            dirs.append(vec / norm if norm > 0 else vec)
        pairs = sorted(
            ((float(np.dot(dirs[a], dirs[b])), a, b) for a in range(len(ends)) for b in range(a + 1, len(ends))),
        )
        used: set[int] = set()
        # Directions point away from the junction: a straight continuation has dot product −1.
        limit = -np.cos(np.radians(max_turn)) if len(ends) > 2 else 1.0
        for dot, a, b in pairs:  # most opposite directions (straightest continuation) first
            if a in used or b in used or dot > limit + 1e-9:
                continue
            used.update((a, b))
            links[ends[a]] = ends[b]
            links[ends[b]] = ends[a]
    return links


def _join_touching_ends(branches: list[Branch], links: dict, distance: float) -> None:
    """Link free ends (``-1``) that lie within ``distance`` of each other, nearest first."""
    if distance <= 0:
        return
    slots, points = [], []
    for i, branch in enumerate(branches):
        if branch.closed:
            continue
        for side in (0, 1):
            if branch.ends[side] < 0 and (i, side) not in links:
                slots.append((i, side))
                points.append(branch.points[0] if side == 0 else branch.points[-1])
    if len(slots) < 2:
        return
    pts = np.asarray(points)
    pairs = close_pairs(pts, distance + 1e-9)
    if len(pairs) == 0:
        return
    a_idx, b_idx = pairs[:, 0], pairs[:, 1]
    gaps = np.hypot(*(pts[a_idx] - pts[b_idx]).T)
    for k in np.lexsort((b_idx, a_idx, gaps)):
        a, b = slots[a_idx[k]], slots[b_idx[k]]
        if a in links or b in links:
            continue
        if a[0] == b[0] and branches[a[0]].n_pixels < 4 * max(distance, 1.0):
            continue  # the two ends of a tiny fragment: not a loop
        links[a] = b
        links[b] = a


def _branch_polyline(branch: Branch, centres: np.ndarray) -> np.ndarray:
    parts = []
    if branch.ends[0] >= 0:
        parts.append(centres[branch.ends[0]][None])
    parts.append(branch.points)
    if branch.ends[1] >= 0:
        parts.append(centres[branch.ends[1]][None])
    return np.vstack(parts)


def _assemble(branches: list[Branch], centres: np.ndarray, links: dict) -> list[np.ndarray]:
    """Follow the links from branch to branch and concatenate each chain into one polyline."""
    polylines = [_branch_polyline(b, centres) for b in branches]
    visited = [False] * len(branches)
    out = []

    def walk(start: int, entry_side: int) -> tuple[np.ndarray, bool]:
        parts, i, side = [], start, entry_side
        while True:
            visited[i] = True
            pts = polylines[i] if side == 0 else polylines[i][::-1]
            if parts and same_point(parts[-1][-1], pts[0]):
                pts = pts[1:]
            parts.append(pts)
            nxt = links.get((i, 1 - side))
            if nxt is None:
                return np.vstack(parts), False
            i, side = nxt
            if i == start and side == entry_side:
                return np.vstack(parts), True
            if visited[i]:
                return np.vstack(parts), False

    # Open chains first: start at a branch end that has no link.
    for i, branch in enumerate(branches):
        for side in (0, 1):
            if not visited[i] and not branch.closed and (i, side) not in links:
                pts, _ = walk(i, side)
                out.append(pts)
    # What is left is made of loops.
    for i, branch in enumerate(branches):
        if not visited[i]:
            pts, closed = walk(i, 0)
            if (closed or branch.closed) and not same_point(pts[0], pts[-1]):
                pts = np.vstack([pts, pts[:1]])
            out.append(pts)
    return out
