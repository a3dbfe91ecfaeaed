"""Face detection: MediaPipe's short-range BlazeFace detector (a 128² SSD with 896 anchors).

The photo is letterboxed onto a square, scaled to 128², and each anchor's box and six
keypoints (eyes, nose tip, mouth centre, ears) are decoded; overlapping boxes are merged by
weighted non-maximum suppression, as MediaPipe's graph does.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from robocodraw.face.runtime import run

INPUT_SIZE = 128
#: Anchor layers as (stride, anchors per cell) of the short-range model.
ANCHOR_LAYERS = ((8, 2), (16, 6))


@dataclass(frozen=True)
class FaceDetection:
    """One detected face, in source pixels.

    Attributes
    ----------
    box : ndarray of float, shape (4,)
        ``x0, y0, x1, y1``.
    keypoints : ndarray of float, shape (6, 2)
        The eye seen on the image's left, the other eye, nose tip, mouth centre, the ear on the
        image's left, the other ear.
    score : float
        Detector confidence in [0, 1].
    """

    box: np.ndarray
    keypoints: np.ndarray
    score: float

    @property
    def area(self) -> float:
        """Box area in square pixels."""
        return float((self.box[2] - self.box[0]) * (self.box[3] - self.box[1]))


@lru_cache(maxsize=1)
def anchors() -> np.ndarray:
    """Anchor centres ``(896, 2)`` as fractions of the input (every anchor is 1 × 1)."""
    rows = []
    for stride, per_cell in ANCHOR_LAYERS:
        cells = INPUT_SIZE // stride
        y, x = np.mgrid[0:cells, 0:cells]
        centres = np.stack([(x.ravel() + 0.5) / cells, (y.ravel() + 0.5) / cells], axis=1)
        rows.append(np.repeat(centres, per_cell, axis=0))
    return np.concatenate(rows)


def _iou(box: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    x0 = np.maximum(box[0], boxes[:, 0])
    y0 = np.maximum(box[1], boxes[:, 1])
    x1 = np.minimum(box[2], boxes[:, 2])
    y1 = np.minimum(box[3], boxes[:, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    area = lambda b: (b[..., 2] - b[..., 0]) * (b[..., 3] - b[..., 1])  # noqa: E731
    return inter / np.maximum(area(box) + area(boxes) - inter, 1e-12)


def detect_faces(rgb: np.ndarray, min_score: float = 0.5, overlap: float = 0.3) -> list[FaceDetection]:
    """Every face the detector finds in an RGB photo, most confident first.

    Parameters
    ----------
    rgb : ndarray of uint8, shape (H, W, 3)
    min_score : float
        Smallest confidence kept.
    overlap : float
        Boxes overlapping a kept one by more than this (intersection over union) are merged into it.

    Returns
    -------
    list of FaceDetection
    """
    height, width = rgb.shape[:2]
    side = max(height, width)
    scale = INPUT_SIZE / side
    inner = (max(1, round(width * scale)), max(1, round(height * scale)))
    factor = int(1 / scale)
    if factor >= 2:  # an integer shrink first: OpenCV's area averaging is twice as fast in two steps
        rgb = cv2.resize(rgb, (max(1, width // factor), max(1, height // factor)), interpolation=cv2.INTER_AREA)
    small = cv2.resize(rgb, inner, interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
    pad_y, pad_x = INPUT_SIZE - inner[1], INPUT_SIZE - inner[0]
    small = cv2.copyMakeBorder(small, pad_y // 2, pad_y - pad_y // 2, pad_x // 2, pad_x - pad_x // 2, cv2.BORDER_CONSTANT, value=0)
    top, left = pad_y // 2 / scale, pad_x // 2 / scale  # the padding, in source pixels
    regressors, scores = run("face_detection_short_range", small.astype(np.float32) / 127.5 - 1.0)
    raw = regressors[0] / INPUT_SIZE
    score = 1.0 / (1.0 + np.exp(-np.clip(scores[0, :, 0].astype(np.float64), -100, 100)))
    centres = anchors()
    boxes = np.concatenate([centres + raw[:, 0:2] - raw[:, 2:4] / 2, centres + raw[:, 0:2] + raw[:, 2:4] / 2], axis=1)
    points = raw[:, 4:16].reshape(-1, 6, 2) + centres[:, None, :]
    order = np.argsort(-score)
    order = order[score[order] >= min_score]
    found: list[FaceDetection] = []
    while len(order):
        ious = _iou(boxes[order[0]], boxes[order])
        group = order[ious > overlap]
        weights = score[group][:, None]
        box = (boxes[group] * weights).sum(0) / weights.sum()
        keypoints = (points[group] * weights[:, :, None]).sum(0) / weights.sum()
        shift = np.array([left, top], np.float64)
        found.append(FaceDetection(box * side - np.tile(shift, 2), keypoints * side - shift, float(score[order[0]])))
        order = order[ious <= overlap]
    return found
