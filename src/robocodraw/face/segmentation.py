"""The person's silhouette: MediaPipe's selfie segmentation (256² in, a person probability out)."""

from __future__ import annotations

import cv2
import numpy as np

from robocodraw.face.runtime import run

INPUT_SIZE = 256


def person_mask(rgb: np.ndarray) -> np.ndarray:
    """Probability that each pixel shows the person (face, hair, neck, body).

    Parameters
    ----------
    rgb : ndarray of uint8, shape (H, W, 3)

    Returns
    -------
    ndarray of float32, shape (H, W)
        Values in [0, 1].
    """
    height, width = rgb.shape[:2]
    small = cv2.resize(rgb, (INPUT_SIZE, INPUT_SIZE), interpolation=cv2.INTER_AREA if min(height, width) > INPUT_SIZE else cv2.INTER_LINEAR)
    (mask,) = run("selfie_segmentation", small.astype(np.float32) / 255.0)
    return cv2.resize(mask[0, :, :, 0], (width, height), interpolation=cv2.INTER_LINEAR).clip(0, 1)
