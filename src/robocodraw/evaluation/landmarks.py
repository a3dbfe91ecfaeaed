"""dlib's HOG face detector and 68-point landmark model: the judges of the drawings (evaluation only).

The drawing pipeline never uses them (it runs MediaPipe's models, :mod:`robocodraw.face`), so
they can grade what it draws. The 68-point model's training data (iBUG 300-W) excludes
commercial use: it is installed with the evaluation tools, never needed to draw.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from robocodraw.errors import RobocodrawError


def model_file(name: str) -> Path:
    """Path of a model file shipped in the ``face_recognition_models`` package (evaluation only).

    Its ``__init__`` needs ``pkg_resources`` (absent from recent setuptools), so the package is
    located without importing it.
    """
    import importlib.util

    spec = importlib.util.find_spec("face_recognition_models")
    if spec is None or spec.origin is None:
        raise RobocodrawError("the evaluation's face models are missing; pip install 'robocodraw[eval]'")
    path = Path(spec.origin).parent / "models" / name
    if not path.is_file():
        raise RobocodrawError(f"face landmark model {name} is missing from {path.parent}; reinstall 'robocodraw[eval]'")
    return path


@lru_cache(maxsize=1)
def dlib_models():
    """Dlib's HOG face detector and 68-point model (a 100 MB file), loaded once per process.

    Evaluation only: the drawing pipeline never uses them (so they can judge it), and the
    68-point model's training data excludes commercial use.
    """
    try:
        import dlib
    except ImportError:
        raise RobocodrawError("dlib (the evaluation's judge) is missing; pip install 'robocodraw[eval]'") from None
    return dlib.get_frontal_face_detector(), dlib.shape_predictor(str(model_file("shape_predictor_68_face_landmarks.dat")))


def dlib_faces(gray: np.ndarray, upsample: int = 1, threshold: float = 0.0) -> list[tuple[tuple[int, int, int, int], float]]:
    """Every face dlib's HOG detector finds with a score above ``threshold``, as ((x, y, w, h), score), best first."""
    detector, _ = dlib_models()
    rects, scores, _ = detector.run(np.ascontiguousarray(gray), upsample, threshold)
    found = [((r.left(), r.top(), r.width(), r.height()), float(s)) for r, s in zip(rects, scores)]
    return sorted(found, key=lambda f: -f[1])


def dlib_68(gray: np.ndarray, box: tuple[int, int, int, int]) -> np.ndarray:
    """Dlib's 68 landmarks ``(68, 2)`` of the face in ``box`` (x, y, w, h)."""
    import dlib

    _, predictor = dlib_models()
    rect = dlib.rectangle(box[0], box[1], box[0] + box[2], box[1] + box[3])
    shape = predictor(np.ascontiguousarray(gray), rect)
    return np.array([[q.x, q.y] for q in shape.parts()], np.float64)
