"""Extended Difference of Gaussians (Winnemöller, Kyprianidis & Olsen 2012): a fast line filter."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from robocodraw.contours.etf import _as_unit_float
from robocodraw.errors import RobocodrawError


@dataclass(frozen=True)
class XDoGConfig:
    """Parameters of the thresholded XDoG.

    The sharpened image is ``S = (1 + p) G_σ(I) − p G_{kσ}(I)`` on intensities in [0, 1];
    a pixel is a line pixel where ``S < G_{kσ}(I) − epsilon``: darker than its blurred
    surroundings by ``epsilon``, so flat dark regions (hair) are not filled in.

    Attributes
    ----------
    sigma : float
        σ of the centre Gaussian, in pixels.
    k : float
        Ratio of the surround σ to the centre σ.
    p : float
        Sharpening strength.
    epsilon : float
        How much darker than its surroundings the sharpened image must be.
    """

    sigma: float = 0.8
    k: float = 1.6
    p: float = 20.0
    epsilon: float = 0.2

    def __post_init__(self) -> None:
        if not (self.sigma > 0 and self.k > 1 and self.p >= 0):
            raise RobocodrawError("XDoG needs sigma > 0, k > 1 and p >= 0")


def xdog(gray: np.ndarray, config: XDoGConfig = XDoGConfig()) -> np.ndarray:
    """Line drawing of a grayscale image with a thresholded XDoG.

    Parameters
    ----------
    gray : ndarray, shape (H, W)
        uint8 (0–255) or float (0–1) image.
    config : XDoGConfig
        Filter parameters.

    Returns
    -------
    ndarray of bool, shape (H, W)
        True where a line pixel is.
    """
    img = _as_unit_float(gray)
    centre = cv2.GaussianBlur(img, (0, 0), config.sigma, borderType=cv2.BORDER_REPLICATE)
    surround = cv2.GaussianBlur(img, (0, 0), config.sigma * config.k, borderType=cv2.BORDER_REPLICATE)
    sharpened = (1.0 + config.p) * centre - config.p * surround
    return sharpened < surround - config.epsilon
