"""Judging the likeness strokes by attribute: drawn-on glasses, and the AUC of ink in a zone."""

from __future__ import annotations

import cv2
import numpy as np

from robocodraw.face import mesh as fm


def with_glasses(gray: np.ndarray, mesh, shade: int = 35) -> np.ndarray:
    """The aligned photo with a pair of thin frames drawn round the eyes and a bridge between them.

    None of the shipped face sets has a person with glasses; this is how the glasses strokes are
    tested (tests/test_likeness.py) and measured (benchmarks/likeness.py).

    Parameters
    ----------
    gray : ndarray of uint8, shape (S, S)
        The aligned photo.
    mesh : FaceMesh
        Its landmarks in the frame.
    shade : int
        Grey level of the frames.

    Returns
    -------
    ndarray of uint8, shape (S, S)
    """
    out = gray.copy()
    centres = []
    for eye in (fm.EYE_IMAGE_LEFT, fm.EYE_IMAGE_RIGHT):
        points = mesh.part(eye)
        centre, width = points.mean(axis=0), float(np.ptp(points[:, 0]))
        centres.append(centre)
        cv2.ellipse(out, (int(centre[0]), int(centre[1] + 0.1 * width)), (int(0.8 * width), int(0.5 * width)), 0, 0, 360,
                    shade, 1, cv2.LINE_AA)
    left, right = centres
    a, b = left + (right - left) * 0.32, right - (right - left) * 0.32
    cv2.line(out, (int(a[0]), int(a[1] - 2)), (int(b[0]), int(b[1] - 2)), shade, 1, cv2.LINE_AA)
    return out


def ink_in(strokes: list[np.ndarray], zone: np.ndarray) -> float:
    """Pixels of the strokes, drawn 1 px wide, inside a zone (bool mask)."""
    from robocodraw.strokes.render import stroke_mask

    return float((stroke_mask(strokes, zone.shape) & zone).sum())


def auc(labels: list[int], values: list[float]) -> float:
    """Area under the ROC curve (Mann–Whitney) of values between label 1 and label 0; ties count half; NaN without both."""
    y, v = np.asarray(labels), np.asarray(values, float)
    positive, negative = v[y == 1], v[y == 0]
    if len(positive) == 0 or len(negative) == 0:
        return float("nan")
    wins = (positive[:, None] > negative[None, :]).sum() + 0.5 * (positive[:, None] == negative[None, :]).sum()
    return float(wins / (len(positive) * len(negative)))


def auc_interval(labels: list[int], values: list[float], level: float = 0.95, draws: int = 2000,
                 seed: int = 0) -> tuple[float, float]:
    """A bootstrap interval of :func:`auc`: the photos resampled with replacement within each label.

    Parameters
    ----------
    labels, values : list
        As for :func:`auc`.
    level : float
        The interval's coverage (0.95: the 2.5th and 97.5th percentiles of the resampled AUCs).
    draws : int
        Resamples.
    seed : int

    Returns
    -------
    (low, high) : tuple of float
        NaN without both labels. With few positives the interval is wide: it says how little
        three bearded faces can show.
    """
    y, v = np.asarray(labels), np.asarray(values, float)
    positive, negative = v[y == 1], v[y == 0]
    if len(positive) == 0 or len(negative) == 0:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    samples = [auc([1] * len(positive) + [0] * len(negative),
                   list(rng.choice(positive, len(positive))) + list(rng.choice(negative, len(negative))))
               for _ in range(draws)]
    tail = 100 * (1 - level) / 2
    return float(np.percentile(samples, tail)), float(np.percentile(samples, 100 - tail))

