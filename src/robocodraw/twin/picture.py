"""Pictures of the board: where the twin's pen touched it, and the planned pen-down path to compare."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

from robocodraw.robot.board import Board
from robocodraw.robot.program import MoveKind, Program

#: Pixels per metre of the board pictures (2 px per mm: a 0.3 m board is 600 px).
PX_PER_M = 2000.0


def _canvas(board: Board, px_per_m: float) -> tuple[Image.Image, ImageDraw.ImageDraw]:
    size = (max(1, round(board.width_m * px_per_m)), max(1, round(board.height_m * px_per_m)))
    image = Image.new("L", size, 255)
    return image, ImageDraw.Draw(image)


def _px(uv: np.ndarray, height: int, px_per_m: float) -> list[tuple[float, float]]:
    """Board ``(u, v)`` to image pixels, +v up."""
    return [(float(u * px_per_m), float(height - v * px_per_m)) for u, v in uv[:, :2]]


def contact_image(board: Board, tip_uv: np.ndarray, contact: np.ndarray, px_per_m: float = PX_PER_M) -> Image.Image:
    """The pen tip's path while it touched the board, black on white (board ``(u, v)`` samples, contact flags)."""
    image, draw = _canvas(board, px_per_m)
    contact = np.asarray(contact, dtype=bool)
    runs = np.flatnonzero(np.diff(np.r_[0, contact.astype(int), 0]))
    for begin, end in zip(runs[::2], runs[1::2]):
        points = _px(tip_uv[begin:end], image.height, px_per_m)
        if len(points) > 1:
            draw.line(points, fill=0, width=1)
        else:
            draw.point(points, fill=0)
    return image


def planned_image(program: Program, step_m: float = 0.0005, px_per_m: float = PX_PER_M) -> Image.Image:
    """The program's pen-down path (its drawing moves, blends included), drawn as :func:`contact_image` draws the pen."""
    points, target = program.pen_path(step_m)
    _, _, _, _, move = program.waypoints()
    down = np.array([program.moves[move[j]].kind is MoveKind.DRAW for j in target]) & (points[:, 2] < 0)
    return contact_image(program.board, points, down, px_per_m)
