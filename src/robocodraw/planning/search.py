"""Greedy tours and local search on a :class:`~robocodraw.planning.problem.Problem`.

The first steps of every solver in :mod:`robocodraw.planning.solvers`, and LKH's fallback on tiny
problems (:mod:`robocodraw.planning.lkh`); a module of its own so that neither imports the other.
"""

from __future__ import annotations

import numpy as np

from robocodraw.planning.problem import LK_BREADTH, LK_DEPTH, Problem


def greedy(problem: Problem) -> np.ndarray:
    """Nearest free endpoint from the fixed first item (home), else from the first cluster."""
    from robocodraw.planning._kernels import greedy_tour

    p = problem
    return greedy_tour(p.cost, p.cin, p.cout, p.citem, p.item_start, max(p.fixed_first, 0))


def improve(problem: Problem, tour: np.ndarray, lin_kernighan: bool) -> np.ndarray:
    """Local search to a local optimum: 2-opt + single flips + or-opt, or Lin–Kernighan + choice DP + or-opt."""
    from robocodraw.planning._kernels import local_search

    p = problem
    tour = np.array(tour, np.int64)
    if lin_kernighan:
        local_search(p.cost, p.cin, p.cout, p.crev, p.citem, p.pitem, p.item_start, p.neighbours, tour,
                     LK_DEPTH, LK_BREADTH, True)
    else:
        local_search(p.cost, p.cin, p.cout, p.crev, p.citem, p.pitem, p.item_start, p.neighbours, tour,
                     1, p.neighbours.shape[1], False)
    return tour
