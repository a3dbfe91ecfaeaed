"""``--raise-limit NAME=VALUE``: the explicit, loud way to raise one of the UR's absolute safety limits.

The commands that check or move a UR (``run``, ``resume``, ``estimate``, ``calibrate``, ``draw``,
``serve``) take the option; :func:`safety_limits` turns its values into a
:class:`~robocodraw.robot.limits.SafetyLimits` and prints a ``WARNING:`` line per raised limit,
every time. Only this module parses the text; the library takes the dataclass.
"""

from __future__ import annotations

from typing import Any

import click

from robocodraw.cli.output import warn
from robocodraw.errors import RobocodrawError
from robocodraw.robot.limits import CEILINGS, UR5_LIMITS, SafetyLimits, check_not_plotter, raise_limits

RAISE_HELP = ("Raise an absolute UR safety limit above its UR5 value (repeatable; loud: warns on every use and is "
              "recorded in job.json). NAME, UR5 value -> hard ceiling: "
              + ", ".join(f"{name} {getattr(UR5_LIMITS, name):g} -> {ceiling:g}" for name, ceiling in CEILINGS.items())
              + " (metres, m/s, m/s²).")


class RaiseLimit(click.ParamType):
    """``NAME=VALUE``: a limit of :data:`~robocodraw.robot.limits.CEILINGS` and a finite number above its UR5 value, up to its ceiling."""

    name = "NAME=VALUE"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> tuple[str, float]:
        if isinstance(value, tuple):
            return value
        name, sep, text = str(value).partition("=")
        name = name.strip()
        if not sep:
            raise RobocodrawError(f"--raise-limit takes NAME=VALUE (e.g. max_reach_m=1.3), got {value!r}")
        if name not in CEILINGS:
            raise RobocodrawError(f"--raise-limit: unknown safety limit '{name}'; the limits that can be raised are {', '.join(CEILINGS)}")
        try:
            number = float(text)
        except ValueError:
            raise RobocodrawError(f"--raise-limit {name} must be a number, got {text!r}") from None
        try:
            raise_limits({name: number})  # a finite number above the UR5 value and up to the ceiling
        except RobocodrawError as exc:
            raise RobocodrawError(f"--raise-limit: {exc} (a limit can only be raised, up to its ceiling)") from None
        return name, number


def raise_limit_option(command):
    """The ``--raise-limit NAME=VALUE`` option (repeatable), passed to the command as ``raise_limit``."""
    return click.option("--raise-limit", "raise_limit", multiple=True, type=RaiseLimit(), help=RAISE_HELP)(command)


def safety_limits(raised: tuple[tuple[str, float], ...], plotter: bool = False) -> SafetyLimits:
    """The UR5 limits with the ``--raise-limit`` values raised, each announced by a ``WARNING:`` line on stderr.

    Parameters
    ----------
    raised : tuple of (name, value)
        The ``--raise-limit`` values.
    plotter : bool
        The command drives a pen plotter (which has no UR limits: raising one is refused).

    Raises
    ------
    RobocodrawError
        A limit given twice, or raised for a plotter.
    """
    values: dict[str, float] = {}
    for name, value in raised:
        if name in values:
            raise RobocodrawError(f"--raise-limit {name} is given twice")
        values[name] = value
    limits = raise_limits(values)
    check_not_plotter(limits, plotter)
    for line in limits.warnings():
        warn(line)
    return limits


def raise_limit_options(limits: SafetyLimits) -> str:
    """The command-line options that give ``limits`` (``"no --raise-limit"`` for the UR5 limits)."""
    raised = limits.raised()
    return " ".join(f"--raise-limit {name}={value!r}" for name, value in raised.items()) or "no --raise-limit"
