"""How the person's eyes and brows are drawn: a filled pupil where the iris is darkest, and the brows'
tone (dark, plain or fair) read from the photo. :mod:`robocodraw.parts.portrait` draws them.
"""

from __future__ import annotations

import cv2
import numpy as np

from robocodraw.face import mesh as fm
from robocodraw.face.mesh import FaceMesh

#: An eye open less than this (pixels between the mid lids) is closed: no pupil.
MIN_EYE_OPENING = 2.0
#: The pupil's centre is the darkness-weighted mean of the eye's darkest share of pixels (percent).
PUPIL_DARKEST = 30
#: Pupil radius bounds: at least this many pixels, at most this share of the eye's width.
PUPIL_MIN_RADIUS, PUPIL_MAX_WIDTH_SHARE = 1.5, 0.25
#: The spiral's pitch (pixels between turns: about one pen width on the default board, so the
#: pupil is filled), its points per turn, and the radius (pixels) it winds in to.
PUPIL_PITCH, PUPIL_POINTS_PER_TURN, PUPIL_CORE = 1.0, 24, 0.6


def pupil_spiral(gray: np.ndarray, eye: np.ndarray, upper: np.ndarray, lower: np.ndarray, size: float) -> np.ndarray | None:
    """A filled pupil (a spiral) where the photo is darkest inside the eye contour, or None for a closed eye."""
    mask = np.zeros(gray.shape, np.uint8)
    cv2.fillPoly(mask, [np.round(eye).astype(np.int32)], 1)
    ys, xs = np.nonzero(mask)
    opening = float(np.linalg.norm(upper - lower))
    width = float(np.ptp(eye[:, 0]))
    if len(xs) < 6 or opening < MIN_EYE_OPENING:
        return None
    values = gray[ys, xs].astype(np.float64)
    dark = values <= np.percentile(values, PUPIL_DARKEST)
    weights = (255.0 - values[dark]) ** 2
    centre = np.array([np.average(xs[dark], weights=weights), np.average(ys[dark], weights=weights)])
    radius = float(np.clip(size * opening, PUPIL_MIN_RADIUS, PUPIL_MAX_WIDTH_SHARE * width))
    turns = max(1.0, radius / PUPIL_PITCH)
    theta = np.linspace(0.0, 2 * np.pi * turns, max(PUPIL_POINTS_PER_TURN // 2, int(PUPIL_POINTS_PER_TURN * turns)))
    r = radius * (1.0 - theta / theta[-1] * (1.0 - PUPIL_CORE / radius))
    return centre + np.column_stack([r * np.cos(theta), r * np.sin(theta)])


#: Points of each mesh brow outline on its upper edge (the rest run back along the lower edge).
BROW_EDGE = 5
#: A brow's tone is its median grey over the skin's: under DARK_BROW it is drawn heavy (outline and
#: a middle line), over LIGHT_BROW light (the upper edge only). On 13 held-out photos dark brows
#: measured 0.39 to 0.42, fair ones 0.70 to 0.87 (and a dark skin's 0.91).
DARK_BROW, LIGHT_BROW = 0.5, 0.69
#: A brow is taken as light only on light skin (median grey over this; held-out light skins 141 to
#: 171, dark ones 108 to 116): on dark skin a dark brow has little contrast and is drawn whole.
LIGHT_SKIN_GREY = 125.0


def brow_tone(photo: np.ndarray, mesh: FaceMesh, skin_grey: float) -> float:
    """The brows' median grey (both together) as a share of the skin's median grey; between the
    two thresholds (drawn as outlines) on dark skin (see :data:`LIGHT_SKIN_GREY`)."""
    mask = np.zeros(photo.shape, np.uint8)
    for brow in (fm.BROW_IMAGE_LEFT, fm.BROW_IMAGE_RIGHT):
        cv2.fillPoly(mask, [np.round(mesh.part(brow)).astype(np.int32)], 1)
    inside = photo[mask.astype(bool)]
    if not inside.size:
        return 1.0
    grey = float(np.median(inside))
    tone = grey / max(skin_grey, 1.0)
    return tone if tone < LIGHT_BROW or skin_grey > LIGHT_SKIN_GREY else (DARK_BROW + LIGHT_BROW) / 2
