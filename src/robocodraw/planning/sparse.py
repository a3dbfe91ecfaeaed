"""The sparse engine: drawings of any size without a cost matrix (memory and time about linear in K).

1. Candidate lists: the ``neighbours`` nearest endpoints of every endpoint (a k-d tree above
   :data:`BRUTE_FORCE_POINTS` points, else one numpy distance block).
2. Construction: greedy matching over the candidate edges (cheapest first, no cycle, each stroke
   end takes one edge, home two), fragments chained by nearest free end.
3. Local search: 2-opt, or-opt (1-3 strokes moved, either way round, a stroke flipped in place)
   and Lin–Kernighan chains of 2-opt moves, on the candidate lists with a work queue (don't-look bits).
4. Iterated local search until the time limit or a stall: a random segment swap in a window of
   the tour, local search from its ends, kept when the tour got cheaper (or, with a slack, not much
   dearer: a walk near the best tour, which is kept aside).

Steps 2-4 run in C (``_sparse_engine.c``, compiled at install, loaded with ctypes in about a
millisecond), so a cold process plans a small drawing in a few tenths of a second.

The cost must depend on the pen-up distance only (:class:`RadialCost`): the paper's pixel cost
exactly, any other such cost (the robot's seconds) through a table sampled every
``max distance / TABLE_SIZE``; the plan's reported cost is always recomputed with the real one.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.planning.problem import PixelCost, TransitionCost

#: Up to this many points the candidate lists come from one numpy distance block (no scipy import).
BRUTE_FORCE_POINTS = 3000
#: Samples of a tabulated distance cost.
TABLE_SIZE = 1 << 16
#: Bytes the engine needs per point, an upper estimate (candidate lists and their costs, the k-d
#: tree and its query, tour, queues; measured: 720-1100 including the interpreter's own growth).
BYTES_PER_POINT = 1200

Progress = Callable[[float, float], None]
"""``progress(fraction_of_time_limit_used, current_cost)``, called between rounds."""


@dataclass(frozen=True, eq=False)
class RadialCost:
    """A pen-up cost of the distance ``d`` only: ``d + lift * (d > threshold)`` when ``table`` is
    empty, else ``table`` sampled every ``1 / inv_step`` (linear in between)."""

    lift: float = 0.0
    threshold: float = 0.0
    table: np.ndarray = field(default_factory=lambda: np.zeros(0))
    inv_step: float = 1.0

    def of_distance(self, d: np.ndarray) -> np.ndarray:
        """The cost of distances ``d`` (numpy; the kernels compute the same)."""
        if self.table.size == 0:
            return d + self.lift * (d > self.threshold)
        x = d * self.inv_step
        k = np.minimum(x.astype(np.int64), self.table.size - 2)
        return self.table[k] + (x - k) * (self.table[k + 1] - self.table[k])


def radial_cost(transition_cost: TransitionCost, points: np.ndarray, seed: int = 0) -> RadialCost | None:
    """The :class:`RadialCost` equal to ``transition_cost`` on ``points``, or ``None`` when the cost
    depends on more than the distance (checked on 512 random pairs) or cannot be tabulated."""
    if isinstance(transition_cost, PixelCost):
        return RadialCost(transition_cost.lift_cost, transition_cost.lift_threshold)
    n = len(points)
    span = float(np.ptp(points, axis=0).max(initial=0.0)) if n else 0.0
    dmax = max(np.sqrt(2.0) * span, 1.0) * 1.001
    rng = np.random.default_rng(seed)
    i, j = rng.integers(0, n, 512), rng.integers(0, n, 512)
    d = np.hypot(*(points[i] - points[j]).T)
    zero = np.zeros((512, 2))
    try:
        real = np.asarray(transition_cost(points[i], points[j]), np.float64).reshape(-1)
        along = np.asarray(transition_cost(zero, np.column_stack([d, np.zeros(512)])), np.float64).reshape(-1)
    except (ValueError, TypeError):
        return None
    if real.shape != (512,) or along.shape != (512,) or not np.allclose(real, along, rtol=1e-9, atol=1e-9):
        return None
    grid = np.arange(TABLE_SIZE + 1) * (dmax / TABLE_SIZE)
    table = np.asarray(transition_cost(np.zeros((grid.size, 2)), np.column_stack([grid, np.zeros(grid.size)])),
                       np.float64).reshape(-1)
    if table.shape != grid.shape or not np.isfinite(table).all() or (table < 0).any():
        raise RobocodrawError("transition cost must be finite and non-negative")
    return RadialCost(table=table, inv_step=TABLE_SIZE / dmax)


@dataclass(frozen=True)
class SparseConfig:
    """Settings of :func:`solve_sparse`.

    Attributes
    ----------
    neighbours : int
        Candidate endpoints per endpoint.
    or_length : int
        Most strokes an or-opt move carries.
    lk_depth : int
        Longest Lin–Kernighan chain of 2-opt moves (1: none).
    window : int
        Longest segment (tour positions) a kick swaps.
    stall_kicks_per_point, min_stall_kicks : float, int
        Stop after this many kicks per point (at least ``min_stall_kicks``) in a row without a new
        best tour.
    slack : float
        A kick is kept when the tour costs less than ``slack`` mean edges more than before
        (a random walk near the best tour, which is kept aside); 0: only when it gets cheaper.
    slack_points : int
        Above this many points, ``slack`` is 0 (keeping the best tour aside costs O(points)).
    small_slack, small_points : float, int
        The slack up to ``small_points`` points (a wider walk finds the optimum of small drawings).
    """

    neighbours: int = 8
    or_length: int = 3
    lk_depth: int = 15
    window: int = 200
    stall_kicks_per_point: float = 40.0
    min_stall_kicks: int = 20000
    slack: float = 0.2
    slack_points: int = 10**7
    small_slack: float = 1.0
    small_points: int = 500


def memory_needed(n_points: int) -> int:
    """Bytes :func:`solve_sparse` needs for ``n_points`` points (upper estimate)."""
    return BYTES_PER_POINT * n_points


def candidate_lists(points: np.ndarray, partner: np.ndarray, m: int, cost: RadialCost) -> np.ndarray:
    """For every point, its ``m`` cheapest other points, its stroke's other end excluded (-1 pads)."""
    n = len(points)
    m = max(1, min(m, n - 2))
    k = min(m + 2, n)
    if n <= BRUTE_FORCE_POINTS:
        d2 = ((points[:, None, :] - points[None, :, :]) ** 2).sum(axis=2)
        idx = np.argpartition(d2, k - 1, axis=1)[:, :k] if k < n else np.tile(np.arange(n), (n, 1))
        dist = np.sqrt(np.take_along_axis(d2, idx, axis=1))
    else:
        from scipy.spatial import cKDTree

        dist, idx = cKDTree(points).query(points, k=k)
    rows = np.arange(n)[:, None]
    bad = (idx == rows) | (idx == partner[:, None]) | (idx >= n)
    c = np.where(bad, np.inf, cost.of_distance(np.where(bad, 0.0, dist)))
    order = np.argsort(c, axis=1, kind="stable")[:, :m]
    out = np.take_along_axis(idx, order, axis=1).astype(np.int64)
    out[~np.isfinite(np.take_along_axis(c, order, axis=1))] = -1
    return out


