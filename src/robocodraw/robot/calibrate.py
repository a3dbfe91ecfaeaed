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
)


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
    """Record the three board points with the arm in teach (freedrive) mode.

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
        TCP positions (base frame, metres) at the origin, +x and +y points.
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

    The z limits, speed and acceleration caps, layout, pen and motion settings are kept. The
    board must lie within ``limits`` (default the UR5's; ``base`` must have been read with them).

    Raises
    ------
    RobocodrawError
        If the points are not a valid board (see :func:`frame_from_points`) or the board, up to
        its highest pen position, is outside the arm's workspace.
    """
    frame = frame_from_points(*points, limits=limits)
    board = replace(base.board, origin=frame.origin, x_axis=frame.x_axis, y_axis=frame.y_axis, width_m=frame.width_m,
                    height_m=frame.height_m, limits=limits)
    w, h, top = board.width_m, board.height_m, board.z_max_m
    corners = np.array([[u, v, z] for u in (0.0, w) for v in (0.0, h) for z in (board.z_min_m, top)])
    check_reach(board.to_base(corners), "a board corner", limits)
    return replace(base, board=board)
