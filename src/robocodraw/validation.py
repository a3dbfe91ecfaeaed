"""Checks for every number that enters from outside: CLI options, board, job, plan, model and GTSP files.

Each check returns the value as a plain Python ``float``/``int`` or raises a one-line
:class:`~robocodraw.errors.RobocodrawError` that names the field. A comparison with NaN is
always false, so every check tests finiteness first; booleans are never taken as numbers.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from robocodraw.errors import RobocodrawError

#: Largest absolute pixel coordinate in a drawing, plan or home point (keeps every cost finite).
MAX_COORDINATE_PX = 1e6
#: Largest seed of the randomised stages (numpy and LKH take 32-bit seeds).
MAX_SEED = 2**31 - 2


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _text(number: float) -> str:
    return str(number) if isinstance(number, int) else f"{number:g}"


def _range_text(low: float | None, high: float | None, low_open: bool) -> str:
    if low is not None and high is not None:
        return f"above {_text(low)} and at most {_text(high)}" if low_open else f"from {_text(low)} to {_text(high)}"
    if low is not None:
        return f"{'above' if low_open else 'at least'} {_text(low)}"
    return f"at most {_text(high)}"


def finite_float(value: Any, field: str, low: float | None = None, high: float | None = None, low_open: bool = False) -> float:
    """``value`` as a finite float within ``[low, high]`` (``(low, high]`` with ``low_open``).

    Parameters
    ----------
    value : Any
        The number (an ``int`` or ``float``; ``bool`` and strings are refused).
    field : str
        How the error message names it, e.g. ``"[motion] draw_speed"`` or ``"--simplify"``.
    low, high : float, optional
        Bounds (``None``: unbounded on that side).
    low_open : bool
        Exclude ``low`` itself (a positive number: ``low=0, low_open=True``).

    Raises
    ------
    RobocodrawError
        ``"<field> must be a finite number ..."`` or ``"<field> must be <range>, got <value>"``.
    """
    if not _is_number(value):
        raise RobocodrawError(f"{field} must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise RobocodrawError(f"{field} must be a finite number, got {number!r}")
    too_low = low is not None and (number <= low if low_open else number < low)
    too_high = high is not None and number > high
    if too_low or too_high:
        raise RobocodrawError(f"{field} must be {_range_text(low, high, low_open)}, got {number:g}")
    return number


def whole_number(value: Any, field: str, low: int | None = None, high: int | None = None) -> int:
    """``value`` as an ``int`` within ``[low, high]``; ``0.5``, ``1.0``, ``True`` and strings are refused."""
    if not (isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))):
        raise RobocodrawError(f"{field} must be a whole number, got {value!r}")
    number = int(value)
    if (low is not None and number < low) or (high is not None and number > high):
        raise RobocodrawError(f"{field} must be a whole number {_range_text(low, high, False)}, got {number}")
    return number


def finite_vector(value: Any, field: str, length: int, bound: float | None = None) -> tuple[float, ...]:
    """A list of ``length`` finite numbers (each within ``±bound`` when given) as a tuple of floats."""
    if isinstance(value, np.ndarray):
        value = value.reshape(-1).tolist()
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__") or len(value) != length:
        raise RobocodrawError(f"{field} must be a list of {length} numbers, got {value!r}")
    low = None if bound is None else -bound
    return tuple(finite_float(v, f"{field}[{i}]", low, bound) for i, v in enumerate(value))
