"""The solvers behind ``--solver``: the dense ones on one :class:`~robocodraw.planning.problem.Problem`
(a cost matrix); ``sparse`` (:mod:`robocodraw.planning.sparse`) works on coordinates and is run by
:func:`robocodraw.planning.plan.plan_drawing`; ``auto`` picks one of them."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.planning.problem import Problem
from robocodraw.planning.rkga import RKGAConfig, rkga
from robocodraw.planning.search import greedy, improve

EXACT_DEFAULT_LIMIT = 60.0
#: Default time limits (seconds) by number of items, linear in between: a portrait plans in well
#: under a second, 10^5 strokes in under a minute with the set-up (the sparse engine reaches the
#: optimum of the 74-stroke benchmark instances in 0.05 s; docs/benchmarks.md).
DEFAULT_LIMITS = ((0, 0.03), (100, 0.1), (500, 2.8), (2000, 14.0), (10_000, 9.0), (100_000, 40.0))


#: Shortest default limit of the matrix solvers (the RKGA needs about 0.4 s for the optimum at 74 strokes).
DENSE_MIN_LIMIT = 1.0


def default_time_limit(n_items: int, dense: bool = False) -> float:
    """Seconds a solver gets when no time limit is given (see :data:`DEFAULT_LIMITS`; at least
    :data:`DENSE_MIN_LIMIT` for the matrix solvers)."""
    sizes, limits = zip(*DEFAULT_LIMITS)
    limit = float(np.interp(n_items, sizes, limits))
    return max(limit, DENSE_MIN_LIMIT) if dense else limit


class Solver(str, Enum):
    """Drawing-path solvers: ``auto`` (the default), the sparse engine, greedy, greedy + local search,
    the paper's RKGA, LKH-3 (optional, non-commercial licence) and exact."""

    AUTO = "auto"
    SPARSE = "sparse"
    GREEDY = "greedy"
    GREEDY_2OPT = "greedy-2opt"
    GREEDY_LK = "greedy-lk"
    RKGA_2OPT = "rkga-2opt"
    RKGA_LK = "rkga-lk"
    LKH = "lkh"
    EXACT = "exact"


#: ``auto``: the sparse engine for drawings (all MIT code; the optimum at 74 strokes, 10^5 strokes
#: in about a minute, docs/benchmarks.md); ``rkga-lk`` for GTSP files and costs of more than the
#: distance.
DEFAULT_SOLVER = Solver.AUTO
#: Solvers that need a cost matrix.
DENSE_SOLVERS = frozenset(Solver) - {Solver.AUTO, Solver.SPARSE}


@dataclass
class SolveResult:
    """A solved tour (choice indices, fixed first item first), its cost, the time and solver details."""

    tour: np.ndarray
    cost: float
    seconds: float
    info: dict = field(default_factory=dict)


def solve(
    problem: Problem,
    solver: Solver = DEFAULT_SOLVER,
    seed: int = 0,
    time_limit: float | None = None,
    rkga_config: RKGAConfig | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> SolveResult:
    """Solve ``problem`` (a cost matrix) with ``solver`` (``auto`` is ``rkga-lk`` here).

    Parameters
    ----------
    problem : Problem
        The instance.
    solver : Solver
        Which algorithm.
    seed : int
        Seed of the randomised solvers (RKGA, LKH).
    time_limit : float, optional
        Seconds for the whole solve (default :func:`default_time_limit`; ``exact`` 60 s, then its
        best tour, unproved). Greedy and the first local search always run to the end
        (milliseconds at 74 strokes, 0.6 s at 2000); the RKGA checks the limit between batches of
        individuals; LKH gets what is left as its ``TIME_LIMIT``.
    rkga_config : RKGAConfig, optional
        RKGA parameters (the paper's by default).
    progress : callable, optional
        ``progress(fraction of the time limit used, best cost)`` between RKGA generations.
    """
    solver = Solver(solver)
    if solver is Solver.AUTO:
        solver = Solver.RKGA_LK
    if solver is Solver.SPARSE:
        raise RobocodrawError("solver sparse needs a drawing's coordinates (plan_drawing), not a cost matrix")
    if time_limit is not None and not (math.isfinite(time_limit) and time_limit > 0):
        raise RobocodrawError("time limit must be a positive number of seconds")
    t0 = time.perf_counter()
    info: dict = {}
    if time_limit is None and solver is not Solver.EXACT:
        time_limit = default_time_limit(problem.n_items, dense=True)
    if problem.n_items == 0:
        return SolveResult(np.zeros(0, np.int64), 0.0, 0.0, info)
    if solver is not Solver.GREEDY:
        from robocodraw.planning._jit import require_numba

        require_numba(f"solver {solver.value}")
    tour = greedy(problem)
    if solver in (Solver.GREEDY_2OPT, Solver.RKGA_2OPT):
        tour = improve(problem, tour, lin_kernighan=False)
    elif solver in (Solver.GREEDY_LK, Solver.RKGA_LK, Solver.EXACT):
        tour = improve(problem, tour, lin_kernighan=True)
    if solver in (Solver.RKGA_2OPT, Solver.RKGA_LK, Solver.EXACT):
        config = replace(rkga_config or RKGAConfig(), level2=solver != Solver.RKGA_2OPT)
        left = None if time_limit is None else max(0.0, time_limit - (time.perf_counter() - t0))
        if solver == Solver.EXACT:
            left = 0.25 * (time_limit or EXACT_DEFAULT_LIMIT)
        start = tour if config.seed_with_greedy else None
        found, info = rkga(problem, config, seed=seed, time_limit=left, start_tour=start, progress=progress)
        if problem.tour_cost(found) <= problem.tour_cost(tour):
            tour = found
    if solver == Solver.LKH:
        from robocodraw.planning.lkh import solve_lkh

        left = max(0.01, time_limit - (time.perf_counter() - t0))
        found = solve_lkh(problem, problem.tour_cost(tour), seed=seed, time_limit=left)
        info["lkh_tour"] = found is not None  # False: LKH ran out of time first; greedy + LK kept
        if found is None:
            tour = improve(problem, tour, lin_kernighan=True)
        elif problem.tour_cost(found) <= problem.tour_cost(tour):
            tour = found
    if solver == Solver.EXACT:
        from robocodraw.planning.exact import solve_exact

        left = (time_limit or EXACT_DEFAULT_LIMIT) - (time.perf_counter() - t0)
        tour, info = solve_exact(problem, problem.canonical(tour), time_limit=max(left, 0.1))
    tour = problem.canonical(tour)
    problem.check_tour(tour)
    return SolveResult(tour, problem.tour_cost(tour), time.perf_counter() - t0, info)
