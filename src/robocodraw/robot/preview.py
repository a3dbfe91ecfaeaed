"""Pictures of a (simulated) run: an animated GIF, an MP4 where imageio-ffmpeg is installed, a final PNG."""

from __future__ import annotations

import enum
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from robocodraw.robot.backends import SimTrace
from robocodraw.robot.board import Board

INK = (20, 20, 20)
TRAVEL = (200, 205, 215)  # pen-up moves, faint
PEN = (220, 40, 40)
PAPER = (255, 255, 255)
EDGE = (150, 150, 150)


@dataclass
class PreviewSettings:
    """Size and pacing of the preview.

    Attributes
    ----------
    size_px : int
        Longer side of the pictures.
    max_frames : int
        Frames of the animation at most (spread evenly over the run's time).
    fps : float
        Frames per second of the animation.
    travel : bool
        Also draw the pen-up moves, faintly (off by default: a visitor sees only the ink).
    """

    size_px: int = 480
    max_frames: int = 120
    fps: float = 12.0
    travel: bool = False


def _canvas(board: Board, size_px: int) -> tuple[Image.Image, float]:
    scale = size_px / max(board.width_m, board.height_m)
    w, h = max(2, 2 * round(board.width_m * scale / 2)), max(2, 2 * round(board.height_m * scale / 2))
    img = Image.new("RGB", (w, h), PAPER)
    ImageDraw.Draw(img).rectangle([0, 0, w - 1, h - 1], outline=EDGE)
    return img, scale


def _px(uv: np.ndarray, scale: float, height: int) -> tuple[float, float]:
    return float(uv[0] * scale), float(height - 1 - uv[1] * scale)  # board +v is up


class Preview(enum.Enum):
    """What the simulator leaves in the job folder: nothing, ``drawing.png``, or also ``drawing.gif``
    (and ``drawing.mp4`` with imageio-ffmpeg), the animation of the pen (about 1 s to write)."""

    NONE = "none"
    STILL = "still"
    ANIMATED = "animated"


def write_drawing_preview(
    trace: SimTrace,
    board: Board,
    out_dir: str | os.PathLike,
    already_drawn: list[np.ndarray] | None = None,
    settings: PreviewSettings | None = None,
    inks: list[tuple[int, int, int]] | None = None,
    animated: bool = True,
) -> list[Path]:
    """Write ``drawing.png`` and, when ``animated``, ``drawing.gif`` (and ``drawing.mp4`` when possible).

    Parameters
    ----------
    trace : SimTrace
        Tool positions over time from :class:`robocodraw.robot.backends.SimBackend`.
    board : Board
        Gives the canvas (the board rectangle).
    out_dir : path-like
        Destination folder.
    already_drawn : list of ndarray (n, 2), optional
        Board ``(u, v)`` polylines finished by earlier runs, drawn from the first frame.
    settings : PreviewSettings, optional
    inks : list of RGB, optional
        Ink colour of each drawn-order stroke (its layer's colour); default all :data:`INK`.
    animated : bool
        Also write the animation (the frames are drawn only then).

    Returns
    -------
    list of Path
        The files written.
    """
    settings = settings or PreviewSettings()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    base, scale = _canvas(board, settings.size_px)
    height = base.height
    draw = ImageDraw.Draw(base)

    def ink(stroke: int) -> tuple[int, int, int]:
        return inks[stroke] if inks is not None and 0 <= stroke < len(inks) else INK

    for k, line in enumerate(already_drawn or []):
        if len(line) > 1:
            draw.line([_px(p, scale, height) for p in line], fill=ink(k), width=2)
    times = np.asarray(trace.times, dtype=float)
    points = np.asarray(trace.points, dtype=float).reshape(-1, 3)
    colours = [ink(k) for k in (trace.strokes if len(trace.strokes) == len(times) else [-1] * len(times))]
    if not animated:
        for j in range(len(times) - 1):
            _segment(draw, points[j], points[j + 1], scale, height, colours[j + 1], settings.travel)
        base.save(out_dir / "drawing.png")
        return [out_dir / "drawing.png"]
    frames = _frames(draw, base, times, points, colours, scale, settings) if len(times) > 1 else [base.copy()]
    written = [out_dir / "drawing.png", out_dir / "drawing.gif"]
    final = base.copy()
    final.save(written[0])
    frames.append(final)
    duration = int(round(1000 / settings.fps))
    palette = [f.convert("P", palette=Image.Palette.ADAPTIVE, colors=32) for f in frames]
    palette[0].save(written[1], save_all=True, append_images=palette[1:], duration=[duration] * (len(palette) - 1) + [2000], loop=0)
    mp4 = _write_mp4(frames, out_dir / "drawing.mp4", settings.fps)
    return written + ([mp4] if mp4 else [])


def _frames(draw: ImageDraw.ImageDraw, base: Image.Image, times: np.ndarray, points: np.ndarray, colours: list, scale: float,
            settings: PreviewSettings) -> list[Image.Image]:
    """The animation's frames, evenly spaced in time: the ink so far on ``base`` (drawn into it) and the pen."""
    height = base.height
    n_frames = max(2, min(settings.max_frames, math.ceil((times[-1] - times[0]) * settings.fps / 4) + 1))
    frames = []
    j = 0
    for t in np.linspace(times[0], times[-1], n_frames):
        while j + 1 < len(times) and times[j + 1] <= t:
            _segment(draw, points[j], points[j + 1], scale, height, colours[j + 1], settings.travel)
            j += 1
        pen = points[j]
        frame = base.copy()
        if j + 1 < len(times) and times[j + 1] > times[j]:
            f = (t - times[j]) / (times[j + 1] - times[j])
            pen = points[j] + f * (points[j + 1] - points[j])
            _segment(ImageDraw.Draw(frame), points[j], pen, scale, height, colours[j + 1], settings.travel)
        x, y = _px(pen, scale, height)
        r = 3 if pen[2] <= 0 else 5
        ImageDraw.Draw(frame).ellipse([x - r, y - r, x + r, y + r], outline=PEN, width=2)
        frames.append(frame)
    return frames


def _segment(draw: ImageDraw.ImageDraw, a: np.ndarray, b: np.ndarray, scale: float, height: int, ink=INK,
             travel: bool = False) -> None:
    down = a[2] <= 1e-9 and b[2] <= 1e-9
    if not (down or travel):
        return
    draw.line([_px(a, scale, height), _px(b, scale, height)], fill=ink if down else TRAVEL, width=2 if down else 1)


def _write_mp4(frames: list[Image.Image], path: Path, fps: float) -> Path | None:
    """MP4 through imageio's ffmpeg plugin; ``None`` when imageio-ffmpeg is not installed."""
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return None
    with imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=2) as writer:
        for frame in frames:
            writer.append_data(np.asarray(frame))
    return path
