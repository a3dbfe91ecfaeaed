"""The report's figure: each group's avatars and its tiled strokes."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robocodraw.drawing import Drawing


def group_figure(avatars: Sequence[Sequence[np.ndarray]], drawings: Sequence[Drawing], cell: int = 128) -> np.ndarray:
    """One row per group: its avatars, then (in the last column) its tiled strokes, black on white; gray uint8."""
    from robocodraw.strokes.render import draw_strokes
    from robocodraw.style.data import image_grid

    columns = max(len(images) for images in avatars)
    rows = []
    for images, drawing in zip(avatars, drawings):
        side = max(drawing.width, drawing.height)
        centred = Drawing(side, side, [s + [(side - drawing.width) / 2, (side - drawing.height) / 2] for s in drawing.strokes])
        canvas = draw_strokes(np.full((side, side, 3), 255, np.uint8), centred, thickness=2, colours=[(0, 0, 0)] * len(drawing))
        blank = np.full((cell, cell), 255, np.uint8)
        rows.append([*images, *[blank] * (columns - len(images)), canvas[..., 0]])
    return image_grid(rows, cell)


def figure_path(report: str | Path) -> Path:
    """Where the group figure of the report ``report`` goes: ``<stem>-groups.png`` beside it."""
    report = Path(report)
    return report.with_name(report.stem + "-groups.png")
