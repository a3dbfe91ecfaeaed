"""Feature curves of a face photo, the ground truth of the portrait evaluation: the jaw below the
eyes, each eye, each brow, the lower nose, the line where the lips meet and the hair silhouette.

They come from the hand-placed 189-point WebMorph templates (``.tem`` files beside the London and
Canada photos) or, for any other photo, from dlib's 68-point model (evaluation only: its training
data excludes commercial use; no hair curve then).
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.evaluation.landmarks import dlib_68, dlib_faces
from robocodraw.strokes.extract import resample_polyline

#: The features, in the order of the tables.
FEATURES = ("jaw", "eye_left", "eye_right", "brow_left", "brow_right", "nose", "mouth", "hair")


def read_tem(path: str | os.PathLike) -> np.ndarray:
    """Points (N, 2) of a WebMorph/Psychomorph template file (first line: N; then ``x y`` lines)."""
    try:
        rows = Path(path).read_text().split("\n")
        count = int(rows[0])
        points = np.array([[float(v) for v in row.split()[:2]] for row in rows[1 : count + 1]], np.float64)
    except (OSError, ValueError, IndexError):
        raise RobocodrawError(f"{path}: not a readable landmark template (.tem)") from None
    if points.shape != (count, 2) or not np.isfinite(points).all():
        raise RobocodrawError(f"{path}: malformed landmark template")
    return points


def _midline(first: np.ndarray, second: np.ndarray, n: int = 24) -> np.ndarray:
    """The curve halfway between two curves with the same end points (brows, lips)."""
    a = resample_polyline(first)
    b = resample_polyline(second)
    ia = np.linspace(0, len(a) - 1, n).round().astype(int)
    ib = np.linspace(0, len(b) - 1, n).round().astype(int)
    return 0.5 * (a[ia] + b[ib])


def _left_right(first: np.ndarray, second: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return (first, second) if first[:, 0].mean() <= second[:, 0].mean() else (second, first)


def _below(curve: np.ndarray, y: float) -> np.ndarray:
    return curve[curve[:, 1] > y]


def tem_feature_curves(points: np.ndarray) -> dict[str, np.ndarray]:
    """Feature curves (source pixels) from the 189-point Face Research Lab template.

    Parameters
    ----------
    points : ndarray, shape (189, 2)
        From :func:`read_tem`.

    Returns
    -------
    dict
        Feature name (:data:`FEATURES`) -> polyline (N, 2).
    """
    if len(points) != 189:
        raise RobocodrawError(f"expected the 189-point template, got {len(points)} points")
    p = points
    eyes_y = float(p[[0, 1], 1].mean())
    eye_a, eye_b = p[[*range(2, 10), 2]], p[[*range(10, 18), 10]]
    brow_a = _midline(p[71:77], p[[71, 83, 84, 76]])
    brow_b = _midline(p[77:83], p[[77, 85, 86, 82]])
    eye_left, eye_right = _left_right(eye_a, eye_b)
    brow_left, brow_right = _left_right(brow_a, brow_b)
    nose = np.concatenate([p[[61, 62, 63, 64, 65, 179, 180, 55]], p[[55, 181, 182, 70, 69, 68, 67, 66]]])
    mouth = _midline(p[[87, 94, 95, 96, 97, 98, 93]], p[[87, 99, 100, 101, 102, 103, 93]])
    jaw = _below(resample_polyline(p[[111, 125, *range(126, 133), 133, 114]]), eyes_y)
    hair = p[145:158]
    hair = hair[hair[:, 1] < eyes_y]
    return {
        "jaw": jaw,
        "eye_left": eye_left,
        "eye_right": eye_right,
        "brow_left": brow_left,
        "brow_right": brow_right,
        "nose": nose,
        "mouth": mouth,
        "hair": hair,
    }


def ibug68_feature_curves(points: np.ndarray) -> dict[str, np.ndarray]:
    """Feature curves from the 68 iBUG points (dlib's model; no hair silhouette)."""
    p = points
    eyes_y = float(np.concatenate([p[36:42], p[42:48]])[:, 1].mean())
    eye_left, eye_right = _left_right(p[[*range(36, 42), 36]], p[[*range(42, 48), 42]])
    brow_left, brow_right = _left_right(p[17:22], p[22:27])
    mouth = _midline(p[[60, 61, 62, 63, 64]], p[[60, 67, 66, 65, 64]])
    return {
        "jaw": _below(resample_polyline(p[0:17]), eyes_y),
        "eye_left": eye_left,
        "eye_right": eye_right,
        "brow_left": brow_left,
        "brow_right": brow_right,
        "nose": p[31:36],
        "mouth": mouth,
    }


def detect_feature_curves(gray: np.ndarray) -> dict[str, np.ndarray]:
    """Feature curves of the largest face in a photo, by dlib's detector and 68-point model (evaluation only).

    Raises
    ------
    RobocodrawError
        No face found.
    """
    faces = dlib_faces(gray, 1) or dlib_faces(cv2.equalizeHist(gray), 1)
    if not faces:
        raise RobocodrawError("dlib finds no face in the photo")
    box = max(faces, key=lambda f: f[0][2] * f[0][3])[0]
    return ibug68_feature_curves(dlib_68(gray, box))


def photo_feature_curves(path: Path, gray: np.ndarray) -> tuple[dict[str, np.ndarray], str]:
    """Curves from the ``.tem`` beside a photo when there is one, else from dlib's 68 points."""
    tem = path.with_suffix(".tem")
    if tem.exists():
        points = read_tem(tem)
        if len(points) == 189:
            return tem_feature_curves(points), "template"
    return detect_feature_curves(gray), "dlib-68"
