"""The one problem type every solver works on: items with choices over a point-to-point cost matrix.

A drawing with K strokes becomes 2K + 1 points (home, then each stroke's start and end) and K + 1
items: home (one choice) and each stroke (two choices: drawn end to start, integer key 0, or start
to end, integer key 1, as in the paper). A GTSP becomes one item per cluster with one choice per
node. Any per-transition objective that gives a symmetric cost between two points plugs in.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from robocodraw.errors import RobocodrawError

#: Lin–Kernighan's reach in every solver's local search: the longest chain of moves, and the first
#: moves tried from each edge. Here, beside the problem, so that the solvers and the numba kernels
#: read them without importing each other (or numba).
LK_DEPTH = 30
LK_BREADTH = 5

TransitionCost = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""Vectorised cost of moving the pen up from points ``a`` to points ``b`` (both ``(M, 2)``) -> ``(M,)``."""


@dataclass(frozen=True, eq=False)
class Problem:
    """Items with choices over a symmetric cost matrix (see :mod:`robocodraw.planning._kernels`).

    Attributes
    ----------
    cost : ndarray
        ``(P, P)`` symmetric float matrix between points.
    cin, cout, crev, citem : ndarray
        Per choice: entry point, exit point, reversed choice, item.
    item_start : ndarray
        Choices of item ``i`` are ``item_start[i]:item_start[i + 1]``.
    pitem : ndarray
        Item of every point.
    neighbours : ndarray
        ``(P, m)`` nearest points of other items, by cost (-1 pads).
    fixed_first : int
        Item that a written-out tour starts with (home), or -1.
    node_ids : ndarray or None
        For a GTSP, the original node number of every point.
    """

    cost: np.ndarray
    cin: np.ndarray
    cout: np.ndarray
    crev: np.ndarray
    citem: np.ndarray
    item_start: np.ndarray
    pitem: np.ndarray
    neighbours: np.ndarray
    fixed_first: int = -1
    node_ids: np.ndarray | None = None

    @property
    def n_items(self) -> int:
        """Number of items (clusters), home included."""
        return int(self.item_start.size - 1)

    def tour_cost(self, tour: np.ndarray) -> float:
        """Cost of a cyclic tour of choice indices."""
        from robocodraw.planning._kernels import tour_cost

        return float(tour_cost(self.cost, self.cin, self.cout, np.asarray(tour, np.int64)))

    def canonical(self, tour: np.ndarray) -> np.ndarray:
        """The tour rotated so that the fixed first item (if any) comes first."""
        tour = np.asarray(tour, np.int64)
        if self.fixed_first < 0 or tour.size == 0:
            return tour
        p0 = int(np.flatnonzero(self.citem[tour] == self.fixed_first)[0])
        return np.roll(tour, -p0)

    def check_tour(self, tour: np.ndarray) -> None:
        """Raise ``ValueError`` unless ``tour`` visits every item exactly once with one of its choices."""
        tour = np.asarray(tour, np.int64)
        if tour.shape != (self.n_items,) or tour.min(initial=0) < 0 or tour.max(initial=0) >= self.cin.size:
            raise ValueError("tour has the wrong length or a choice out of range")
        if np.unique(self.citem[tour]).size != self.n_items:
            raise ValueError("tour visits an item twice")


@dataclass(frozen=True)
class PixelCost:
    """The paper's cost: Euclidean pen-up travel plus ``lift_cost`` when it is longer than
    ``lift_threshold`` (a :data:`TransitionCost`)."""

    lift_cost: float = 30.0
    lift_threshold: float = 3.0

    def __call__(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        d = np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1])
        return d + self.lift_cost * (d > self.lift_threshold)


def pixel_cost(lift_cost: float = 30.0, lift_threshold: float = 3.0) -> PixelCost:
    """The paper's cost (see :class:`PixelCost`)."""
    return PixelCost(float(lift_cost), float(lift_threshold))


def cost_matrix(points: np.ndarray, transition_cost: TransitionCost, rows_per_call: int = 256) -> np.ndarray:
    """Symmetric ``(P, P)`` matrix of ``transition_cost`` between all points, evaluated in row blocks.

    Raises
    ------
    RobocodrawError
        If the cost is not finite, negative, or not symmetric.
    """
    n = len(points)
    out = np.empty((n, n), dtype=np.float64)
    for r0 in range(0, n, rows_per_call):
        r1 = min(n, r0 + rows_per_call)
        a = np.repeat(points[r0:r1], n, axis=0)
        b = np.tile(points, (r1 - r0, 1))
        vals = np.asarray(transition_cost(a, b), dtype=np.float64).reshape(-1)
        if vals.size != a.shape[0]:
            raise RobocodrawError("transition cost returned the wrong number of values")
        out[r0:r1] = vals.reshape(r1 - r0, n)
    if not np.isfinite(out).all() or (out < 0).any():
        raise RobocodrawError("transition cost must be finite and non-negative")
    if not np.allclose(out, out.T, rtol=1e-9, atol=1e-9):
        raise RobocodrawError("transition cost must be symmetric (cost(a, b) == cost(b, a))")
    return 0.5 * (out + out.T)


