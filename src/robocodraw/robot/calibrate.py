"""Board calibration: three points taught with the arm in teach mode, or given as numbers."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.robot.board import BoardConfig, frame_from_points
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits, check_reach

TAUGHT_POINTS = (
    "the board ORIGIN: the paper corner where the drawing's x and y start (bottom-left as the drawing is seen)",
    "a point along the board's +x edge: the bottom-right paper corner",
    "a point on the +y side: the top-left paper corner",
    "the fourth paper corner, top-right (it measures how flat the board is)",
)
#: The pen-up height kept above the board's measured flatness when ``calibrate`` measures it.
LIFT_ABOVE_FLATNESS_M = 0.003


def parse_point(text: str) -> np.ndarray:
    """``"x,y,z"`` (or a full ``"x,y,z,rx,ry,rz"`` pose) in metres to a 3-vector."""
    try:
        values = [float(v) for v in text.replace(";", ",").split(",") if v.strip()]
    except ValueError:
        raise RobocodrawError(f"'{text}' is not a point: write x,y,z in metres (e.g. -0.15,-0.6,0.01)") from None
    if len(values) not in (3, 6) or not np.isfinite(values).all():
        raise RobocodrawError(f"'{text}' is not a point: write x,y,z in metres (a 6-number pose also works)")
    return np.array(values[:3])


def teach_points(ctrl, recv, ask: Callable[[str], None]) -> list[np.ndarray]:
    """Record the board points with the arm in teach (freedrive) mode: three corners, then the fourth.

    Parameters
    ----------
    ctrl, recv
        Connected ``RTDEControlInterface`` and ``RTDEReceiveInterface`` (or objects with
        ``teachMode``/``endTeachMode`` and ``getActualTCPPose``).
    ask : callable
        Shows an instruction and returns when the operator confirms (presses Enter).

    Returns
    -------
    list of ndarray (3,)
        TCP positions (base frame, metres) at the origin, +x and +y points and the fourth corner.
    """
    if not ctrl.teachMode():
        raise RobocodrawError("the robot refused teach mode: check that it is in Remote Control and not stopped")
    points = []
    try:
        for name in TAUGHT_POINTS:
            ask(f"Move the pen tip to {name}, just touching the paper, then press Enter")
            points.append(np.asarray(recv.getActualTCPPose(), dtype=float)[:3])
    finally:
        ctrl.endTeachMode()
    return points


def calibrated_config(points: list[np.ndarray], base: BoardConfig, limits: SafetyLimits = UR5_LIMITS) -> BoardConfig:
    """``base`` with its board frame and rectangle replaced by the taught or given points.

    The first three points are the origin, +x and +y corners. Further points (the fourth corner)
    measure the board's flatness: their largest distance from the plane of the first three becomes
    ``board.flatness_m``, and the pen's lift height is raised to at least that plus
    :data:`LIFT_ABOVE_FLATNESS_M`. The z limits, speed and acceleration caps, layout, pen and
    motion settings are otherwise kept. The board must lie within ``limits`` (default the UR5's;
    ``base`` must have been read with them).

    Raises
    ------
    RobocodrawError
        If the points are not a valid board (see :func:`frame_from_points`) or the board, up to
        its highest pen position, is outside the arm's workspace.
    """
    if len(points) < 3:
        raise RobocodrawError(f"a board needs three points (origin, +x, +y), got {len(points)}")
    frame = frame_from_points(*points[:3], limits=limits)
    normal = frame.rotation[:, 2]
    flatness = max((abs(float((np.asarray(p, dtype=float) - np.asarray(frame.origin)) @ normal)) for p in points[3:]), default=0.0)
    if flatness > LIFT_ABOVE_FLATNESS_M * 3:
        raise RobocodrawError(f"the fourth corner is {flatness * 1000:.1f} mm off the plane of the other three: "
                              "the board is not flat (or a point was taught off the paper); level it and teach again")
    board = replace(base.board, origin=frame.origin, x_axis=frame.x_axis, y_axis=frame.y_axis, width_m=frame.width_m,
                    height_m=frame.height_m, flatness_m=flatness, limits=limits)
    pen = replace(base.pen, lift_m=max(base.pen.lift_m, flatness + LIFT_ABOVE_FLATNESS_M), limits=limits)
    w, h, top = board.width_m, board.height_m, board.z_max_m
    corners = np.array([[u, v, z] for u in (0.0, w) for v in (0.0, h) for z in (board.z_min_m, top)])
    check_reach(board.to_base(corners), "a board corner", limits)
    return replace(base, board=board, pen=pen)
