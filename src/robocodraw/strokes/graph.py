"""A thinned line image as a graph: junctions (clusters of junction pixels) joined by pixel chains."""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

_RING = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]
_FORWARD = [(0, 1), (1, -1), (1, 0), (1, 1)]


@dataclass
class Branch:
    """An ordered 8-connected pixel chain of the skeleton between two ends.

    Attributes
    ----------
    points : ndarray, shape (N, 2)
        ``(x, y)`` pixel centres in order; junction centres are not included.
    ends : list of int
        The junction at the start and at the end of the chain, ``-1`` for a free line end.
    closed : bool
        The chain is a loop on its own (no junction, no end).
    """

    points: np.ndarray
    ends: list[int]
    closed: bool = False

    @property
    def n_pixels(self) -> int:
        """Number of skeleton pixels in the chain."""
        return len(self.points)


@dataclass
class SkeletonGraph:
    """Junctions and the chains between them.

    Attributes
    ----------
    centres : ndarray, shape (J, 2)
        ``(x, y)`` of each junction: its pixel nearest the centroid of the cluster.
    branches : list of Branch
    junction_pixels : list of ndarray
        ``(x, y)`` pixels of each junction cluster.
    """

    centres: np.ndarray
    branches: list[Branch] = field(default_factory=list)
    junction_pixels: list[np.ndarray] = field(default_factory=list)


def _neighbour_count(mask: np.ndarray) -> np.ndarray:
    kernel = np.ones((3, 3), np.float32)
    kernel[1, 1] = 0
    counts = cv2.filter2D(mask.astype(np.float32), -1, kernel, borderType=cv2.BORDER_CONSTANT)
    return np.rint(counts).astype(np.int32) * mask


#: Up to this many chain pixels :func:`chain_order` walks them in Python (no SciPy import).
WALK_PIXELS = 50_000


def chain_order(n: int, rows: np.ndarray, cols: np.ndarray, first: np.ndarray) -> np.ndarray:
    """Depth-first order of ``n`` pixels joined by the edges ``rows[k] -> cols[k]`` (``rows < cols``), from each of ``first``.

    The order of SciPy's ``depth_first_order`` from a root joined to every pixel of ``first``
    (undirected): from each pixel, its lowest-numbered unvisited neighbour after it, else before it.
    Large skeletons use SciPy itself.
    """
    if n > WALK_PIXELS:
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import depth_first_order

        root = n
        graph = csr_matrix((np.ones(len(rows) + len(first), np.int8), (np.concatenate([rows, np.full(len(first), root)]),
                            np.concatenate([cols, first]))), shape=(n + 1, n + 1))
        return depth_first_order(graph, root, directed=False, return_predecessors=False)[1:]
    after: list[list[int]] = [[] for _ in range(n)]
    before: list[list[int]] = [[] for _ in range(n)]
    for a, b in sorted(zip(rows.tolist(), cols.tolist())):
        after[a].append(b)
    for b, a in sorted(zip(cols.tolist(), rows.tolist())):
        before[b].append(a)
    seen = bytearray(n)
    order: list[int] = []
    for start in sorted(first.tolist()):
        if seen[start]:
            continue
        seen[start] = 1
        order.append(start)
        stack = [start]
        while stack:
            node = stack[-1]
            step = next((m for m in after[node] if not seen[m]), None)
            if step is None:
                step = next((m for m in before[node] if not seen[m]), None)
            if step is None:
                stack.pop()
                continue
            seen[step] = 1
            order.append(step)
            stack.append(step)
    return np.asarray(order, np.int64)


