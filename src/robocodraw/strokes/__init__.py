"""Strokes: ordered, simplified pixel polylines traced from a binary line image."""

from robocodraw.strokes.clean import clean_lines
from robocodraw.strokes.extract import (
    StrokeConfig,
    extract_strokes,
    polyline_length,
    resample_polyline,
    simplify,
    smooth_polyline,
    strokes_from_clean,
    thin,
)
from robocodraw.strokes.graph import Branch, SkeletonGraph, merge_close_junctions, skeleton_graph
from robocodraw.strokes.metrics import Coverage, coverage, sample_polyline
from robocodraw.strokes.prune import ShortStrokeConfig, local_contrast, prune_short_strokes
from robocodraw.strokes.render import draw_strokes, drawing_to_svg, render_preview, stroke_colours

__all__ = [
    "Branch",
    "Coverage",
    "ShortStrokeConfig",
    "SkeletonGraph",
    "StrokeConfig",
    "clean_lines",
    "coverage",
    "draw_strokes",
    "drawing_to_svg",
    "extract_strokes",
    "local_contrast",
    "merge_close_junctions",
    "polyline_length",
    "prune_short_strokes",
    "resample_polyline",
    "render_preview",
    "sample_polyline",
    "simplify",
    "skeleton_graph",
    "smooth_polyline",
    "stroke_colours",
    "strokes_from_clean",
    "thin",
]
