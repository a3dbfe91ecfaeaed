"""One picture of the whole pipeline, as the paper's Fig. 2: a row of labelled panels."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

PANEL = 256
LABEL_HEIGHT = 22
GAP = 12


def _as_rgb(image: np.ndarray) -> Image.Image:
    arr = np.asarray(image)
    if arr.dtype == bool:
        arr = np.where(arr, 0, 255).astype(np.uint8)
    elif arr.dtype != np.uint8:
        arr = np.clip(arr * 255.0, 0, 255).astype(np.uint8)
    return Image.fromarray(arr).convert("RGB")


def _fit(image: Image.Image, size: int) -> Image.Image:
    """Scale to fit a size x size square, centred on white."""
    scale = size / max(image.size)
    resized = image.resize((max(1, round(image.width * scale)), max(1, round(image.height * scale))), Image.LANCZOS)
    canvas = Image.new("RGB", (size, size), "white")
    canvas.paste(resized, ((size - resized.width) // 2, (size - resized.height) // 2))
    return canvas


def compose_report(panels: list[tuple[str, np.ndarray]], path: str | os.PathLike, footer: str = "") -> Path:
    """Write a row of labelled panels joined by arrows.

    Parameters
    ----------
    panels : list of (label, image)
        Images are uint8 gray/RGB, float in [0, 1], or bool (True = ink).
    path : path-like
        PNG to write.
    footer : str
        One line of text under the panels (timings, stroke count, ...).

    Returns
    -------
    Path
    """
    font = ImageFont.load_default()
    n = len(panels)
    width = n * PANEL + (n + 1) * GAP * 2
    height = PANEL + LABEL_HEIGHT * 2 + GAP * 2 + (LABEL_HEIGHT if footer else 0)
    canvas = Image.new("RGB", (width, height), "white")
    draw = ImageDraw.Draw(canvas)
    for i, (label, image) in enumerate(panels):
        x = GAP * 2 + i * (PANEL + GAP * 2)
        y = GAP + LABEL_HEIGHT
        canvas.paste(_fit(_as_rgb(image), PANEL), (x, y))
        draw.rectangle([x - 1, y - 1, x + PANEL, y + PANEL], outline=(180, 180, 180))
        text_w = draw.textlength(label, font=font)
        draw.text((x + (PANEL - text_w) / 2, GAP), label, fill="black", font=font)
        if i + 1 < n:
            ax, ay = x + PANEL + 4, y + PANEL // 2
            draw.line([ax, ay, ax + GAP * 2 - 8, ay], fill=(90, 90, 90), width=2)
            draw.polygon([(ax + GAP * 2 - 6, ay), (ax + GAP * 2 - 12, ay - 4), (ax + GAP * 2 - 12, ay + 4)], fill=(90, 90, 90))
    if footer:
        draw.text((GAP * 2, GAP + LABEL_HEIGHT + PANEL + GAP), footer, fill=(60, 60, 60), font=font)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    canvas.save(path)
    return path


def write_report(out: Path, summary: dict[str, Any]) -> Path:
    """Compose ``report.png`` from the images that the stages wrote into ``out``."""
    from robocodraw.images import load_gray, load_rgb
    from robocodraw.strokes.render import PREVIEW_GAP_PX

    def strokes_panel(path: Path):
        """The left panel of ``preview.png``: the strokes in their colours over the faded avatar."""
        preview = load_rgb(path)
        return preview[:, : (preview.shape[1] - PREVIEW_GAP_PX) // 2]

    panels = []
    for label, name, loader in (
        ("photo", "photo.png", load_rgb),
        ("aligned face", "face.png", load_gray),
        ("avatar (AvatarGAN)", "avatar.png", load_gray),
        ("lines (FDoG)", "contours.png", load_gray),
        ("strokes", "preview.png", strokes_panel),
        ("drawing", "drawing.png", load_rgb),
    ):
        if (out / name).exists():
            panels.append((label, loader(out / name)))
    estimate = summary.get("estimated_drawing_s", {})
    footer = (
        f"{summary.get('strokes', '?')} strokes, {summary.get('plan', {}).get('lifts', '?')} pen lifts; "
        f"estimated drawing {estimate.get('chosen', '?')} s ({summary.get('plan', {}).get('solver', '?')})"
        + (f" vs {estimate['greedy']} s (greedy)" if "greedy" in estimate else "")
    )
    return compose_report(panels, out / "report.png", footer)