def skeleton_graph(skeleton: np.ndarray) -> SkeletonGraph:
    """Split a 1-px skeleton at its junctions and trace each piece into an ordered chain.

    Junction pixels are skeleton pixels with three or more skeleton neighbours; 8-connected
    clusters of them form one junction. What remains falls apart into simple paths and
    simple loops, which are ordered by one depth-first traversal.

    Parameters
    ----------
    skeleton : ndarray of bool, shape (H, W)
        A thinned (1-px wide, 8-connected) line image.

    Returns
    -------
    SkeletonGraph
    """
    skel = skeleton.astype(bool)
    h, w = skel.shape
    junction = skel & (_neighbour_count(skel) >= 3)
    n_junctions, jlabels = cv2.connectedComponents(junction.astype(np.uint8), connectivity=8)
    centres, jpixels = _junction_centres(jlabels, n_junctions - 1)

    chain = skel & ~junction
    n_chains, clabels = cv2.connectedComponents(chain.astype(np.uint8), connectivity=8)
    if n_chains <= 1:
        return SkeletonGraph(centres, [], jpixels)
    ys, xs = np.nonzero(chain)
    n = len(ys)
    index = np.full((h + 2, w + 2), -1, dtype=np.int64)
    index[ys + 1, xs + 1] = np.arange(n)
    rows, cols = [], []
    for dy, dx in _FORWARD:
        other = index[ys + 1 + dy, xs + 1 + dx]
        ok = other >= 0
        rows.append(np.flatnonzero(ok))
        cols.append(other[ok])
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    degree = np.bincount(rows, minlength=n) + np.bincount(cols, minlength=n)
    labels = clabels[ys, xs]
    # One start pixel per chain: an end pixel (degree <= 1) if it has one, else any (a loop).
    order_key = np.where(degree <= 1, 0, 1) * (n + 1) + np.arange(n)
    by_label = np.lexsort((order_key, labels))
    first = by_label[np.r_[True, labels[by_label][1:] != labels[by_label][:-1]]]
    order = chain_order(n, rows, cols, first)
    ordered_labels = labels[order]
    cuts = np.flatnonzero(ordered_labels[1:] != ordered_labels[:-1]) + 1
    jpad = np.zeros((h + 2, w + 2), dtype=np.int32)
    jpad[1:-1, 1:-1] = jlabels
    branches = []
    for piece in np.split(order, cuts):
        pts = np.column_stack([xs[piece], ys[piece]]).astype(np.float64)
        start_j = _adjacent_junctions(jpad, ys[piece[0]], xs[piece[0]])
        end_j = _adjacent_junctions(jpad, ys[piece[-1]], xs[piece[-1]])
        if len(piece) == 1:
            both = start_j
            ends = [both[0] if both else -1, both[1] if len(both) > 1 else (both[0] if both else -1)]
            if len(both) == 1:
                ends = [both[0], -1]
        else:
            ends = [start_j[0] if start_j else -1, end_j[0] if end_j else -1]
        is_loop = ends == [-1, -1] and len(piece) >= 3 and degree[piece[0]] == 2 and degree[piece[-1]] == 2
        branches.append(Branch(pts, ends, closed=bool(is_loop)))
    return SkeletonGraph(centres, branches, jpixels)


def _adjacent_junctions(jpad: np.ndarray, y: int, x: int) -> list[int]:
    """Junction ids (0-based) 8-adjacent to pixel (y, x), nearest (4-adjacent) first."""
    found: list[int] = []
    for dy, dx in sorted(_RING, key=lambda d: abs(d[0]) + abs(d[1])):
        label = int(jpad[y + 1 + dy, x + 1 + dx])
        if label and (label - 1) not in found:
            found.append(label - 1)
    return found


def _junction_centres(jlabels: np.ndarray, count: int):
    if count <= 0:
        return np.zeros((0, 2)), []
    ys, xs = np.nonzero(jlabels)
    labels = jlabels[ys, xs] - 1
    order = np.argsort(labels, kind="stable")
    splits = np.flatnonzero(np.diff(labels[order])) + 1
    centres = np.zeros((count, 2))
    pixels = []
    for group in np.split(order, splits):
        pts = np.column_stack([xs[group], ys[group]]).astype(np.float64)
        mean = pts.mean(axis=0)
        centres[labels[group[0]]] = pts[np.argmin(((pts - mean) ** 2).sum(axis=1))]
        pixels.append(pts)
    return centres, pixels


class _UnionFind:
    def __init__(self, n: int):
        self.parent = list(range(n))

    def find(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def union(self, a: int, b: int) -> None:
        self.parent[self.find(a)] = self.find(b)


def merge_close_junctions(graph: SkeletonGraph, max_pixels: int) -> SkeletonGraph:
    """Count junctions joined by a chain of at most ``max_pixels`` pixels as one junction.

    Thinning a crossing of thick lines often leaves a tiny loop or bridge between several
    junction clusters; those chains are dropped and their junctions merged, with the centroid
    of all their pixels as the centre (a junction that merges with none keeps its centre).
    """
    n = len(graph.centres)
    uf = _UnionFind(n)
    kept = []
    for branch in graph.branches:
        a, b = branch.ends
        if a >= 0 and b >= 0 and branch.n_pixels <= max_pixels:
            uf.union(a, b)
        else:
            kept.append(branch)
    groups: dict[int, list[np.ndarray]] = {}
    for i in range(n):
        groups.setdefault(uf.find(i), []).append(graph.junction_pixels[i])
    new_id = {root: k for k, root in enumerate(groups)}
    pixels = [np.vstack(members) for members in groups.values()]
    centres = np.array([
        graph.centres[root] if len(groups[root]) == 1 else pixels[new_id[root]].mean(axis=0) for root in groups
    ]).reshape(-1, 2)
    branches = []
    for branch in kept:
        ends = [new_id[uf.find(e)] if e >= 0 else -1 for e in branch.ends]
        # A tiny loop from a junction back to itself is a hole in a knot, not a line.
        if ends[0] >= 0 and ends[0] == ends[1] and branch.n_pixels <= max_pixels:
            continue
        branches.append(Branch(branch.points, ends, branch.closed))
    return SkeletonGraph(centres, branches, pixels)
