"""Take the photo from a webcam, with a countdown."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from robocodraw.errors import RobocodrawError


def capture_photo(index: int = 0, countdown: int = 3, say: Callable[[str], None] = print) -> np.ndarray:
    """Grab one RGB frame from webcam ``index`` after a countdown of ``countdown`` seconds.

    Raises
    ------
    RobocodrawError
        If the camera cannot be opened or gives no frame.
    """
    import cv2

    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)  # a missing camera is our one error line, not OpenCV's warnings
    try:
        camera = cv2.VideoCapture(index)
    finally:
        cv2.utils.logging.setLogLevel(level)
    try:
        if not camera.isOpened():
            raise RobocodrawError(f"cannot open camera {index}: check that it is connected, or pass a photo file instead")
        for remaining in range(countdown, 0, -1):
            say(f"photo in {remaining} ...")
            end = time.monotonic() + 1.0
            while time.monotonic() < end:  # keep grabbing so the exposure settles and the frame is fresh
                camera.grab()
        ok, frame = camera.read()
        if not ok or frame is None:
            raise RobocodrawError(f"camera {index} gave no picture")
        return cv2.cvtColor(frame, cv2.COLOR_BGR2RGB)
    finally:
        camera.release()
