"""Settings of the digital twin and the UR5 values it checks against."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.validation import finite_float

#: Joint speed limits of the UR5, rad/s, from the shipped URDF (``ur5_robot.urdf``: 3.15 for the three
#: large joints, 3.2 for the wrists; the data sheet says 180 °/s).
UR5_JOINT_SPEED_LIMITS = (3.15, 3.15, 3.15, 3.2, 3.2, 3.2)
#: Joint names in the model, base to flange, as messages name them.
JOINT_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
#: Joint ranges of the shipped URDF (``ur5_robot.urdf``), radians, lower and upper, base to flange: every joint
#: ±360°, the elbow ±180°. A UR's safety configuration may narrow them (``TwinConfig.joint_limits_rad``), never widen them.
URDF_JOINT_LIMITS = ((-2 * np.pi, 2 * np.pi), (-2 * np.pi, 2 * np.pi), (-np.pi, np.pi),
                     (-2 * np.pi, 2 * np.pi), (-2 * np.pi, 2 * np.pi), (-2 * np.pi, 2 * np.pi))
#: Slack when checking a range against the URDF's, rad (the URDF's ranges are written to 5 decimals).
RANGE_SLACK_RAD = 1e-4
#: Where the arm waits before the joint move to the program's start: the UR's upright pose with the
#: shoulder turned towards -y (the side of the default board), radians.
READY_JOINTS = (-np.pi / 2, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0)

#: The UR control period (e-series: 500 Hz), s; one inverse kinematics solve and servo target per period.
CONTROL_PERIOD_S = 0.002
#: Spacing of the sampled controller path, m (well under the 1 mm pose tolerance).
PATH_STEP_M = 0.0005
#: Table top below the base's mounting plane, m: the arm stands on a plate as thick as the board,
#: so the default board (its surface in the base's xy plane) lies on the table.
TABLE_TOP_M = -0.005
#: Thickness of the drawing board under its surface, m.
BOARD_THICKNESS_M = 0.005
#: Largest pen-tip position error that still counts as reaching a pose, m (the target: 1 mm).
REACH_TOLERANCE_M = 0.001


@dataclass(frozen=True)
class TwinConfig:
    """How the twin is built and run.

    Attributes
    ----------
    tool_length_m : float
        Pen tip (uncompressed) distance from the flange along its z axis, m (as ``ArmModel``).
    table_top_m : float
        Height of the table top in the base frame, m.
    board_thickness_m : float
        Thickness of the board under its drawing surface, m.
    control_period_s : float
        Control period, s.
    path_step_m : float
        Spacing of the sampled path, m.
    reach_tolerance_m : float
        Largest pen-tip error of a reached pose, m.
    singular_margin : float
        Smallest allowed ``|sin q3|`` and ``|sin q5|`` (as ``ArmModel``).
    joint_limits_rad : tuple of 6 (low, high) pairs
        Range of each joint (:data:`JOINT_NAMES` order), radians: the URDF's by default, narrower where the
        robot's safety configuration restricts a joint (:func:`restrict_joints`).
    """

    tool_length_m: float = 0.12
    table_top_m: float = TABLE_TOP_M
    board_thickness_m: float = BOARD_THICKNESS_M
    control_period_s: float = CONTROL_PERIOD_S
    path_step_m: float = PATH_STEP_M
    reach_tolerance_m: float = REACH_TOLERANCE_M
    singular_margin: float = 0.05
    joint_limits_rad: tuple[tuple[float, float], ...] = URDF_JOINT_LIMITS

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint_limits_rad", _checked_ranges(self.joint_limits_rad))
        finite_float(self.tool_length_m, "tool length", 0.02, 0.5)
        finite_float(self.table_top_m, "table top", -0.5, 0.5)
        finite_float(self.board_thickness_m, "board thickness", 0.001, 0.1)
        finite_float(self.control_period_s, "control period", 0.0005, 0.02)
        finite_float(self.path_step_m, "path step", 0.0001, 0.005)
        finite_float(self.reach_tolerance_m, "reach tolerance", 0.0, 0.05, low_open=True)
        if not 0.0 <= self.singular_margin < 1.0:
            raise RobocodrawError(f"singular margin must lie in [0, 1), got {self.singular_margin!r}")

    def restricted(self) -> dict[str, tuple[float, float]]:
        """The joints whose range is narrower than the URDF's: name -> (low, high), radians."""
        return {name: rng for name, rng, urdf in zip(JOINT_NAMES, self.joint_limits_rad, URDF_JOINT_LIMITS)
                if abs(rng[0] - urdf[0]) > RANGE_SLACK_RAD or abs(rng[1] - urdf[1]) > RANGE_SLACK_RAD}


def _checked_ranges(ranges: object) -> tuple[tuple[float, float], ...]:
    """Six ``(low, high)`` pairs, each inside the URDF's range of its joint, low below high."""
    if not isinstance(ranges, (tuple, list)) or len(ranges) != len(JOINT_NAMES):
        raise RobocodrawError(f"joint limits must be {len(JOINT_NAMES)} (low, high) pairs, one per joint ({', '.join(JOINT_NAMES)})")
    out = []
    for name, pair, (low, high) in zip(JOINT_NAMES, ranges, URDF_JOINT_LIMITS):
        if not isinstance(pair, (tuple, list)) or len(pair) != 2:
            raise RobocodrawError(f"the {name} joint limit must be a (low, high) pair, got {pair!r}")
        lo = finite_float(pair[0], f"{name} lower limit (rad)", low - RANGE_SLACK_RAD, high)
        hi = finite_float(pair[1], f"{name} upper limit (rad)", low, high + RANGE_SLACK_RAD)
        if hi <= lo:
            raise RobocodrawError(f"the {name} joint limit's upper end ({np.degrees(hi):g}°) must lie above its lower end "
                                  f"({np.degrees(lo):g}°)")
        out.append((lo, hi))
    return tuple(out)


def restrict_joints(config: TwinConfig, degrees: dict[str, tuple[float, float]]) -> TwinConfig:
    """``config`` with the named joints' ranges set, as a UR safety configuration sets them.

    Parameters
    ----------
    degrees : dict of str to (float, float)
        Joint name (:data:`JOINT_NAMES`) -> lower and upper limit in degrees (the unit of the UR's safety screen),
        each within the URDF's range.

    Raises
    ------
    RobocodrawError
        An unknown joint name, a limit outside the URDF's range, or an empty range.
    """
    ranges = list(config.joint_limits_rad)
    for name, (low, high) in degrees.items():
        if name not in JOINT_NAMES:
            raise RobocodrawError(f"unknown joint '{name}': the joints are {', '.join(JOINT_NAMES)}")
        urdf = np.round(np.degrees(URDF_JOINT_LIMITS[JOINT_NAMES.index(name)]), 3)
        lo = finite_float(low, f"the {name} joint limit's lower end (°)", float(urdf[0]), float(urdf[1]))
        hi = finite_float(high, f"the {name} joint limit's upper end (°)", float(urdf[0]), float(urdf[1]))
        ranges[JOINT_NAMES.index(name)] = (float(np.radians(lo)), float(np.radians(hi)))
    return replace(config, joint_limits_rad=tuple(ranges))
