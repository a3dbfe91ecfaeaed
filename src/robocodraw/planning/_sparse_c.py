"""ctypes bindings of the sparse engine's C kernels (``_sparse_engine.c``, compiled at install).

The C library loads in about a millisecond: a cold ``plan`` process no longer waits for numba.
Arrays are numpy's, passed by pointer; every function checks their types first.
"""

from __future__ import annotations

import ctypes
from functools import lru_cache

import numpy as np

_I64 = ctypes.POINTER(ctypes.c_int64)
_F64 = ctypes.POINTER(ctypes.c_double)


class _Problem(ctypes.Structure):
    _fields_ = [("P", _F64), ("partner", _I64), ("nbr", _I64), ("n", ctypes.c_int64), ("m", ctypes.c_int64),
                ("lift", ctypes.c_double), ("thr", ctypes.c_double), ("table", _F64), ("tsize", ctypes.c_int64),
                ("inv_step", ctypes.c_double)]


class _Tour(ctypes.Structure):
    _fields_ = [("t", _I64), ("pos", _I64), ("queue", _I64), ("inq", ctypes.POINTER(ctypes.c_uint8)),
                ("head", ctypes.c_int64), ("count", ctypes.c_int64)]


@lru_cache(maxsize=1)
def _library() -> ctypes.CDLL:
    from robocodraw.native import load_library

    lib = load_library("robocodraw.planning._sparse_engine", "the planning engine's compiled part")
    p = ctypes.POINTER(_Problem)
    lib.rc_tour_cost.argtypes = [p, _I64]
    lib.rc_tour_cost.restype = ctypes.c_double
    lib.rc_greedy_matching.argtypes = [p, _I64, ctypes.c_int64, _I64, _I64, _I64]
    lib.rc_local_search.argtypes = [p, ctypes.POINTER(_Tour), ctypes.c_int64, ctypes.c_int64, ctypes.c_int64, _F64]
    lib.rc_iterate.argtypes = [p, _I64, _I64, ctypes.c_int64, ctypes.c_int64, ctypes.c_int64, ctypes.c_int64, _I64,
                               ctypes.c_int64, ctypes.c_double, _I64, _F64, ctypes.POINTER(ctypes.c_uint64)]
    for name in ("rc_greedy_matching", "rc_local_search", "rc_iterate"):
        getattr(lib, name).restype = ctypes.c_int
    return lib


def _ptr(array: np.ndarray, dtype, kind):
    if array.dtype != dtype or not array.flags.c_contiguous:
        raise TypeError(f"expected a contiguous {np.dtype(dtype)} array, got {array.dtype}")
    return array.ctypes.data_as(kind)


def _check(status: int) -> None:
    if status != 0:
        raise MemoryError("the planning engine ran out of memory")


class SparseProblem:
    """A drawing's points, strokes, candidate lists and cost, held for the C kernels (the arrays
    are kept referenced for as long as the problem lives)."""

    def __init__(self, points: np.ndarray, partner: np.ndarray, nbr: np.ndarray, lift: float, threshold: float,
                 table: np.ndarray, inv_step: float):
        self.points = np.ascontiguousarray(points, np.float64)
        self.partner = np.ascontiguousarray(partner, np.int64)
        self.nbr = np.ascontiguousarray(nbr, np.int64)
        self.table = np.ascontiguousarray(table, np.float64)
        n, m = self.nbr.shape
        if self.points.shape != (n, 2) or self.partner.shape != (n,):
            raise ValueError("points, partner and candidate lists disagree on the number of points")
        self.n = n
        self.struct = _Problem(_ptr(self.points, np.float64, _F64), _ptr(self.partner, np.int64, _I64),
                               _ptr(self.nbr, np.int64, _I64), n, m, float(lift), float(threshold),
                               _ptr(self.table, np.float64, _F64), self.table.size, float(inv_step))
        self.lib = _library()

    def tour_cost(self, tour: np.ndarray) -> float:
        """Cost of the cyclic tour, its strokes left out."""
        self._check_tour(tour)
        return float(self.lib.rc_tour_cost(ctypes.byref(self.struct), _ptr(tour, np.int64, _I64)))

    def greedy_matching(self, order: np.ndarray, eu: np.ndarray, ev: np.ndarray) -> np.ndarray:
        """Greedy edge construction over candidate edges ``(eu, ev)`` taken in ``order``; the tour."""
        tour = np.empty(self.n, np.int64)
        _check(self.lib.rc_greedy_matching(ctypes.byref(self.struct), _ptr(order, np.int64, _I64), order.size,
                                           _ptr(eu, np.int64, _I64), _ptr(ev, np.int64, _I64),
                                           _ptr(tour, np.int64, _I64)))
        return tour

    def local_search(self, tour: np.ndarray, pos: np.ndarray, queue: np.ndarray, inq: np.ndarray, head: int,
                     count: int, budget: int, or_length: int, lk_depth: int) -> tuple[float, int, int]:
        """Local search from the queued points (at most ``budget``); returns (gain, head, count)."""
        self._check_tour(tour, pos, queue)
        if inq.dtype != np.bool_ or inq.shape != (self.n,):
            raise TypeError("inq must be a bool array of one flag per point")
        state = _Tour(_ptr(tour, np.int64, _I64), _ptr(pos, np.int64, _I64), _ptr(queue, np.int64, _I64),
                      inq.ctypes.data_as(ctypes.POINTER(ctypes.c_uint8)), head, count)
        gain = ctypes.c_double(0.0)
        _check(self.lib.rc_local_search(ctypes.byref(self.struct), ctypes.byref(state), budget, or_length, lk_depth,
                                        ctypes.byref(gain)))
        return gain.value, state.head, state.count

    def iterate(self, tour: np.ndarray, pos: np.ndarray, kicks: int, window: int, or_length: int, lk_depth: int,
                log: np.ndarray, current: float, slack: float, best_tour: np.ndarray, best: float,
                rng: np.ndarray) -> tuple[float, float]:
        """``kicks`` rounds of iterated local search; returns (current, best) costs."""
        self._check_tour(tour, pos, best_tour)
        if log.ndim != 2 or log.shape[1] != 2 or rng.dtype != np.uint64 or rng.shape != (1,):
            raise TypeError("log must be (L, 2) int64 and rng one uint64")
        costs = np.array([current, best], np.float64)
        _check(self.lib.rc_iterate(ctypes.byref(self.struct), _ptr(tour, np.int64, _I64), _ptr(pos, np.int64, _I64),
                                   kicks, window, or_length, lk_depth, _ptr(log, np.int64, _I64), log.shape[0],
                                   slack, _ptr(best_tour, np.int64, _I64), _ptr(costs, np.float64, _F64),
                                   _ptr(rng, np.uint64, ctypes.POINTER(ctypes.c_uint64))))
        return float(costs[0]), float(costs[1])

    def _check_tour(self, *arrays: np.ndarray) -> None:
        for a in arrays:
            if a.shape != (self.n,):
                raise ValueError(f"expected {self.n} entries, got shape {a.shape}")


def random_state(seed: int) -> np.ndarray:
    """The kicks' random state for a seed (xorshift64*, never 0)."""
    x = (int(seed) * 0x9E3779B97F4A7C15 + 0x632BE59BD9B4E019) % 2**64  # splitmix-style spreading
    return np.array([x or 1], np.uint64)
