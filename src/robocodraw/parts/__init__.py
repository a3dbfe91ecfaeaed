"""The part-aware drawing: a portrait made of facial parts, each one or two clean strokes.

The face mesh (:mod:`robocodraw.face`) says where each part is; the avatar's own lines near it
decide its shape (:func:`~robocodraw.parts.snap.snap_to_lines`); where the avatar lost a part the
mesh draws it. Everything that belongs to no part is left out.
"""

from robocodraw.parts.portrait import PartsConfig, PortraitParts, draw_parts
from robocodraw.parts.snap import snap_to_lines

__all__ = ["PartsConfig", "PortraitParts", "draw_parts", "snap_to_lines"]
