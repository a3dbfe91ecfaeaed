"""Numba's ``njit`` when numba is installed (``robocodraw[solvers]``), else a decorator that leaves the function as it is.

Without numba the kernels run as plain Python: fine for ``greedy`` on a portrait's few dozen
strokes (the baseline ``draw`` compares with), far too slow for the paper's RKGA, local search or
the exact solver, which :func:`require_numba` refuses with one line instead.
"""

from __future__ import annotations

from robocodraw.errors import RobocodrawError

try:
    from numba import njit
except ImportError:  # the base install: no numba
    NUMBA = False

    def njit(*args, **kwargs):
        """Leave the function as it is (``@njit`` and ``@njit(cache=True)`` alike)."""
        if len(args) == 1 and callable(args[0]) and not kwargs:
            return args[0]
        return lambda function: function
else:
    NUMBA = True


def require_numba(what: str) -> None:
    """Raise a one-line :class:`RobocodrawError` naming the extra when numba is missing."""
    if not NUMBA:
        raise RobocodrawError(f"{what} needs numba: pip install 'robocodraw[solvers]' (the default solver needs nothing more)")


__all__ = ["NUMBA", "njit", "require_numba"]
