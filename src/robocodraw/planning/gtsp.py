"""Solving general GTSPs (clusters of any size) with the same solvers as drawings."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.planning.gtsplib import GTSPInstance
from robocodraw.planning.problem import gtsp_problem
from robocodraw.planning.rkga import RKGAConfig
from robocodraw.planning.solvers import Solver, solve

#: Seconds a GTSP solve gets by default: the RKGA's own stopping rule ends it first on GTSPLIB
#: (at most a few seconds up to 1000 nodes).
GTSP_DEFAULT_LIMIT = 120.0
GTSP_SOLVERS = (Solver.AUTO, Solver.GREEDY, Solver.GREEDY_2OPT, Solver.GREEDY_LK, Solver.RKGA_2OPT, Solver.RKGA_LK)


@dataclass
class GTSPResult:
    """A GTSP tour: one node (1-based, as in the file) per set, its cost and the solve time."""

    instance: str
    cost: float
    seconds: float
    tour: list[int]

    def to_dict(self) -> dict:
        """The JSON line printed by ``robocodraw gtsp``."""
        cost = int(round(self.cost)) if abs(self.cost - round(self.cost)) < 1e-6 else self.cost
        return {"instance": self.instance, "cost": cost, "seconds": round(self.seconds, 4), "tour": self.tour}


def solve_gtsp(instance: GTSPInstance, solver: Solver = Solver.AUTO, seed: int = 0,
               time_limit: float | None = None, rkga_config: RKGAConfig | None = None) -> GTSPResult:
    """Solve a GTSP instance (``auto``: ``rkga-lk`` on the cost matrix); ``sparse``, ``lkh`` and ``exact``
    are refused (they need two-ended strokes)."""
    solver = Solver(solver)
    if solver not in GTSP_SOLVERS:
        names = ", ".join(s.value for s in GTSP_SOLVERS)
        raise RobocodrawError(f"solver {solver.value} works on drawings only; for GTSP files use one of {names}")
    problem = gtsp_problem(instance.cost, instance.clusters)
    if problem.n_items == 1:
        c = int(np.argmin(np.diag(problem.cost)))
        return GTSPResult(instance.name, 0.0, 0.0, [int(problem.node_ids[c]) + 1])
    limit = GTSP_DEFAULT_LIMIT if time_limit is None else time_limit
    result = solve(problem, solver, seed=seed, time_limit=limit, rkga_config=rkga_config)
    nodes = [int(problem.node_ids[problem.cin[c]]) + 1 for c in result.tour]
    return GTSPResult(instance.name, result.cost, result.seconds, nodes)