def neighbour_lists(cost: np.ndarray, pitem: np.ndarray, m: int) -> np.ndarray:
    """For every point, the ``m`` cheapest points of other items (-1 where fewer exist)."""
    n = cost.shape[0]
    m = max(1, min(m, n - 1))
    out = np.full((n, m), -1, dtype=np.int64)
    for r0 in range(0, n, 512):
        block = cost[r0 : r0 + 512].copy()
        rows = np.arange(r0, r0 + block.shape[0])
        block[pitem[rows][:, None] == pitem[None, :]] = np.inf
        idx = np.argpartition(block, m - 1, axis=1)[:, :m] if m < n else np.argsort(block, axis=1)[:, :m]
        vals = np.take_along_axis(block, idx, axis=1)
        order = np.argsort(vals, axis=1, kind="stable")
        idx = np.take_along_axis(idx, order, axis=1)
        vals = np.take_along_axis(vals, order, axis=1)
        idx[~np.isfinite(vals)] = -1
        out[r0 : r0 + block.shape[0]] = idx
    return out


def drawing_problem(
    starts: np.ndarray, ends: np.ndarray, home: Sequence[float], transition_cost: TransitionCost, neighbours: int = 8
) -> Problem:
    """The GTSP of drawing K strokes (start and end points given) from and back to ``home``."""
    starts = np.asarray(starts, np.float64).reshape(-1, 2)
    ends = np.asarray(ends, np.float64).reshape(-1, 2)
    k = len(starts)
    points = np.empty((2 * k + 1, 2))
    points[0] = home
    points[1::2] = starts
    points[2::2] = ends
    cost = cost_matrix(points, transition_cost)
    n_choice = 2 * k + 1
    cin = np.empty(n_choice, np.int64)
    cout = np.empty(n_choice, np.int64)
    crev = np.empty(n_choice, np.int64)
    citem = np.empty(n_choice, np.int64)
    cin[0] = cout[0] = crev[0] = citem[0] = 0
    s = np.arange(k)
    rev, fwd = 1 + 2 * s, 2 + 2 * s  # choice index: key integer part 0 = reversed, 1 = forward
    cin[rev], cout[rev] = 2 + 2 * s, 1 + 2 * s
    cin[fwd], cout[fwd] = 1 + 2 * s, 2 + 2 * s
    crev[rev], crev[fwd] = fwd, rev
    citem[rev] = citem[fwd] = s + 1
    item_start = np.concatenate([[0], 1 + 2 * np.arange(k + 1)]).astype(np.int64)
    pitem = np.concatenate([[0], np.repeat(s + 1, 2)]).astype(np.int64)
    nbr = neighbour_lists(cost, pitem, neighbours)
    return Problem(cost, cin, cout, crev, citem, item_start, pitem, nbr, fixed_first=0)


def gtsp_problem(cost: np.ndarray, clusters: Sequence[Sequence[int]], neighbours_per_cluster: int = 8) -> Problem:
    """A general (symmetric) GTSP: visit one node of every cluster; nodes are 0-based indices of ``cost``."""
    cost = np.asarray(cost, np.float64)
    nodes = np.concatenate([np.asarray(c, np.int64) for c in clusters]) if clusters else np.zeros(0, np.int64)
    if nodes.size == 0 or np.unique(nodes).size != nodes.size:
        raise RobocodrawError("GTSP clusters must be non-empty and disjoint")
    sizes = np.array([len(c) for c in clusters])
    item_start = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    citem = np.repeat(np.arange(len(clusters)), sizes).astype(np.int64)
    # points are re-indexed so that point index == choice index
    sub = cost[np.ix_(nodes, nodes)]
    sub = 0.5 * (sub + sub.T)
    ids = np.arange(nodes.size, dtype=np.int64)
    mean_size = nodes.size / len(clusters)
    nbr = neighbour_lists(sub, citem, int(np.ceil(neighbours_per_cluster * mean_size)))
    return Problem(sub, ids, ids.copy(), ids.copy(), citem, item_start, citem.copy(), nbr, -1, nodes)
