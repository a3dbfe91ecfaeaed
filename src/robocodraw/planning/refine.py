"""Local search on a plan under a full matrix of transition costs: 2-opt (a flipped run of strokes,
one stroke included) and moves of one stroke to another place, either way round.

The solvers price a transition by the two points alone. Some prices need more: a pen-down join
of two strokes costs the arm more at a hairpin than on a straight continuation, which the
strokes' end directions decide. :func:`refine_order` takes such a matrix (e.g.
:func:`robocodraw.robot.time_prices.time_cost_matrix`) and improves a solved plan under it.
"""

from __future__ import annotations

import numpy as np

#: Most strokes :func:`refine_order` is run on (its matrix has (2K + 1)² entries and a pass K² moves).
MAX_REFINE_STROKES = 400


def tour_cost(order: list[int], reversed_: list[bool], cost: np.ndarray) -> float:
    """Cost of home -> the strokes in order -> home under a ``(2K + 1, 2K + 1)`` matrix."""
    points = [_points_at(order, reversed_, i) for i in range(len(order))]
    exits = [0] + [x for _, x in points]
    entries = [e for e, _ in points] + [0]
    return float(np.asarray(cost)[exits, entries].sum())


def refine_order(order: list[int], reversed_: list[bool], cost: np.ndarray, blocks: list[tuple[int, int]] | None = None,
                 max_passes: int = 50) -> tuple[list[int], list[bool]]:
    """Improve a drawing order under a symmetric matrix of transition costs, move by move.

    Parameters
    ----------
    order, reversed_ : list
        The plan's strokes in drawing order and whether each is drawn backwards.
    cost : ndarray (2K + 1, 2K + 1)
        Symmetric cost from each point to each (points: home, then each stroke's start and end).
    blocks : list of (start, stop), optional
        Ranges of drawing positions that moves stay within (the layers); default: one block.
    max_passes : int
        Most passes over all moves (each pass applies every improving move it finds).

    Returns
    -------
    (order, reversed_)
        No costlier than the input under ``cost``.
    """
    order, rev = list(order), [bool(r) for r in reversed_]
    k = len(order)
    if k == 0:
        return order, rev
    c = np.asarray(cost, np.float64).tolist()
    blocks = blocks or [(0, k)]
    eps = 1e-9
    for _ in range(max_passes):
        improved = False
        for lo, hi in blocks:
            improved |= _two_opt(order, rev, c, lo, hi, eps)
            improved |= _move_one(order, rev, c, lo, hi, eps)
        if not improved:
            break
    return order, rev


def _points_at(order: list[int], rev: list[bool], i: int) -> tuple[int, int]:
    """(entry, exit) point of the stroke at position ``i``; home (0, 0) outside the plan."""
    if i < 0 or i >= len(order):
        return 0, 0
    s, r = order[i], rev[i]
    return 1 + 2 * s + int(r), 2 + 2 * s - int(r)


def _two_opt(order: list[int], rev: list[bool], c: list[list[float]], lo: int, hi: int, eps: float) -> bool:
    """Flip runs ``i..j`` of the block that shorten the tour (``i == j`` flips one stroke)."""
    improved = False
    for i in range(lo, hi):
        before = _points_at(order, rev, i - 1)[1]
        for j in range(i, hi):
            entry_i, _ = _points_at(order, rev, i)
            _, exit_j = _points_at(order, rev, j)
            after = _points_at(order, rev, j + 1)[0]
            delta = c[before][exit_j] + c[entry_i][after] - c[before][entry_i] - c[exit_j][after]
            if delta < -eps:
                order[i : j + 1] = order[i : j + 1][::-1]
                rev[i : j + 1] = [not r for r in rev[i : j + 1][::-1]]
                improved = True
    return improved


def _move_one(order: list[int], rev: list[bool], c: list[list[float]], lo: int, hi: int, eps: float) -> bool:
    """Move single strokes to another place of the block (either way round) where that is cheaper."""
    improved = False
    for i in range(lo, hi):
        entry, exit_ = _points_at(order, rev, i)
        before, after = _points_at(order, rev, i - 1)[1], _points_at(order, rev, i + 1)[0]
        saved = c[before][entry] + c[exit_][after] - c[before][after]
        stroke, backwards = order.pop(i), rev.pop(i)
        best, best_at, best_rev = saved - eps, i, backwards
        for j in range(lo, hi):  # insert at position j of the shortened list (hi - 1: the block's end)
            left, right = _points_at(order, rev, j - 1)[1], _points_at(order, rev, j)[0]
            for r in (False, True):
                added = c[left][1 + 2 * stroke + int(r)] + c[2 + 2 * stroke - int(r)][right] - c[left][right]
                if added < best:
                    best, best_at, best_rev = added, j, r
        order.insert(best_at, stroke)
        rev.insert(best_at, best_rev)
        improved |= best < saved - eps
    return improved
