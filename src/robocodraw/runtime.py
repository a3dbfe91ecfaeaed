"""The one inference runtime of every shipped model (face structure and AvatarGAN): ONNX Runtime, one thread.

One thread per session: on a shared 2-core machine two threads slow down many times when
another process holds a core, and the models are small.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

from robocodraw.errors import RobocodrawError


@cache
def onnx_session(path: Path, how_to_fix: str):
    """The ONNX Runtime session of a model file, made once per process.

    Parameters
    ----------
    path : Path
        The ``.onnx`` file.
    how_to_fix : str
        The end of the error message when the file is missing or unreadable (what to do).

    Raises
    ------
    RobocodrawError
        ONNX Runtime missing, the file missing, truncated or not a model.
    """
    try:
        import onnxruntime
    except ImportError:
        raise RobocodrawError("onnxruntime is missing; pip install onnxruntime") from None
    if not path.is_file():
        raise RobocodrawError(f"{path} is missing; {how_to_fix}")
    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    options.log_severity_level = 3
    try:
        return onnxruntime.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
    except Exception as error:  # onnxruntime raises its own exception types for every unreadable file
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise RobocodrawError(f"{path} is not a readable ONNX model ({first[:120]}); {how_to_fix}") from None


def run_session(session, array: np.ndarray) -> list[np.ndarray]:
    """Run a one-input session on one float32 array (its batch axis included)."""
    return session.run(None, {session.get_inputs()[0].name: np.ascontiguousarray(array, np.float32)})
