"""The solvers behind ``--solver``, all on one :class:`~robocodraw.planning.problem.Problem`."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.planning.problem import Problem
from robocodraw.planning.rkga import RKGAConfig, rkga
from robocodraw.planning.search import greedy, improve

EXACT_DEFAULT_LIMIT = 60.0
#: Seconds LKH gets when no time limit is given (74 strokes take 0.06 s, 2000 strokes 1 % of the bound in 30 s).
LKH_DEFAULT_LIMIT = 60.0


class Solver(str, Enum):
    """Drawing-path solvers: greedy, greedy + local search, the paper's RKGA, LKH-3, and exact."""

    GREEDY = "greedy"
    GREEDY_2OPT = "greedy-2opt"
    GREEDY_LK = "greedy-lk"
    RKGA_2OPT = "rkga-2opt"
    RKGA_LK = "rkga-lk"
    LKH = "lkh"
    EXACT = "exact"


#: LKH-3 reaches the proven optimum at 74 strokes in under 0.1 s and is the best at 500 and 2000
#: strokes (docs/benchmarks.md); the paper's RKGA + LK matches its quality at 74 strokes, 5-7x slower.
DEFAULT_SOLVER = Solver.LKH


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
) -> SolveResult:
    """Solve ``problem`` with ``solver``.

    Parameters
    ----------
    problem : Problem
        The instance.
    solver : Solver
        Which algorithm.
    seed : int
        Seed of the randomised solvers (RKGA, LKH).
    time_limit : float, optional
        Seconds for the whole solve. Greedy and the first local search always run to the end
        (milliseconds at 74 strokes, 0.6 s at 2000); the RKGA checks the limit between batches of
        individuals; LKH gets what is left as its ``TIME_LIMIT`` (by default
        :data:`LKH_DEFAULT_LIMIT`); ``exact`` defaults to 60 s and then returns its best tour, unproved.
    rkga_config : RKGAConfig, optional
        RKGA parameters (the paper's by default).
    """
    solver = Solver(solver)
    if time_limit is not None and not (math.isfinite(time_limit) and time_limit > 0):
        raise RobocodrawError("time limit must be a positive number of seconds")
    t0 = time.perf_counter()
    info: dict = {}
    if problem.n_items == 0:
        return SolveResult(np.zeros(0, np.int64), 0.0, 0.0, info)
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
        found, info = rkga(problem, config, seed=seed, time_limit=left, start_tour=start)
        if problem.tour_cost(found) <= problem.tour_cost(tour):
            tour = found
    if solver == Solver.LKH:
        from robocodraw.planning.lkh import solve_lkh

        left = max(0.01, (time_limit or LKH_DEFAULT_LIMIT) - (time.perf_counter() - t0))
        found = solve_lkh(problem, problem.tour_cost(tour), seed=seed, time_limit=left)
        info["lkh_tour"] = found is not None  # False: LKH ran out of time first; greedy + local search kept
        if found is not None and problem.tour_cost(found) <= problem.tour_cost(tour):
            tour = found
    if solver == Solver.EXACT:
        from robocodraw.planning.exact import solve_exact

        left = (time_limit or EXACT_DEFAULT_LIMIT) - (time.perf_counter() - t0)
        tour, info = solve_exact(problem, problem.canonical(tour), time_limit=max(left, 0.1))
    tour = problem.canonical(tour)
    problem.check_tour(tour)
    return SolveResult(tour, problem.tour_cost(tour), time.perf_counter() - t0, info)
