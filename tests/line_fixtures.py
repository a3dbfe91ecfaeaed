"""Synthetic line images drawn from known polylines, for the stroke tests."""

from __future__ import annotations

import numpy as np

SIZE = 256


def sample(points, step: float = 0.1) -> np.ndarray:
    """Points every ``step`` px along a polyline."""
    pts = np.asarray(points, dtype=np.float64)
    out = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        out.append(a + (np.arange(1, n + 1)[:, None] / n) * (b - a))
    return np.vstack(out)


def draw(polylines, width: float, size: int = SIZE) -> np.ndarray:
    """Binary image (True = ink) of the pixels whose centre is within ``width / 2`` of a polyline."""
    from scipy.spatial import cKDTree

    ys, xs = np.mgrid[0:size, 0:size]
    centres = np.column_stack([xs.ravel(), ys.ravel()]).astype(np.float64)
    tree = cKDTree(np.vstack([sample(p) for p in polylines]))
    dist, _ = tree.query(centres, distance_upper_bound=width)
    return (dist < width / 2.0).reshape(size, size)


def circle(cx: float, cy: float, r: float, n: int = 400) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, n)
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])


def spiral(cx: float, cy: float, r0: float, r1: float, turns: float, n: int = 1200) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi * turns, n)
    r = np.linspace(r0, r1, n)
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])


def text_strokes() -> list[np.ndarray]:
    """Hand-made letter shapes 'A', 'e'-like loop with a tail, 'S' curve, 'o', 'k'."""
    t = np.linspace(0, 1, 100)
    letters = [
        np.array([[20, 200], [45, 80], [70, 200]]),  # A
        np.array([[32, 150], [58, 150]]),  # A's bar
        np.column_stack([120 + 22 * np.sin(2 * np.pi * t * 1.0 + 0.4), 140 - 50 * (t - 0.5) * 2 * 0.9]),  # S-ish
        circle(180, 170, 22),  # o
        np.array([[220, 80], [220, 200]]),  # k stem
        np.array([[246, 120], [221, 160], [248, 200]]),  # k arms
    ]
    return letters


SHAPES = {
    "line": [np.array([[20.0, 30.0], [230.0, 200.0]])],
    "horizontal": [np.array([[20.0, 128.0], [230.0, 128.0]])],
    "curve": [np.column_stack([20 + 210 * np.linspace(0, 1, 300), 128 + 60 * np.sin(3 * np.pi * np.linspace(0, 1, 300))])],
    "T": [np.array([[30.0, 60.0], [220.0, 60.0]]), np.array([[125.0, 60.0], [125.0, 220.0]])],
    "X": [np.array([[30.0, 30.0], [220.0, 220.0]]), np.array([[30.0, 220.0], [220.0, 30.0]])],
    "circle": [circle(128, 128, 80)],
    "small_circle": [circle(128, 128, 12)],
    "spiral": [spiral(128, 128, 12, 110, 3.0)],
    "text": text_strokes(),
}
