"""The inference runtime of the shipped face-structure models: ONNX Runtime, one thread.

The models are MediaPipe's face detector, face mesh and selfie segmentation (Apache-2.0),
converted once from TFLite to ONNX (``benchmarks/convert_face_models.py``) and shipped in
``robocodraw/data/models/face`` with their licence.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from robocodraw.errors import RobocodrawError

MODEL_DIR = Path(__file__).resolve().parent.parent / "data" / "models" / "face"


@lru_cache(maxsize=None)
def session(name: str):
    """The ONNX Runtime session of a shipped model file (``name`` without ``.onnx``), made once.

    Raises
    ------
    RobocodrawError
        If ONNX Runtime or the model file is missing.
    """
    try:
        import onnxruntime
    except ImportError:
        raise RobocodrawError("onnxruntime is missing; pip install onnxruntime") from None
    path = MODEL_DIR / f"{name}.onnx"
    if not path.is_file():
        raise RobocodrawError(f"the face model {path.name} is missing from {MODEL_DIR}; reinstall robocodraw")
    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    options.log_severity_level = 3
    return onnxruntime.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])


def run(name: str, image: np.ndarray) -> list[np.ndarray]:
    """Run a model on one float32 image ``(H, W, 3)``; returns its outputs in the model's order."""
    model = session(name)
    feed = {model.get_inputs()[0].name: np.ascontiguousarray(image[None], np.float32)}
    return model.run(None, feed)
