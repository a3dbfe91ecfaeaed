"""URScript output: a standalone program file and the equivalent ``ur-rtde`` path."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.files import write_atomic
from robocodraw.robot.program import MoveKind, Program, check_program

START_JOINT_SPEED = 0.5  # rad/s for the joint move to the start pose
START_JOINT_ACCEL = 0.5  # rad/s²


def _pose(row: np.ndarray) -> str:
    return "p[" + ", ".join(f"{v:.6f}" for v in row) + "]"


def program_to_urscript(program: Program, estimate_s: float | None = None) -> str:
    """The program as a standalone URScript ``def robocodraw(): ... end``.

    The robot first joint-moves to the pose above home, then runs blended ``movel`` commands;
    the TCP must be set to the pen tip on the teach pendant (or with ``set_tcp``). Send the
    file to the controller's script port or load it on the pendant: the controller runs the
    ``def`` block as the program. The program is checked first (:func:`check_program`), so
    no pose off the board, out of reach or not finite is ever written.
    """
    check_program(program)
    board = program.board
    lines = [
        "def robocodraw():",
        f"  # robocodraw: strokes {program.first_stroke}..{program.n_strokes - 1} of {program.n_strokes}, "
        f"{program.n_lifts} pen lifts" + (f", estimated {estimate_s:.1f} s" if estimate_s is not None else ""),
        "  # TCP = pen tip; board origin " + ", ".join(f"{v:.4f}" for v in board.origin) + " m in the base frame",
        f"  movej({_pose(board.poses(program.start)[0])}, a={START_JOINT_ACCEL}, v={START_JOINT_SPEED})",
    ]
    for move in program.moves:
        if not len(move.targets):
            continue
        if move.kind is MoveKind.APPROACH:
            lines.append(f'  textmsg("robocodraw {program.stroke_name(move.stroke)}")')
        lines.append(f"  # {move.kind.value}" + (f" stroke {move.stroke}" if move.stroke >= 0 else ""))
        for pose, radius in zip(board.poses(move.targets), move.blend):
            lines.append(f"  movel({_pose(pose)}, a={move.accel:g}, v={move.speed:g}, r={radius:.6f})")
    lines += ['  textmsg("robocodraw done")', "end", ""]
    return "\n".join(lines)


def write_urscript(program: Program, path: str | os.PathLike, estimate_s: float | None = None) -> Path:
    """Write :func:`program_to_urscript` to ``path`` atomically."""
    return write_atomic(path, program_to_urscript(program, estimate_s))


def import_rtde():
    """The ``rtde_control`` and ``rtde_receive`` modules of ur-rtde, or a one-line error naming the extra."""
    try:
        import rtde_control
        import rtde_receive
    except ImportError:
        raise RobocodrawError("driving a UR robot live needs ur-rtde: pip install 'robocodraw[ur]' (it has no wheels for macOS "
                              "or Linux on ARM: there, write the program as URScript, `robot=urscript:FILE`, and run it on the controller)") from None
    return rtde_control, rtde_receive


def rtde_path(program: Program):
    """The program as an ``rtde_control.Path``.

    Entry 0 is a joint move to the start pose (the controller solves its inverse
    kinematics); then one linear entry ``[x, y, z, rx, ry, rz, v, a, r]`` per target of
    :meth:`Program.waypoints`, in order. The program is checked first (:func:`check_program`).
    """
    rtde_control, _ = import_rtde()
    check_program(program)

    path = rtde_control.Path()
    entry = rtde_control.PathEntry
    board = program.board
    start = list(board.poses(program.start)[0]) + [START_JOINT_SPEED, START_JOINT_ACCEL, 0.0]
    path.addEntry(entry(entry.MoveJ, entry.PositionTcpPose, start))
    for move in program.moves:
        for pose, radius in zip(board.poses(move.targets), move.blend):
            path.addEntry(entry(entry.MoveL, entry.PositionTcpPose, list(pose) + [move.speed, move.accel, float(radius)]))
    return path
