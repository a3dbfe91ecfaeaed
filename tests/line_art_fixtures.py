"""Synthetic line drawings: dark lines of a known width and centre, for the line-art checks (tests and benchmarks)."""

from __future__ import annotations

import cv2
import numpy as np

SUPERSAMPLE = 4


def line_art(seed: int, size: int = 256, width: float = 3.0, curves: int = 4, opencv: bool = False) -> tuple[np.ndarray, list[np.ndarray]]:
    """A white picture with ``curves`` wavy lines and a circle, each ``width`` pixels wide, anti-aliased.

    With ``opencv`` the lines are drawn as most programs draw them, with ``cv2.polylines`` of
    thickness ``width`` and anti-aliasing: they come out about two pixels wider.

    Returns
    -------
    (image, centres)
        uint8 ``(size, size)`` image and each line's centre polyline (x, y pixels; pixel centres at integers).
    """
    rng = np.random.default_rng(seed)
    centres = []
    while len(centres) < curves:  # lines wholly inside the picture, 8 px from its edge
        x0, y0 = rng.uniform(40, size - 40, 2)
        amplitude, frequency, phase, angle = rng.uniform(10, 40), rng.uniform(0.01, 0.05), rng.uniform(0, 6), rng.uniform(0, np.pi)
        t = np.linspace(0, rng.uniform(80, 160), 400)
        wave = amplitude * np.sin(frequency * t + phase)
        line = np.column_stack([x0 + t * np.cos(angle) - wave * np.sin(angle), y0 + t * np.sin(angle) + wave * np.cos(angle)])
        if line.min() >= 8 and line.max() <= size - 9:
            centres.append(line)
    cx, cy, r = rng.uniform(80, size - 80), rng.uniform(80, size - 80), rng.uniform(20, 50)
    a = np.linspace(0, 2 * np.pi, 400)
    centres.append(np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)]))
    if opencv:
        image = np.full((size, size), 255, np.uint8)
        cv2.polylines(image, [np.rint(c).astype(np.int32) for c in centres], False, 0, int(round(width)), cv2.LINE_AA)
        return image, centres
    return render_lines(centres, size, width), centres


def render_lines(centres: list[np.ndarray], size: int, width: float) -> np.ndarray:
    """A white ``(size, size)`` uint8 picture of the polylines ``centres`` as dark lines ``width`` pixels wide, anti-aliased."""
    s = SUPERSAMPLE
    canvas = np.full((size * s, size * s), 255, np.uint8)
    for c in centres:  # supersampled pixel (i, j) has its centre at ((i + 0.5) / s - 0.5) full pixels
        cv2.polylines(canvas, [np.rint((c + 0.5) * s - 0.5).astype(np.int32)], False, 0, 1, cv2.LINE_8)
    distance = cv2.distanceTransform((canvas > 0).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    band = np.where(distance <= width * s / 2, 0, 255).astype(np.uint8)
    return cv2.resize(band, (size, size), interpolation=cv2.INTER_AREA)


def centre_length(centres: list[np.ndarray]) -> float:
    """Total length of the centre polylines inside the picture."""
    return float(sum(np.linalg.norm(np.diff(c, axis=0), axis=1).sum() for c in centres))
