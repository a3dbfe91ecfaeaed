"""Cleaning a binary line image before thinning: specks, pin holes, solid blobs."""

from __future__ import annotations

import cv2
import numpy as np

from robocodraw.errors import RobocodrawError


def _as_mask(lines: np.ndarray) -> np.ndarray:
    arr = np.asarray(lines)
    if arr.ndim != 2 or arr.size == 0:
        raise RobocodrawError(f"expected a non-empty 2-D line image, got shape {arr.shape}")
    return arr.astype(bool)


def drop_small_components(mask: np.ndarray, min_area: int, connectivity: int = 8) -> np.ndarray:
    """Remove the connected components of ``mask`` with fewer than ``min_area`` pixels."""
    if min_area <= 1:
        return mask.copy()
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=connectivity)
    keep = stats[:, cv2.CC_STAT_AREA] >= min_area
    keep[0] = False
    return keep[labels]


def fill_small_holes(mask: np.ndarray, max_area: int) -> np.ndarray:
    """Fill background holes (4-connected, not touching the border) of at most ``max_area`` pixels."""
    if max_area <= 0:
        return mask.copy()
    background = (~mask).astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(background, connectivity=4)
    h, w = mask.shape
    x, y, bw, bh, area = (stats[:, i] for i in range(5))
    inner = (x > 0) & (y > 0) & (x + bw < w) & (y + bh < h)
    fill = inner & (area <= max_area)
    fill[0] = False  # label 0 is the ink itself
    return mask | fill[labels]


def outline_blobs(mask: np.ndarray, min_width: int) -> np.ndarray:
    """Replace the solid parts of ``mask`` at least ``min_width`` pixels thick by their 1-px outline.

    A pen draws a filled dot or blob best as its outline; thinning would shrink it to a speck.
    """
    if min_width <= 1:
        return mask.copy()
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (min_width, min_width))
    ink = mask.astype(np.uint8)
    solid = cv2.morphologyEx(ink, cv2.MORPH_OPEN, kernel)
    if not solid.any():
        return mask.copy()
    inner = cv2.erode(solid, cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3)))
    return mask & ~(inner.astype(bool))


def clean_lines(lines: np.ndarray, speck_area: int = 6, hole_area: int = 4, blob_width: int = 5) -> np.ndarray:
    """Clean a binary line image: fill pin holes, outline solid blobs, drop specks.

    Parameters
    ----------
    lines : ndarray of bool, shape (H, W)
        True on line pixels.
    speck_area : int
        Components smaller than this many pixels are dropped.
    hole_area : int
        Holes of at most this many pixels inside lines are filled.
    blob_width : int
        Solid regions at least this thick become their outline.

    Returns
    -------
    ndarray of bool, shape (H, W)
    """
    mask = _as_mask(lines)
    mask = fill_small_holes(mask, hole_area)
    mask = outline_blobs(mask, blob_width)
    return drop_small_components(mask, speck_area)
