"""Shading as in the paper's system: dark filled regions (hair) drawn as parallel hatch lines."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from robocodraw.contours.etf import _as_unit_float
from robocodraw.errors import RobocodrawError


@dataclass(frozen=True)
class HatchConfig:
    """Parameters of hatch shading.

    Attributes
    ----------
    dark_threshold : float
        Pixels darker than this (on the 0–255 scale) may be shaded.
    min_width : int
        A dark region must be at least this many pixels thick (thin dark lines are not shaded).
    min_area : int
        Dark regions smaller than this many pixels are not shaded.
    inset : int
        Hatch lines stop this many pixels inside the region's border, clear of its outline.
    spacing : float
        Distance between neighbouring hatch lines, in pixels.
    angle : float
        Direction of the hatch lines in degrees, counter-clockwise from the x axis (image up).
    line_width : float
        Width of each hatch line in pixels.
    """

    dark_threshold: float = 64.0
    min_width: int = 7
    min_area: int = 200
    inset: int = 3
    spacing: float = 8.0
    angle: float = 45.0
    line_width: float = 1.5

    def __post_init__(self) -> None:
        if self.min_width < 1 or self.min_area < 0 or self.inset < 0 or self.spacing <= self.line_width or self.line_width <= 0:
            raise RobocodrawError("hatch shading needs min_width >= 1, min_area >= 0, inset >= 0 and spacing > line_width > 0")


def dark_regions(gray: np.ndarray, config: HatchConfig = HatchConfig()) -> np.ndarray:
    """Dark, filled regions of an image (bool mask), shrunk by ``config.inset`` pixels."""
    img = _as_unit_float(gray)
    dark = (img * 255.0 < config.dark_threshold).astype(np.uint8)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (config.min_width, config.min_width))
    dark = cv2.morphologyEx(dark, cv2.MORPH_OPEN, kernel)
    if config.inset > 0:
        size = 2 * config.inset + 1
        dark = cv2.erode(dark, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size)))
    count, labels, stats, _ = cv2.connectedComponentsWithStats(dark, connectivity=8)
    keep = np.zeros(count, dtype=bool)
    keep[1:] = stats[1:, cv2.CC_STAT_AREA] >= config.min_area
    return keep[labels]


def hatch_shading(gray: np.ndarray, config: HatchConfig = HatchConfig()) -> np.ndarray:
    """Hatch lines filling the dark regions of an image.

    Parameters
    ----------
    gray : ndarray, shape (H, W)
        uint8 (0–255) or float (0–1) image.
    config : HatchConfig
        Darkness threshold, spacing, angle and width of the lines.

    Returns
    -------
    ndarray of bool, shape (H, W)
        True on hatch-line pixels (to be OR-ed with a contour image).
    """
    region = dark_regions(gray, config)
    h, w = region.shape
    theta = math.radians(config.angle)
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    # Signed distance along the normal of the hatch direction (y points down in images).
    across = xs * np.float32(math.sin(theta)) + ys * np.float32(math.cos(theta))
    on_line = np.mod(across, np.float32(config.spacing)) < np.float32(config.line_width)
    return region & on_line
