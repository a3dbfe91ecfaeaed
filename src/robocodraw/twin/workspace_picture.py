"""The workspace map as a picture: the table from above, a colour per board-centre cell, the current board outlined."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from robocodraw.twin.model import TABLE_CENTRE_M, TABLE_HALF_M
from robocodraw.twin.workspace import VERDICTS, WorkspaceMap

#: Pixels per metre of the map (a 1.6 m table is 800 px wide).
PX_PER_M = 500.0
#: Room round the table for the title, the axes and the legend, px.
TOP_PX, LEFT_PX, BOTTOM_PX, RIGHT_PX = 70, 80, 70, 330
#: Axis tick spacing, m.
TICK_M = 0.2
#: Radius of the UR5's base, m (its mounting flange is 149 mm across).
BASE_RADIUS_M = 0.075
#: Colour of each verdict, and of the table where the board would overhang it.
COLOURS = {"ok": (60, 170, 75), "outside the safety workspace": (205, 205, 205), "out of reach": (125, 125, 125),
           "joint limit": (240, 150, 40), "singularity": (150, 90, 200), "collision": (215, 50, 50),
           "joint speed": (245, 215, 60)}
TABLE_RGB = (232, 218, 192)
#: Legend wording of each verdict.
LABELS = {"ok": "keeps every margin", "outside the safety workspace": "outside the safety limits (0.15-0.85 m)",
          "out of reach": "out of the arm's reach", "joint limit": "a joint near its range", "singularity": "near a singularity",
          "collision": "arm or pen hits table/board/itself", "joint speed": "a joint too fast"}


def _font(size: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    return ImageFont.load_default(size=size)


def _to_px(xy: np.ndarray) -> np.ndarray:
    """Base-frame ``(n, 2)`` x, y to picture pixels (x to the right, y up)."""
    low_x = TABLE_CENTRE_M[0] - TABLE_HALF_M[0]
    high_y = TABLE_CENTRE_M[1] + TABLE_HALF_M[1]
    xy = np.atleast_2d(xy)
    return np.column_stack([LEFT_PX + (xy[:, 0] - low_x) * PX_PER_M, TOP_PX + (high_y - xy[:, 1]) * PX_PER_M])


def workspace_image(result: WorkspaceMap) -> Image.Image:
    """The map of :func:`~robocodraw.twin.workspace.workspace_map` (see the module)."""
    size = (round(2 * TABLE_HALF_M[0] * PX_PER_M) + LEFT_PX + RIGHT_PX, round(2 * TABLE_HALF_M[1] * PX_PER_M) + TOP_PX + BOTTOM_PX)
    image = Image.new("RGB", size, (255, 255, 255))
    draw = ImageDraw.Draw(image)
    table = _to_px(np.array([[TABLE_CENTRE_M[0] - TABLE_HALF_M[0], TABLE_CENTRE_M[1] + TABLE_HALF_M[1]],
                             [TABLE_CENTRE_M[0] + TABLE_HALF_M[0], TABLE_CENTRE_M[1] - TABLE_HALF_M[1]]]))
    draw.rectangle([*table[0], *table[1]], fill=TABLE_RGB, outline=(120, 100, 80), width=2)
    half = result.step_m / 2
    for placement in result.placements:
        corners = _to_px(np.array([placement.centre - half, placement.centre + half]))
        draw.rectangle([corners[0, 0] + 1, corners[1, 1] + 1, corners[1, 0] - 1, corners[0, 1] - 1], fill=COLOURS[placement.verdict])
    _axes(draw, table)
    _base_and_board(draw, result)
    _legend(draw, result, table)
    title = (f"Where the centre of a {result.board.width_m:g} x {result.board.height_m:g} m board can go "
             f"(tool {result.tool_length_m:g} m, {result.step_m * 100:g} cm cells; the table seen from above)")
    draw.text((LEFT_PX, 18), title, fill=(0, 0, 0), font=_font(18))
    return image


def _axes(draw: ImageDraw.ImageDraw, table: np.ndarray) -> None:
    font = _font(14)
    low_x, high_x = TABLE_CENTRE_M[0] - TABLE_HALF_M[0], TABLE_CENTRE_M[0] + TABLE_HALF_M[0]
    low_y, high_y = TABLE_CENTRE_M[1] - TABLE_HALF_M[1], TABLE_CENTRE_M[1] + TABLE_HALF_M[1]
    for x in np.arange(np.ceil(low_x / TICK_M) * TICK_M, high_x + 1e-9, TICK_M):
        px = _to_px(np.array([x, low_y]))[0]
        draw.line([px[0], px[1], px[0], px[1] + 6], fill=(0, 0, 0), width=1)
        draw.text((px[0], px[1] + 8), f"{x:+.1f}" if abs(x) > 1e-9 else "0", fill=(0, 0, 0), font=font, anchor="ma")
    for y in np.arange(np.ceil(low_y / TICK_M) * TICK_M, high_y + 1e-9, TICK_M):
        px = _to_px(np.array([low_x, y]))[0]
        draw.line([px[0] - 6, px[1], px[0], px[1]], fill=(0, 0, 0), width=1)
        draw.text((px[0] - 9, px[1]), f"{y:+.1f}" if abs(y) > 1e-9 else "0", fill=(0, 0, 0), font=font, anchor="rm")
    draw.text(((table[0, 0] + table[1, 0]) / 2, table[1, 1] + 32), "x in the robot's base frame (m)", fill=(0, 0, 0),
              font=font, anchor="ma")
    draw.text((8, table[0, 1] - 22), "y (m)", fill=(0, 0, 0), font=font)


def _base_and_board(draw: ImageDraw.ImageDraw, result: WorkspaceMap) -> None:
    font = _font(14)
    centre = _to_px(np.zeros(2))[0]
    r = BASE_RADIUS_M * PX_PER_M
    draw.ellipse([centre[0] - r, centre[1] - r, centre[0] + r, centre[1] + r], fill=(70, 80, 95), outline=(0, 0, 0))
    draw.text((centre[0] + r + 4, centre[1]), "robot base", fill=(0, 0, 0), font=font, anchor="lm")
    board = result.board
    corners = board.to_base(np.array([[0, 0, 0], [board.width_m, 0, 0], [board.width_m, board.height_m, 0], [0, board.height_m, 0]]))
    outline = [tuple(p) for p in _to_px(corners[:, :2])]
    draw.polygon(outline, outline=(0, 0, 0), width=3)
    mid = _to_px(result.current.centre)[0]
    draw.line([mid[0] - 6, mid[1], mid[0] + 6, mid[1]], fill=(0, 0, 0), width=2)
    draw.line([mid[0], mid[1] - 6, mid[0], mid[1] + 6], fill=(0, 0, 0), width=2)
    lowest = max(p[1] for p in outline)
    verdict = "keeps every margin" if result.current.verdict == "ok" else result.current.verdict
    label = (mid[0], lowest + 6)
    text = f"current board: {verdict}"
    draw.rectangle(draw.textbbox(label, text, font=font, anchor="ma"), fill=(255, 255, 255))
    draw.text(label, text, fill=(0, 0, 0), font=font, anchor="ma")


def _legend(draw: ImageDraw.ImageDraw, result: WorkspaceMap, table: np.ndarray) -> None:
    font = _font(14)
    x, y = table[1, 0] + 24, table[0, 1]
    draw.text((x, y), "board centre here:", fill=(0, 0, 0), font=_font(16))
    y += 28
    for verdict in (VERDICTS[-1], *VERDICTS[:-1]):
        draw.rectangle([x, y, x + 18, y + 18], fill=COLOURS[verdict], outline=(60, 60, 60))
        draw.text((x + 26, y + 9), f"{LABELS[verdict]} ({result.counts.get(verdict, 0)})", fill=(0, 0, 0), font=font, anchor="lm")
        y += 26
    draw.rectangle([x, y, x + 18, y + 18], fill=TABLE_RGB, outline=(60, 60, 60))
    draw.text((x + 26, y + 9), "board would overhang the table", fill=(0, 0, 0), font=font, anchor="lm")
    y += 40
    notes = ("Each cell: the board moved there (not turned),", "its corners, edge middles and centre checked",
             "pressed and lifted, in the order above;", "the first check that fails colours it.",
             "Black outline: the board as configured.", "Not checked: the path between the samples", "(robocodraw twin RUN checks a drawing).")
    for line in notes:
        draw.text((x, y), line, fill=(60, 60, 60), font=_font(13))
        y += 19
