"""Absolute safety limits of the UR drawing setup and of pen plotters: no board, job or plan file can raise them.

The defaults come from the UR5 data sheet (850 mm reach, about 1 m/s tool speed) and from drawing
with a spring-loaded pen on a table-mounted arm. Board files set their own, lower caps; a
:class:`SafetyLimits` bounds those caps when a board is read and every pose of a program before
anything moves (:func:`robocodraw.robot.program.check_program`). Every function that checks
against the limits takes a ``limits`` argument, :data:`UR5_LIMITS` by default.

A larger arm (a UR10 reaches 1300 mm) needs raised limits: :func:`raise_limits` raises the upper
limits one by one, each above its UR5 value and at most its hard ceiling (:data:`CEILINGS`), which
nothing can exceed. The command line does it only with an explicit ``--raise-limit NAME=VALUE``,
warns on every use and records the raised limits in ``job.json``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from types import MappingProxyType

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.validation import finite_float

#: Largest tool (TCP) speed of any move, m/s: the UR5's typical tool speed.
MAX_TCP_SPEED = 1.0
#: Largest tool acceleration, m/s² (UR's default linear acceleration is 1.2 m/s²).
MAX_TCP_ACCEL = 3.0
#: Deepest pen position below the paper surface, m (the pen holder's spring travel).
MAX_PEN_DEPTH_M = 0.010
#: Highest pen position above the paper, m (lift height, safe height, the board's z_max_m).
MAX_LIFT_M = 0.10
#: Smallest and largest board side, m (a board larger than the arm's reach is a units mistake).
MIN_BOARD_SIDE_M = 0.05
MAX_BOARD_SIDE_M = 1.0
#: Largest blend radius, m.
MAX_BLEND_RADIUS_M = 0.01
#: Every pose within this distance of the shoulder (UR5 reach: 850 mm), m.
MAX_REACH_M = 0.85
#: Every pose at least this far from the base's z axis (the arm cannot work right above its base), m.
MIN_RADIUS_M = 0.15
#: Shoulder joint centre in the base frame (UR5 d1), m.
SHOULDER = np.array([0.0, 0.0, 0.089159])
#: The board normal (the tool comes from its side) must not point below the horizontal by more than this (z component).
MIN_NORMAL_UP = -0.02

#: Hard ceiling of each upper limit: no option, board, job or caller can raise a limit above it.
CEILINGS: Mapping[str, float] = MappingProxyType({
    "max_tcp_speed": 2.0,  # m/s: twice the UR data sheets' typical tool speed (1 m/s for UR3 to UR10)
    "max_tcp_accel": 6.0,  # m/s²: twice the UR5 default cap, five times UR's default linear acceleration
    "max_pen_depth_m": 0.020,  # m: a pen holder with twice the usual spring travel
    "max_lift_m": 0.20,  # m: twice the UR5 setup's lift; higher is no longer drawing
    "max_board_side_m": 2.0,  # m: a board a UR20 (1750 mm reach) can still cover
    "max_blend_radius_m": 0.02,  # m: twice the UR5 setup's; larger blends cut visible corners
    "max_reach_m": 1.75,  # m: the longest-reaching UR arm (UR20, 1750 mm; a UR10 reaches 1300 mm)
})
#: Units of the limits, for messages.
UNITS: Mapping[str, str] = MappingProxyType({"max_tcp_speed": "m/s", "max_tcp_accel": "m/s²"})


@dataclass(frozen=True)
class SafetyLimits:
    """The absolute limits every board, program and pose is checked against.

    Attributes
    ----------
    max_tcp_speed : float
        Largest tool speed of any move, m/s.
    max_tcp_accel : float
        Largest tool acceleration, m/s².
    max_pen_depth_m : float
        Deepest pen position below the paper surface, m.
    max_lift_m : float
        Highest pen position above the paper, m.
    min_board_side_m, max_board_side_m : float
        Smallest and largest board side, m.
    max_blend_radius_m : float
        Largest blend radius, m.
    max_reach_m : float
        Every pose within this distance of the shoulder, m.
    min_radius_m : float
        Every pose at least this far from the base's z axis, m.

    The defaults are the UR5 drawing setup's (:data:`UR5_LIMITS`). An upper limit may be set
    anywhere up to its :data:`CEILINGS` value; the lower limits (``min_*``) can only be made
    stricter than the UR5 values.
    """

    max_tcp_speed: float = MAX_TCP_SPEED
    max_tcp_accel: float = MAX_TCP_ACCEL
    max_pen_depth_m: float = MAX_PEN_DEPTH_M
    max_lift_m: float = MAX_LIFT_M
    min_board_side_m: float = MIN_BOARD_SIDE_M
    max_board_side_m: float = MAX_BOARD_SIDE_M
    max_blend_radius_m: float = MAX_BLEND_RADIUS_M
    max_reach_m: float = MAX_REACH_M
    min_radius_m: float = MIN_RADIUS_M

    def __post_init__(self) -> None:
        for name, ceiling in CEILINGS.items():
            object.__setattr__(self, name, finite_float(getattr(self, name), f"safety limit {name}", 0.0, ceiling, low_open=True))
        object.__setattr__(self, "min_board_side_m", finite_float(self.min_board_side_m, "safety limit min_board_side_m",
                                                                  MIN_BOARD_SIDE_M, self.max_board_side_m))
        object.__setattr__(self, "min_radius_m", finite_float(self.min_radius_m, "safety limit min_radius_m",
                                                              MIN_RADIUS_M, self.max_reach_m))

    def raised(self) -> dict[str, float]:
        """The limits above their UR5 values, name -> value (empty for the UR5 limits)."""
        default = asdict(UR5_LIMITS)
        return {name: value for name, value in asdict(self).items() if name in CEILINGS and value > default[name]}

    def warnings(self) -> list[str]:
        """One line per raised limit naming it, its UR5 value and its value here."""
        return [f"safety limit {name} raised from {getattr(UR5_LIMITS, name):g} to {value!r} {UNITS.get(name, 'm')} "
                f"({name}={value!r}); every board, program and pose is checked against the raised value"
                for name, value in self.raised().items()]

    def describe(self) -> str:
        """The raised limits as ``name=value`` words, or ``"none raised"`` for the UR5 limits."""
        return ", ".join(f"{name}={value!r}" for name, value in self.raised().items()) or "none raised"


#: The UR5 drawing setup's limits, the default everywhere.
UR5_LIMITS = SafetyLimits()


def raise_limits(values: Mapping[str, float], base: SafetyLimits = UR5_LIMITS) -> SafetyLimits:
    """``base`` with the upper limits in ``values`` raised.

    Parameters
    ----------
    values : mapping of str to float
        Limit name (a key of :data:`CEILINGS`) -> new value, above its UR5 value and at most its ceiling.
    base : SafetyLimits
        The limits to raise.

    Raises
    ------
    RobocodrawError
        An unknown name, or a value that is not a finite number above the UR5 value and up to the ceiling.
    """
    checked = {}
    for name, value in values.items():
        if name not in CEILINGS:
            raise RobocodrawError(f"unknown safety limit '{name}': the limits that can be raised are {', '.join(CEILINGS)}")
        checked[name] = finite_float(value, f"safety limit {name}", getattr(UR5_LIMITS, name), CEILINGS[name], low_open=True)
    return replace(base, **checked)


def raised_from_record(data: object, source: str) -> SafetyLimits:
    """The limits of a ``raised_limits`` record (as :meth:`SafetyLimits.raised` gives), e.g. from ``job.json``.

    Raises
    ------
    RobocodrawError
        A record that is not a table of known limit names and valid raised values.
    """
    if not isinstance(data, dict):
        raise RobocodrawError(f"{source}: raised_limits must be a table of limit name -> value")
    try:
        return raise_limits(data)
    except RobocodrawError as exc:
        raise RobocodrawError(f"{source}: {exc}") from None


def check_not_plotter(limits: SafetyLimits, plotter: bool) -> None:
    """Refuse raised UR limits for a pen plotter, which has none (its own limits are the plotter settings).

    Raises
    ------
    RobocodrawError
        ``plotter`` and a raised limit.
    """
    if plotter and limits.raised():
        raise RobocodrawError("raised safety limits are a UR arm's; a pen plotter has none to raise: raise none")


def check_reach(xyz: np.ndarray, what: str = "a pose", limits: SafetyLimits = UR5_LIMITS) -> None:
    """Refuse base-frame positions ``(n, 3)`` that are not finite or outside the arm's workspace.

    Raises
    ------
    RobocodrawError
        Naming ``what`` and the first offending position.
    """
    xyz = np.asarray(xyz, dtype=float).reshape(-1, 3)
    if not np.isfinite(xyz).all():
        raise RobocodrawError(f"refused: {what} has a NaN or infinite coordinate")
    reach = np.linalg.norm(xyz - SHOULDER, axis=1)
    radius = np.hypot(xyz[:, 0], xyz[:, 1])
    bad = (reach > limits.max_reach_m) | (radius < limits.min_radius_m)
    if bad.any():
        i = int(np.argmax(bad))
        where = "the workspace of the raised safety limits" if limits.raised() else "the UR5 workspace"
        raise RobocodrawError(
            f"refused: {what} at {np.round(xyz[i], 4).tolist()} m in the base frame is outside {where} "
            f"(at most {limits.max_reach_m:g} m from the shoulder, at least {limits.min_radius_m:g} m from the base axis); move the board"
        )


# Pen plotters (``robocodraw run --robot grbl:PORT``, ``estimate --plotter``): no plotter setting can exceed these.

#: Largest plotter speed, mm/s (an AxiDraw tops out near 380 mm/s; fast GRBL machines at a few hundred).
MAX_PLOTTER_SPEED_MM_S = 1000.0
#: Largest plotter acceleration, mm/s².
MAX_PLOTTER_ACCEL_MM_S2 = 50000.0
#: Longest pen lift or drop, s.
MAX_PEN_DELAY_S = 10.0
#: Largest plotter bed side, mm (A0 is 1189 mm).
MAX_BED_MM = 5000.0
