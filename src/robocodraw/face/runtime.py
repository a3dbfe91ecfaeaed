"""The shipped face-structure models, run by ONNX Runtime (:mod:`robocodraw.runtime`).

MediaPipe's face detector, face mesh and selfie segmentation (Apache-2.0), converted once from
TFLite to ONNX (``tools/convert_face_models.py``) and shipped in ``robocodraw/data/models/face``
with their licence.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from robocodraw.runtime import onnx_session, run_session

MODEL_DIR = Path(__file__).resolve().parent.parent / "data" / "models" / "face"


def session(name: str):
    """The session of a shipped model (``name`` without ``.onnx``), made once per process."""
    return onnx_session(MODEL_DIR / f"{name}.onnx", "reinstall robocodraw")


def run(name: str, image: np.ndarray) -> list[np.ndarray]:
    """Run a model on one float32 image ``(H, W, 3)``; returns its outputs in the model's order."""
    return run_session(session(name), image[None])
