"""Centre lines of thin dark features: a brow, a closed mouth or a pen line is drawn once.

An edge filter (FDoG, XDoG) marks both sides of a dark line a few pixels wide, so the strokes
would go round it as a loop. Thin dark features are found with a morphological black-hat
(closing minus image: what is darker than its surroundings and narrower than the kernel), and
replaced by their skeleton.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from robocodraw.contours.etf import _as_unit_float
from robocodraw.errors import RobocodrawError

#: Share of a thin feature's centre line that may be wider than ``max_width`` (its crossings).
MAX_WIDE_SHARE = 0.1


@dataclass(frozen=True)
class CentreLineConfig:
    """Which dark features count as thin, and how far their edge lines reach.

    Attributes
    ----------
    max_width : int
        Features at most this many pixels wide are drawn along their centre (0 turns it off).
    contrast : float
        How much darker than its surroundings (0–255 scale) a thin feature must be.
    min_length : int
        Thin features whose skeleton is shorter than this many pixels are left to the edge filter.
    edge_margin : int
        Edge-filter line pixels within this distance of a thin feature are its outline and
        are removed.
    missed_area : int
        Where two thin lines run together into one wider band, its single centre line leaves the
        band's sides undrawn: dark pieces of a thin feature at least this many pixels large that
        the traced strokes pass farther than the feature's half width from are traced as
        strokes of their own (0: off; see :func:`missed_thin_ink`).
    """

    max_width: int = 5
    contrast: float = 40.0
    min_length: int = 8
    edge_margin: int = 2
    missed_area: int = 6

    def __post_init__(self) -> None:
        if min(self.max_width, self.min_length, self.edge_margin, self.missed_area) < 0 or not self.contrast > 0:
            raise RobocodrawError("centre lines need max_width, min_length, edge_margin, missed_area >= 0 and contrast > 0")


def thin_dark_features(gray: np.ndarray, config: CentreLineConfig = CentreLineConfig()) -> np.ndarray:
    """Mask of the dark features at most ``config.max_width`` pixels wide.

    Parameters
    ----------
    gray : ndarray, shape (H, W)
        uint8, uint16 or float (0–1) image.
    config : CentreLineConfig

    Returns
    -------
    ndarray of bool, shape (H, W)
    """
    image = _as_unit_float(gray) * 255.0
    if config.max_width <= 0:
        return np.zeros(image.shape, bool)
    side = config.max_width + 2 + (config.max_width % 2 == 0)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (side, side))
    blackhat = cv2.morphologyEx(image, cv2.MORPH_CLOSE, kernel) - image
    mask = (blackhat > config.contrast).astype(np.uint8)
    # keep components that are line-like: long skeleton, no part wider than max_width
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if count <= 1:
        return np.zeros(image.shape, bool)
    # widths are measured at half of each feature's darkness, not on its faint (anti-aliased) fringe
    peak = np.zeros(count, np.float32)
    np.maximum.at(peak, labels.ravel(), blackhat.ravel())
    core = (mask > 0) & (blackhat >= np.maximum(config.contrast, 0.5 * peak[labels]))
    distance = cv2.distanceTransform(core.astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    from robocodraw.strokes.thinning import medial_thin

    skeleton = medial_thin(core)
    length = np.bincount(labels[skeleton], minlength=count)
    # a line w pixels wide has its centre pixels about (w + 1) / 2 from the background; a feature is
    # thin when nearly all of its centre is (where thin lines cross, the centre is wider for a few pixels)
    wide = skeleton & (2 * distance - 1 > config.max_width + 0.5)
    wide_share = np.bincount(labels[wide], minlength=count) / np.maximum(length, 1)
    keep = (length >= config.min_length) & (wide_share <= MAX_WIDE_SHARE)
    keep[0] = False
    return keep[labels]


def missed_thin_ink(strokes: list[np.ndarray], gray: np.ndarray, thin: np.ndarray, min_area: int) -> np.ndarray:
    """The dark pixels of thin features that no stroke covers: what a single centre line misses.

    A stroke covers the pixels within its feature's half width (the median distance from the
    feature's centre line to its edge, as the thin mask measures it). Where two lines merge
    into a band wider than one line, its sides stay uncovered.

    Parameters
    ----------
    strokes : list of ndarray (n, 2)
        Traced polylines in pixel coordinates (x = column, y = row).
    gray : ndarray, shape (H, W)
        The image (uint8, uint16 or float 0–1).
    thin : ndarray of bool, shape (H, W)
        The thin dark features (:func:`thin_dark_features`).
    min_area : int
        Uncovered pieces smaller than this many pixels are left out (0: none is returned).

    Returns
    -------
    ndarray of bool, shape (H, W)
        The uncovered pieces (8-connected), each at least ``min_area`` pixels.
    """
    thin = np.asarray(thin, bool)
    if min_area <= 0 or not thin.any():
        return np.zeros(thin.shape, bool)
    from robocodraw.strokes.metrics import sample_polyline
    from robocodraw.strokes.thinning import medial_thin

    count, labels = cv2.connectedComponents(thin.astype(np.uint8), connectivity=8)
    inside = cv2.distanceTransform(thin.astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    centre = medial_thin(thin)
    half_width = np.zeros(count, np.float32)
    for label in np.unique(labels[centre]):
        half_width[label] = np.median(inside[centre & (labels == label)])
    ys, xs = np.nonzero(thin & (_as_unit_float(gray) < 0.5))
    samples = [sample_polyline(s, 0.25) for s in strokes if len(s)]
    away = np.full(len(xs), np.inf)
    if samples and len(xs):
        from scipy.spatial import cKDTree

        away, _ = cKDTree(np.vstack(samples)).query(np.column_stack([xs, ys]).astype(np.float64))
    missed = np.zeros(thin.shape, np.uint8)
    missed[ys, xs] = away > half_width[labels[ys, xs]]
    count, pieces, stats, _ = cv2.connectedComponentsWithStats(missed, connectivity=8)
    big = stats[:, cv2.CC_STAT_AREA] >= min_area
    big[0] = False
    return big[pieces]


def with_centre_lines(lines: np.ndarray, gray: np.ndarray, config: CentreLineConfig = CentreLineConfig()) -> np.ndarray:
    """Replace the outlines that an edge filter drew round thin dark features by their centre lines.

    Parameters
    ----------
    lines : ndarray of bool, shape (H, W)
        Edge-filter line image (True = ink).
    gray : ndarray, shape (H, W)
        The image it was computed from.
    config : CentreLineConfig

    Returns
    -------
    ndarray of bool, shape (H, W)
    """
    thin = thin_dark_features(gray, config)
    if not thin.any():
        return np.asarray(lines, bool).copy()
    from robocodraw.strokes.thinning import medial_thin

    size = 2 * config.edge_margin + 1
    near = cv2.dilate(thin.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))).astype(bool)
    return (np.asarray(lines, bool) & ~near) | medial_thin(thin)


def centre_on_dark_lines(strokes: list[np.ndarray], gray: np.ndarray, thin: np.ndarray, reach: float = 2.5) -> list[np.ndarray]:
    """Move stroke points that lie on thin dark features onto the features' centres, to a fraction of a pixel.

    A traced centre line runs through pixel centres, up to half a pixel off the middle of a line
    whose width is even or whose edges are anti-aliased. Each point on ``thin`` (grown by one
    pixel) moves along the stroke's normal to the darkness-weighted centre of the image across
    it, at most ``reach`` pixels away.

    Parameters
    ----------
    strokes : list of ndarray (n, 2)
        Polylines in pixel coordinates (x = column, y = row).
    gray : ndarray, shape (H, W)
        The image (uint8, uint16 or float 0–1).
    thin : ndarray of bool, shape (H, W)
        The thin dark features (:func:`thin_dark_features`).
    reach : float
        Farthest look, and move, across the stroke (pixels).

    Returns
    -------
    list of ndarray (n, 2)
        New arrays; points off the thin features are unchanged.
    """
    dark = np.float32(255.0) - _as_unit_float(gray).astype(np.float32) * np.float32(255.0)
    near = cv2.dilate(np.asarray(thin, np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    h, w = near.shape
    offsets = np.linspace(-reach, reach, int(round(4 * reach)) + 1, dtype=np.float32)
    out = []
    for stroke in strokes:
        pts = np.asarray(stroke, dtype=np.float64).reshape(-1, 2)
        if len(pts) < 2:
            out.append(pts.copy())
            continue
        ix = np.clip(np.rint(pts).astype(int), 0, [w - 1, h - 1])
        on = near[ix[:, 1], ix[:, 0]]
        if not on.any():
            out.append(pts.copy())
            continue
        tangent = np.gradient(pts, axis=0)
        tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
        normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
        across = pts[:, None, :] + offsets[None, :, None] * normal[:, None, :]  # (n, k, 2)
        profile = cv2.remap(dark, across[..., 0].astype(np.float32), across[..., 1].astype(np.float32), cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
        weight = np.maximum(profile - 0.5 * profile.max(axis=1, keepdims=True), 0.0)
        total = weight.sum(axis=1)
        shift = np.where(total > 0, (weight * offsets[None, :]).sum(axis=1) / np.maximum(total, 1e-9), 0.0)
        moved = pts + np.where(on, shift, 0.0)[:, None] * normal
        out.append(moved)
    return out
