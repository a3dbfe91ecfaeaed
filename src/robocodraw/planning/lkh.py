"""LKH-3 (through the optional ``elkai`` package) on the symmetric-TSP form of a drawing problem.

LKH's code is released for academic and non-commercial use only (its author's terms, which the
``elkai`` package carries); robocodraw itself is MIT. So ``lkh`` is an opt-in extra:
``pip install 'robocodraw[lkh]'``, imported only when chosen.

Each stroke's two ends are two nodes joined by a zero-cost edge; every other edge costs its real
cost plus a constant ``M`` larger than a known tour (greedy's), so an optimal TSP tour keeps every
stroke's ends adjacent; home is one more node. Costs are scaled to integers (about 10^4 for the
largest edge). The returned tour is re-costed with the real (float) costs.
"""

from __future__ import annotations

import time

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.planning.exact import stroke_partner, tour_from_points
from robocodraw.planning.problem import Problem
from robocodraw.planning.search import greedy, improve

INT_LIMIT = 2_000_000  # LKH multiplies costs by its PRECISION (100) in 32-bit integers


def lkh_matrix(problem: Problem, upper: float) -> tuple[np.ndarray, float]:
    """Integer matrix of the symmetric-TSP transformation and the scale used."""
    partner = stroke_partner(problem)
    cost = problem.cost
    cmax = float(cost.max()) if cost.size else 1.0
    scale = 1e4 / max(cmax, 1e-12)
    big = upper * scale + 1.0
    if big + 1e4 > INT_LIMIT:
        scale *= INT_LIMIT / (big + 1e4)
        big = upper * scale + 1.0
    mat = np.rint(cost * scale).astype(np.int64) + int(np.ceil(big))
    n = cost.shape[0]
    idx = np.flatnonzero(partner >= 0)
    mat[idx, partner[idx]] = 0
    mat[np.arange(n), np.arange(n)] = 0
    return mat, scale


LKH_MISSING = ("solver lkh needs the optional elkai package (LKH-3, free for non-commercial use only): "
               "pip install 'robocodraw[lkh]', or use the default solver")


def lkh_available() -> bool:
    """Whether the optional ``elkai`` package is installed (without importing it)."""
    import importlib.util

    return importlib.util.find_spec("elkai") is not None


def load_elkai():
    """The ``elkai`` extension module.

    Raises
    ------
    RobocodrawError
        With a one-line install hint when ``elkai`` is not installed.
    """
    try:
        from elkai import _elkai
    except ImportError:
        raise RobocodrawError(LKH_MISSING) from None
    return _elkai


def solve_lkh(problem: Problem, upper: float, seed: int = 0, time_limit: float | None = None,
              runs: int = 1) -> np.ndarray | None:
    """Tour found by LKH-3 (``runs`` runs, LKH's own ``TIME_LIMIT`` and ``TOTAL_TIME_LIMIT`` when given;
    writing and parsing the matrix as text comes on top, about 1 s at 1000 nodes), or ``None`` when
    LKH stops before it has a complete tour (a time limit shorter than its own set-up)."""
    _elkai = load_elkai()

    n = problem.cost.shape[0]
    if problem.n_items <= 3 or n < 5:
        return problem.canonical(improve(problem, greedy(problem), lin_kernighan=True))
    t0 = time.perf_counter()
    mat, _ = lkh_matrix(problem, upper)
    rows = "\n".join(" ".join(map(str, row)) for row in mat.tolist())
    text = (f"TYPE : TSP\nDIMENSION : {n}\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : FULL_MATRIX\n"
            f"EDGE_WEIGHT_SECTION\n{rows}\nEOF\n")
    params = f"RUNS = {int(runs)}\nPROBLEM_FILE = :stdin:\nSEED = {int(seed) + 1}\nTRACE_LEVEL = 0\n"
    if time_limit is not None:
        # LKH parses the text about as long as it took to write: leave that out of its own limit
        limit = max(float(time_limit) - 2.0 * (time.perf_counter() - t0), 0.01)
        params += f"TIME_LIMIT = {limit:.3f}\nTOTAL_TIME_LIMIT = {limit:.3f}\n"
        # LKH's candidate sets come from a subgradient ascent of max(n/2, 100) periods, outside its
        # TIME_LIMIT: at 4001 nodes that took about 10 s and left no time for a tour in a 15 s limit
        params += "INITIAL_PERIOD = 100\n"
    order = np.asarray(_elkai.solve_problem(params, text), np.int64).reshape(-1) - 1
    return tour_from_points(problem, order)
