"""robocodraw: photo -> cartoon avatar -> contours -> strokes -> drawing path -> robot or plotter.

The pipeline in a few names, each over the small data types of the stages::

    import robocodraw as rcd

    photo = rcd.load_photo("photo.jpg")              # ndarray (H, W, 3) uint8
    aligned = rcd.align_face(photo)                  # AlignedFace: gray frame, 468 landmarks, silhouette
    lines, drawing, found = rcd.sketch_likeness(aligned)  # the portrait that draw makes (found: beard, glasses)
    avatar = rcd.photo_to_avatar(aligned.image)      # AvatarGAN, the shipped model
    lines, drawing = rcd.sketch(avatar)              # or the paper's: the avatar's FDoG contours traced as they are
    plan = rcd.plan(drawing)                         # Plan: order and direction of every stroke
    svg = rcd.plan_to_svg(plan)                      # str
    result = rcd.draw(photo)                         # every stage in memory (or in a run folder)

``load_photo`` is :func:`robocodraw.images.load_rgb`, ``align_face`` comes from :mod:`robocodraw.face`, ``photo_to_avatar``
from :mod:`robocodraw.style`, ``sketch`` is :func:`robocodraw.pipeline.sketch.sketch_image`,
``sketch_likeness`` is :func:`robocodraw.pipeline.sketch.sketch_likeness` (:mod:`robocodraw.parts`),
``sketch_portrait`` (the part-aware template shaped by an avatar) :func:`robocodraw.pipeline.sketch.sketch_portrait`,
``plan`` is :func:`robocodraw.planning.layers.plan_layers` (:func:`robocodraw.planning.plan_drawing` per layer) and ``draw`` is
:func:`robocodraw.pipeline.draw.draw_photo`. Heavy modules (torch, numba, OpenCV) and the package
metadata behind ``__version__`` load on first use of a name that needs them. The command line
(:mod:`robocodraw.cli`) calls these too.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from robocodraw.drawing import Drawing, Plan, plan_to_svg
from robocodraw.errors import RobocodrawError

#: Public name -> (module, name there), imported on first use.
_LAZY = {
    "load_photo": ("robocodraw.images", "load_rgb"),
    "align_face": ("robocodraw.face", "align_face"),
    "photo_to_avatar": ("robocodraw.style", "photo_to_avatar"),
    "sketch": ("robocodraw.pipeline.sketch", "sketch_image"),
    "sketch_portrait": ("robocodraw.pipeline.sketch", "sketch_portrait"),
    "sketch_likeness": ("robocodraw.pipeline.sketch", "sketch_likeness"),
    "plan": ("robocodraw.planning.layers", "plan_layers"),
    "draw": ("robocodraw.pipeline.draw", "draw_photo"),
    "DrawConfig": ("robocodraw.pipeline.draw", "DrawConfig"),
    "DrawResult": ("robocodraw.pipeline.draw", "DrawResult"),
    "PlanConfig": ("robocodraw.planning", "PlanConfig"),
    "Solver": ("robocodraw.planning", "Solver"),
}

if TYPE_CHECKING:  # the lazy names, for editors and type checkers; at run time __getattr__ imports them
    __version__: str
    from robocodraw.face import align_face
    from robocodraw.images import load_rgb as load_photo
    from robocodraw.pipeline.draw import DrawConfig, DrawResult
    from robocodraw.pipeline.draw import draw_photo as draw
    from robocodraw.pipeline.sketch import sketch_image as sketch
    from robocodraw.pipeline.sketch import sketch_likeness, sketch_portrait
    from robocodraw.planning import PlanConfig, Solver
    from robocodraw.planning.layers import plan_layers as plan
    from robocodraw.style import photo_to_avatar

__all__ = ["Drawing", "Plan", "RobocodrawError", "__version__", "plan_to_svg", *_LAZY]


def _version() -> str:
    """The installed distribution's version (``importlib.metadata`` takes about 0.1 s to import)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("robocodraw")
    except PackageNotFoundError:  # a source tree that is not installed
        return "0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        globals()[name] = _version()
        return globals()[name]
    if name in _LAZY:
        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'robocodraw' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public names (the lazy ones too), not the module's own helpers (``importlib``, ``Any``...)."""
    return sorted(set(__all__))
