"""Strokes that follow the hair: evenly spaced streamlines of the photo's edge tangent flow inside a region.

An illustrator draws hair (and a beard) as long strokes along the strands, as many as its
darkness asks for. Here every seed of a grid inside the region is traced both ways along the
edge tangent flow (:func:`~robocodraw.contours.edge_tangent_flow`) until it leaves the region or
turns sharply, all seeds at once; the longest streamlines are then kept first, each cut where it
would come nearer than a set distance to one already kept (as Jobard and Lefer space
streamlines), so the strokes neither cross nor crowd.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from robocodraw.contours.etf import TangentField
from robocodraw.parts.zones import pixels
from robocodraw.strokes.extract import polyline_length
from robocodraw.strokes.geometry import longest_true_run


@dataclass(frozen=True)
class FlowConfig:
    """How streamlines fill a region.

    Attributes
    ----------
    spacing : float
        Distance (pixels) between neighbouring streamlines; the seeds' grid step.
    separation : float
        A streamline stops this near (pixels) to one already kept.
    min_length : float
        Shortest streamline kept.
    max_length : float
        Longest streamline traced (each way half of it).
    max_turn : float
        Largest turn (degrees) between two steps of 1 px; a sharper turn ends the streamline.
    min_flow : float
        Weakest gradient (share of the image's strongest) that still steers a streamline.
    """

    spacing: float = 7.0
    separation: float = 4.5
    min_length: float = 14.0
    max_length: float = 90.0
    max_turn: float = 40.0
    min_flow: float = 0.0


def _unit_at(field: TangentField, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The tangent (unit vectors) and gradient strength at points (nearest pixel)."""
    rows, cols = pixels(points, field.tx.shape)
    return np.column_stack([field.tx[rows, cols], field.ty[rows, cols]]), field.magnitude[rows, cols]


def _trace(field: TangentField, region: np.ndarray, seeds: np.ndarray, sign: float, steps: int,
           config: FlowConfig) -> np.ndarray:
    """All seeds traced ``steps`` steps of 1 px one way; points after a stop are NaN. Shape (steps + 1, n, 2)."""
    h, w = region.shape
    cos_turn = np.cos(np.radians(config.max_turn))
    path = np.full((steps + 1, len(seeds), 2), np.nan)
    path[0] = seeds
    point = seeds.astype(np.float64).copy()
    heading, _ = _unit_at(field, point)
    heading *= sign
    alive = np.ones(len(seeds), bool)
    for step in range(1, steps + 1):
        tangent, strength = _unit_at(field, point)
        flip = np.sum(tangent * heading, axis=1) < 0
        tangent[flip] *= -1
        turn_ok = np.sum(tangent * heading, axis=1) >= cos_turn
        point = point + tangent
        cols, rows = np.round(point[:, 0]).astype(int), np.round(point[:, 1]).astype(int)
        inside = (cols >= 0) & (rows >= 0) & (cols < w) & (rows < h)
        inside[inside] = region[rows[inside], cols[inside]]
        alive &= inside & turn_ok & (strength >= config.min_flow)
        if not alive.any():
            break
        heading = tangent
        path[step, alive] = point[alive]
    return path


def flow_strokes(field: TangentField, region: np.ndarray, config: FlowConfig = FlowConfig(),
                 avoid: np.ndarray | None = None, limit: int | None = None) -> list[np.ndarray]:
    """Evenly spaced streamlines of a tangent field inside a region, longest first.

    Parameters
    ----------
    field : TangentField
        The photo's edge tangent flow.
    region : ndarray of bool, shape (H, W)
        Where the strokes may go (the hair's dark pixels, a beard).
    config : FlowConfig
    avoid : ndarray of bool, shape (H, W), optional
        Pixels already drawn (outlines, features): streamlines keep ``config.separation`` from them.
    limit : int, optional
        Most streamlines kept.

    Returns
    -------
    list of ndarray of float, shape (N, 2)
        The streamlines, as (x, y) polylines, longest first.
    """
    region = np.asarray(region, bool)
    ys, xs = np.nonzero(region)
    if len(xs) == 0:
        return []
    step = max(1.0, config.spacing)
    offset = (ys.astype(int) // int(step)) % 2 * step / 2  # staggered rows
    on_grid = ((xs + offset) % step < 1) & (ys % int(step) == 0)
    seeds = np.column_stack([xs[on_grid], ys[on_grid]]).astype(np.float64)
    if len(seeds) == 0:
        return []
    half = int(config.max_length / 2)
    forward = _trace(field, region, seeds, 1.0, half, config)
    backward = _trace(field, region, seeds, -1.0, half, config)
    candidates = []
    for i in range(len(seeds)):
        back = backward[:0:-1, i]
        line = np.vstack([back[~np.isnan(back[:, 0])], forward[:, i][~np.isnan(forward[:, i, 0])]])
        if len(line) >= 2 and polyline_length(line) >= config.min_length:
            candidates.append(line)
    candidates.sort(key=len, reverse=True)
    blocked = np.zeros(region.shape, np.uint8)
    if avoid is not None:
        blocked[np.asarray(avoid, bool)] = 1
        blocked = cv2.dilate(blocked, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3)))
    thickness = max(1, int(round(2 * config.separation)))
    kept: list[np.ndarray] = []
    for line in candidates:
        free = blocked[pixels(line, blocked.shape)] == 0
        best = longest_true_run(free)
        if best is None:
            continue
        piece = line[best[0] : best[1]]
        if len(piece) < 2 or polyline_length(piece) < config.min_length:
            continue
        kept.append(piece)
        cv2.polylines(blocked, [np.round(piece).astype(np.int32)], False, 1, thickness)
        if limit is not None and len(kept) >= limit:
            break
    return kept

