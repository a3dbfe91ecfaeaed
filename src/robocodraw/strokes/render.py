"""Pictures of strokes: an SVG with one polyline per stroke, and a colour preview (as the paper's Fig. 8)."""

from __future__ import annotations

import colorsys

import cv2
import numpy as np

from robocodraw.drawing import Drawing, hex_colour, layer_hex, layer_name


def stroke_colours(count: int) -> list[tuple[int, int, int]]:
    """``count`` distinct, fairly dark RGB colours (golden-ratio hue steps)."""
    colours = []
    for i in range(count):
        r, g, b = colorsys.hsv_to_rgb((i * 0.618033988749895) % 1.0, 0.85, 0.8)
        colours.append((int(r * 255), int(g * 255), int(b * 255)))
    return colours


def drawing_to_svg(drawing: Drawing, stroke_width: float = 1.0, colour: str = "black", coloured: bool = False) -> str:
    """An SVG document with one ``<polyline>`` per stroke, ``viewBox`` = the image size.

    Parameters
    ----------
    drawing : Drawing
        Strokes in pixel coordinates.
    stroke_width : float
        Line width in pixels.
    colour : str
        SVG colour of every stroke (ignored when ``coloured``); a drawing with several layers
        gets one group per layer, in the layer's colour.
    coloured : bool
        Give each stroke its own colour.
    """
    w, h = int(drawing.width), int(drawing.height)
    colours = stroke_colours(len(drawing.strokes))
    several = len(drawing.layer_ids()) > 1
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">',
    ]
    for layer in drawing.layer_ids():
        ink = layer_hex(layer) if several else colour
        lines.append(f'<g id="{layer_name(layer).replace(" ", "")}" fill="none" stroke="{ink}" stroke-width="{stroke_width:g}" '
                     'stroke-linecap="round" stroke-linejoin="round">')
        for i in (i for i, v in enumerate(drawing.layers) if v == layer):
            pts = " ".join(f"{x:.2f},{y:.2f}" for x, y in drawing.strokes[i])
            style = f' stroke="{hex_colour(colours[i])}"' if coloured else ""
            lines.append(f'<polyline id="stroke{i}"{style} points="{pts}"/>')
        lines.append("</g>")
    lines += ["</svg>", ""]
    return "\n".join(lines)


def draw_strokes(canvas: np.ndarray, drawing: Drawing, scale: float = 1.0, thickness: int = 1,
                 colours: list[tuple[int, int, int]] | None = None, mark_ends: bool = False) -> np.ndarray:
    """Draw the strokes onto an RGB ``canvas`` (in place, anti-aliased) and return it.

    Stroke coordinates are pixel centres; ``scale`` maps them onto a canvas ``scale`` times larger.
    """
    colours = colours or stroke_colours(len(drawing.strokes))
    shift = 4  # sub-pixel bits of cv2.polylines
    for stroke, colour in zip(drawing.strokes, colours):
        if len(stroke) == 0:
            continue
        pts = np.rint((stroke + 0.5) * scale * (1 << shift)).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(canvas, [pts], False, colour, thickness, cv2.LINE_AA, shift)
        if mark_ends:
            for end in (pts[0, 0], pts[-1, 0]):
                cv2.circle(canvas, tuple(int(v) for v in end), int(1.5 * thickness * (1 << shift)), colour, -1, cv2.LINE_AA, shift)
    return canvas


def stroke_mask(strokes: list[np.ndarray], shape: tuple[int, ...]) -> np.ndarray:
    """The strokes drawn 1 px wide (points rounded to pixels, not anti-aliased) as a bool mask of ``shape``."""
    canvas = np.zeros(shape[:2], np.uint8)
    for stroke in strokes:
        cv2.polylines(canvas, [np.round(stroke).astype(np.int32)], False, 1, 1)
    return canvas.astype(bool)


#: Width of the divider between the two panels of :func:`render_preview`, pixels.
PREVIEW_GAP_PX = 4


def render_preview(gray: np.ndarray, lines: np.ndarray, drawing: Drawing, scale: int = 2) -> np.ndarray:
    """Side-by-side preview: each stroke in its own colour over the faded input, and the strokes over the contours.

    Parameters
    ----------
    gray : ndarray of uint8, shape (H, W)
        The input image.
    lines : ndarray of bool, shape (H, W)
        The contour image the strokes were traced from.
    drawing : Drawing
        The strokes.
    scale : int
        Enlargement of each panel, so 1-px strokes stay visible.

    Returns
    -------
    ndarray of uint8, shape (H·scale, 2·W·scale, 3), RGB
    """
    g = np.asarray(gray)
    if g.dtype != np.uint8:
        g = np.clip(g * 255.0 if g.dtype.kind == "f" else g, 0, 255).astype(np.uint8)
    h, w = g.shape
    size = (w * scale, h * scale)
    faded = (255 - (255 - g.astype(np.float32)) * 0.3).astype(np.uint8)
    left = cv2.cvtColor(cv2.resize(faded, size, interpolation=cv2.INTER_LINEAR), cv2.COLOR_GRAY2RGB)
    contour = np.where(np.asarray(lines, dtype=bool), 170, 255).astype(np.uint8)
    right = cv2.cvtColor(cv2.resize(contour, size, interpolation=cv2.INTER_NEAREST), cv2.COLOR_GRAY2RGB)
    colours = stroke_colours(len(drawing.strokes))
    draw_strokes(left, drawing, scale, thickness=max(1, scale), colours=colours, mark_ends=True)
    draw_strokes(right, drawing, scale, thickness=1, colours=colours)
    gap = np.full((h * scale, PREVIEW_GAP_PX, 3), 255, np.uint8)
    gap[:, 1:3] = 200
    return np.hstack([left, gap, right])