def solve_sparse(
    points: np.ndarray,
    cost: RadialCost,
    seed: int = 0,
    time_limit: float | None = None,
    progress: Progress | None = None,
    config: SparseConfig | None = None,
) -> tuple[np.ndarray, dict]:
    """Tour of a drawing's points (home = point 0, stroke ``s`` = points ``1 + 2s`` and ``2 + 2s``).

    Parameters
    ----------
    points : ndarray (2K + 1, 2)
        Home, then each stroke's start and end.
    cost : RadialCost
        Pen-up cost of a distance.
    seed : int
        Seed of the kicks.
    time_limit : float, optional
        Seconds; construction and the first local optimum always finish. The kicks also stop on a
        stall (``config.stall_kicks_per_point`` kicks per point without a gain).
    progress : callable, optional
        Called between rounds (see :data:`Progress`).
    config : SparseConfig, optional
        Engine settings.

    Returns
    -------
    tour : ndarray
        Points in drawing order from home; each stroke's two ends adjacent.
    info : dict
        ``kicks``, ``cost`` (the engine's), ``construction_cost``, ``seconds_to_local_optimum``.
    """
    from robocodraw.planning._sparse_c import SparseProblem, random_state

    config = config or SparseConfig()
    t0 = time.perf_counter()
    deadline = None if time_limit is None else t0 + time_limit
    P = np.ascontiguousarray(points, np.float64)
    n = len(P)
    if n < 3:
        return np.arange(n, dtype=np.int64), {"kicks": 0}
    partner = np.full(n, -1, np.int64)
    partner[1::2] = np.arange(2, n, 2)
    partner[2::2] = np.arange(1, n, 2)
    nbr = candidate_lists(P, partner, config.neighbours, cost)
    problem = SparseProblem(P, partner, nbr, cost.lift, cost.threshold, cost.table, cost.inv_step)
    tour = _greedy_tour(problem, P, nbr, cost)
    info: dict = {"construction_cost": problem.tour_cost(tour)}

    def report(current: float) -> None:
        if progress is not None:
            used = (time.perf_counter() - t0) / time_limit if time_limit else 0.0
            progress(min(1.0, used), current)

    pos = _local_optimum(problem, tour, info["construction_cost"], config, report)
    info["seconds_to_local_optimum"] = time.perf_counter() - t0
    tour, kicks = _kicks(problem, tour, pos, random_state(seed), deadline, config, report)
    tour = np.roll(tour, -int(np.flatnonzero(tour == 0)[0]))
    info.update(kicks=kicks, cost=problem.tour_cost(tour))
    return tour, info


