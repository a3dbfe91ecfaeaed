"""One call from a grayscale image to its binary line image: edges (FDoG or XDoG) plus optional shading."""

from __future__ import annotations

import enum

import numpy as np

from robocodraw.contours.centre import CentreLineConfig, with_centre_lines
from robocodraw.contours.fdog import FDoGConfig, fdog
from robocodraw.contours.shading import HatchConfig, hatch_shading
from robocodraw.contours.xdog import XDoGConfig, xdog


class EdgeMethod(enum.Enum):
    """Which line filter draws the contours."""

    FDOG = "fdog"
    XDOG = "xdog"


def line_image(
    gray: np.ndarray,
    edges: EdgeMethod = EdgeMethod.FDOG,
    shading: bool = False,
    fdog_config: FDoGConfig = FDoGConfig(),
    xdog_config: XDoGConfig = XDoGConfig(),
    hatch_config: HatchConfig = HatchConfig(),
    centre_config: CentreLineConfig = CentreLineConfig(),
    flow=None,
) -> np.ndarray:
    """Binary line image of a grayscale picture.

    Parameters
    ----------
    gray : ndarray, shape (H, W)
        uint8 (0–255) or float (0–1) image.
    edges : EdgeMethod
        FDoG (flow-based, smooth coherent lines) or XDoG (fast, isotropic).
    shading : bool
        Also fill dark regions with hatch lines.
    fdog_config, xdog_config, hatch_config
        Parameters of each part.
    centre_config : CentreLineConfig
        Thin dark features (a brow, a closed mouth, a pen line) become one line along their
        centre instead of an outline on each side (``max_width=0`` turns this off).
    flow : TangentField, optional
        The image's edge tangent flow for FDoG, when the caller has it.

    Returns
    -------
    ndarray of bool, shape (H, W)
        True on line pixels.
    """
    lines = fdog(gray, fdog_config, flow) if EdgeMethod(edges) is EdgeMethod.FDOG else xdog(gray, xdog_config)
    lines = with_centre_lines(lines, gray, centre_config)
    if shading:
        lines = lines | hatch_shading(gray, hatch_config)
    return lines
