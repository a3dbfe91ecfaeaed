"""Does a drawing read as a face, and as the person? Asked of dlib's models, given only the rendered strokes.

Each drawing is rendered alone, 2 px black lines on white at 512², and dlib's HOG detector and
68-point model (:mod:`robocodraw.evaluation.landmarks`, which the drawing pipeline never uses)
look for a face in it:

- **located**: the detector finds a face there and the landmark model, run in that box, puts
  its 68 points within :data:`LOCATED_NME` (mean error over the inter-ocular distance) of the
  68 points the same model finds on the aligned photo;
- **confidence**: the detector's score for that face (its SVM margin; below 0 it would not
  report it, :data:`NO_FACE_SCORE` when it sees nothing even at a lowered threshold);
- **identity**: the drawing's 68 points, similarity-aligned (Procrustes), are nearer to its own
  person's photo landmarks than to any other held-out person's.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from robocodraw.drawing import Drawing
from robocodraw.evaluation.landmarks import dlib_68, dlib_faces

#: Side of the rendered drawing, pixels (the 256² frame scaled twice).
RENDER_SIZE = 512
#: Line width of the render, pixels.
RENDER_WIDTH = 2
#: Largest mean landmark error, over the inter-ocular distance, of a located face.
LOCATED_NME = 0.1
#: The detector's score reported when it finds no face even at a threshold lowered by 1.
NO_FACE_SCORE = -1.0


@dataclass(frozen=True)
class Readability:
    """What dlib's models see in one rendered drawing.

    Attributes
    ----------
    detected : bool
        The detector reports a face (score above 0) over the photo's face.
    located : bool
        ... and its 68 landmarks lie within :data:`LOCATED_NME` of the photo's.
    score : float
        The detector's score for the face over the photo's face (:data:`NO_FACE_SCORE` if none).
    nme : float
        Mean landmark error over the inter-ocular distance (in the detected box, or in the
        photo's box when nothing was detected).
    landmarks : ndarray, shape (68, 2)
        The drawing's 68 points (render pixels).
    """

    detected: bool
    located: bool
    score: float
    nme: float
    landmarks: np.ndarray


def render_drawing(drawing: Drawing, size: int = RENDER_SIZE, width: int = RENDER_WIDTH) -> np.ndarray:
    """The strokes alone, black on white, ``size`` pixels square (uint8 gray)."""
    canvas = np.full((size, size), 255, np.uint8)
    scale = size / max(drawing.width, drawing.height)
    for stroke in drawing.strokes:
        points = np.round(np.asarray(stroke) * scale * 16).astype(np.int32)
        cv2.polylines(canvas, [points], False, 0, width, cv2.LINE_AA, shift=4)
    return canvas


def _iou(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> float:
    x0, y0 = max(a[0], b[0]), max(a[1], b[1])
    x1, y1 = min(a[0] + a[2], b[0] + b[2]), min(a[1] + a[3], b[1] + b[3])
    inter = max(0, x1 - x0) * max(0, y1 - y0)
    return inter / max(1, a[2] * a[3] + b[2] * b[3] - inter)


def photo_reference(photo_frame: np.ndarray) -> tuple[tuple[int, int, int, int], np.ndarray] | None:
    """Dlib's face box and 68 points on the aligned photo, at render scale (None: dlib sees no face)."""
    big = cv2.resize(photo_frame, (RENDER_SIZE, RENDER_SIZE), interpolation=cv2.INTER_LINEAR)
    faces = dlib_faces(big, 1)
    if not faces:
        return None
    box = max(faces, key=lambda f: f[0][2] * f[0][3])[0]
    return box, dlib_68(big, box)


def nme(points: np.ndarray, reference: np.ndarray) -> float:
    """Mean point distance over the reference's inter-ocular (outer eye corner) distance."""
    return float(np.linalg.norm(points - reference, axis=1).mean() / np.linalg.norm(reference[36] - reference[45]))


def readability(drawing: Drawing, reference: tuple[tuple[int, int, int, int], np.ndarray]) -> Readability:
    """Ask dlib's detector and landmark model where the face is in a rendered drawing.

    Parameters
    ----------
    drawing : Drawing
        In the 256² aligned frame.
    reference : (box, landmarks)
        :func:`photo_reference` of the aligned photo the drawing was made from.
    """
    box, points = reference
    render = render_drawing(drawing)
    found = [(b, s) for b, s in dlib_faces(render, 1, threshold=NO_FACE_SCORE) if _iou(b, box) > 0.3]
    best = max(found, key=lambda f: f[1]) if found else None
    score = best[1] if best is not None else NO_FACE_SCORE
    detected = best is not None and best[1] > 0
    marks = dlib_68(render, best[0] if detected else box)
    error = nme(marks, points)
    return Readability(detected, bool(detected and error <= LOCATED_NME), float(score), error, marks)


def procrustes_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Distance between two point sets after the best similarity transform (each scaled to unit size)."""
    a = a - a.mean(axis=0)
    b = b - b.mean(axis=0)
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    singular = np.linalg.svd(b.T @ a, compute_uv=False)  # the best rotation and scale leave 1 - (sum)^2
    return float(np.sqrt(max(0.0, 1.0 - singular.sum() ** 2)))


def identity_ranks(probes: list[np.ndarray], probe_people: list[str], gallery: dict[str, np.ndarray]) -> np.ndarray:
    """For each probe, how many other people's gallery entries lie nearer (:func:`procrustes_distance`)
    than its own person's (0: retrieved first)."""
    ranks = []
    for marks, person in zip(probes, probe_people):
        own = procrustes_distance(gallery[person], marks)
        ranks.append(sum(procrustes_distance(entry, marks) < own for name, entry in gallery.items() if name != person))
    return np.asarray(ranks, dtype=int)
