"""Contours: line images from grayscale pictures (FDoG along an Edge Tangent Flow, XDoG, hatch shading)."""

from robocodraw.contours.centre import CentreLineConfig, thin_dark_features, with_centre_lines
from robocodraw.contours.etf import ETFConfig, TangentField, edge_tangent_flow
from robocodraw.contours.fdog import FDoGConfig, fdog, fdog_response
from robocodraw.contours.lines import EdgeMethod, line_image
from robocodraw.contours.shading import HatchConfig, dark_regions, hatch_shading
from robocodraw.contours.xdog import XDoGConfig, xdog

__all__ = [
    "CentreLineConfig",
    "ETFConfig",
    "EdgeMethod",
    "FDoGConfig",
    "HatchConfig",
    "TangentField",
    "XDoGConfig",
    "dark_regions",
    "edge_tangent_flow",
    "fdog",
    "fdog_response",
    "hatch_shading",
    "line_image",
    "thin_dark_features",
    "with_centre_lines",
    "xdog",
]
