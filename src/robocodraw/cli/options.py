"""Click option types that check numbers with :mod:`robocodraw.validation`.

A bad value ends as one ``error: --option must be ...`` line with exit status 2 (the types raise
:class:`~robocodraw.errors.RobocodrawError`, which the command group prints), never NaN or
infinity reaching a stage.
"""

from __future__ import annotations

from typing import Any

import click

from robocodraw.errors import RobocodrawError
from robocodraw.validation import MAX_SEED, finite_float, whole_number


def _option_name(param: click.Parameter | None) -> str:
    if param is None:
        return "value"
    return max(getattr(param, "opts", None) or [param.name or "value"], key=len)


class FiniteFloat(click.ParamType):
    """A finite number within ``[low, high]`` (``(low, high]`` with ``low_open``)."""

    name = "number"

    def __init__(self, low: float | None = None, high: float | None = None, low_open: bool = False) -> None:
        self.low, self.high, self.low_open = low, high, low_open

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> float:
        if isinstance(value, str):
            try:
                value = float(value)
            except ValueError:
                raise RobocodrawError(f"{_option_name(param)} must be a number, got {value!r}") from None
        return finite_float(value, _option_name(param), self.low, self.high, self.low_open)


class WholeNumber(click.ParamType):
    """A whole number within ``[low, high]``."""

    name = "integer"

    def __init__(self, low: int | None = None, high: int | None = None) -> None:
        self.low, self.high = low, high

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> int:
        if isinstance(value, str):
            try:
                value = int(value)
            except ValueError:
                raise RobocodrawError(f"{_option_name(param)} must be a whole number, got {value!r}") from None
        return whole_number(value, _option_name(param), self.low, self.high)


#: Seeds of the randomised stages.
SEED = WholeNumber(0, MAX_SEED)
#: A solver time limit: positive seconds, at most a day.
SECONDS = FiniteFloat(0.0, 86400.0, low_open=True)
#: Simulator speed factor: 0 (as fast as possible) to 1000.
SIM_SPEED = FiniteFloat(0.0, 1000.0)
