"""Settings of the digital twin and the UR5 values it checks against."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.validation import finite_float

#: Joint speed limits of the UR5, rad/s, from the shipped URDF (``ur5_robot.urdf``: 3.15 for the three
#: large joints, 3.2 for the wrists; the data sheet says 180 °/s).
UR5_JOINT_SPEED_LIMITS = (3.15, 3.15, 3.15, 3.2, 3.2, 3.2)
#: Joint names in the model, base to flange, as messages name them.
JOINT_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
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
    """

    tool_length_m: float = 0.12
    table_top_m: float = TABLE_TOP_M
    board_thickness_m: float = BOARD_THICKNESS_M
    control_period_s: float = CONTROL_PERIOD_S
    path_step_m: float = PATH_STEP_M
    reach_tolerance_m: float = REACH_TOLERANCE_M
    singular_margin: float = 0.05

    def __post_init__(self) -> None:
        finite_float(self.tool_length_m, "tool length", 0.02, 0.5)
        finite_float(self.table_top_m, "table top", -0.5, 0.5)
        finite_float(self.board_thickness_m, "board thickness", 0.001, 0.1)
        finite_float(self.control_period_s, "control period", 0.0005, 0.02)
        finite_float(self.path_step_m, "path step", 0.0001, 0.005)
        finite_float(self.reach_tolerance_m, "reach tolerance", 0.0, 0.05, low_open=True)
        if not 0.0 <= self.singular_margin < 1.0:
            raise RobocodrawError(f"singular margin must lie in [0, 1), got {self.singular_margin!r}")
