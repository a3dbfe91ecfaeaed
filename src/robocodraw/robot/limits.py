"""Absolute safety limits of the UR5 drawing setup and of pen plotters: no board, job or plan file can raise them.

They come from the UR5 data sheet (850 mm reach, about 1 m/s tool speed) and from drawing with a
spring-loaded pen on a table-mounted arm. Board files set their own, lower caps; these bound
those caps when a board is read and every pose of a program before anything moves
(:func:`robocodraw.robot.program.check_program`). Changing one means editing this file.
"""

from __future__ import annotations

import numpy as np

from robocodraw.errors import RobocodrawError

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


def check_reach(xyz: np.ndarray, what: str = "a pose") -> None:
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
    bad = (reach > MAX_REACH_M) | (radius < MIN_RADIUS_M)
    if bad.any():
        i = int(np.argmax(bad))
        raise RobocodrawError(
            f"refused: {what} at {np.round(xyz[i], 4).tolist()} m in the base frame is outside the UR5 workspace "
            f"(at most {MAX_REACH_M:g} m from the shoulder, at least {MIN_RADIUS_M:g} m from the base axis); move the board"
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