def _greedy_tour(problem, P: np.ndarray, nbr: np.ndarray, cost: RadialCost) -> np.ndarray:
    """Greedy matching over the candidate edges (each pair once), cheapest first."""
    n = len(P)
    eu = np.repeat(np.arange(n, dtype=np.int64), nbr.shape[1])
    ev = nbr.reshape(-1)
    keep = (ev >= 0) & (eu != ev)
    eu, ev = np.minimum(eu[keep], ev[keep]), np.maximum(eu[keep], ev[keep])
    key = np.unique(eu * n + ev)
    eu, ev = key // n, key % n
    ec = cost.of_distance(np.hypot(*(P[eu] - P[ev]).T))
    return problem.greedy_matching(np.argsort(ec, kind="stable").astype(np.int64), eu, ev)


def _local_optimum(problem, tour: np.ndarray, current: float, config: SparseConfig,
                   report: Callable[[float], None]) -> np.ndarray:
    """Local search on ``tour`` (in place) from a full work queue until it empties; returns the positions."""
    n = len(tour)
    pos = np.empty(n, np.int64)
    pos[tour] = np.arange(n)
    queue = tour.copy()
    inq = np.ones(n, np.bool_)
    head, count = 0, n
    while count > 0:
        gain, head, count = problem.local_search(tour, pos, queue, inq, head, count, 50_000, config.or_length,
                                                 config.lk_depth)
        current -= gain
        report(current)
    return pos


def _kicks(problem, tour: np.ndarray, pos: np.ndarray, rng, deadline: float | None, config: SparseConfig,
           report: Callable[[float], None]) -> tuple[np.ndarray, int]:
    """Iterated local search until ``deadline`` or a stall; returns the tour kept and the kicks made."""
    n = len(tour)
    log = np.zeros((1 << 16, 2), np.int64)
    kicks, stall, batch = 0, 0, 64
    stall_limit = max(config.stall_kicks_per_point * n, config.min_stall_kicks)
    current = problem.tour_cost(tour)
    best, best_tour = current, tour.copy()
    slack = config.small_slack if n <= config.small_points else config.slack if n <= config.slack_points else 0.0
    slack *= current / n
    while (deadline is None or time.perf_counter() < deadline) and stall < stall_limit:
        t1 = time.perf_counter()
        before = best
        current, best = problem.iterate(tour, pos, batch, config.window, config.or_length, config.lk_depth, log,
                                        current, slack, best_tour, best, rng)
        kicks += batch
        stall = 0 if best < before - 1e-9 * max(best, 1.0) else stall + batch
        now = time.perf_counter()
        # about 0.05 s per call (less near the deadline), growing at most 4x: time checks stay fine-grained
        span = 0.05 if deadline is None else min(0.05, max(deadline - now, 0.0))
        batch = int(min(max(batch / max(now - t1, 1e-6) * span, 16), 4 * batch, 1 << 20))
        report(current)
    return (best_tour if slack > 0 else tour), kicks
