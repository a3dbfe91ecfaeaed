"""The part-aware drawing: a portrait made of facial parts, each one or two clean strokes, and what makes it the person's.

The face mesh (:mod:`robocodraw.face`) says where each part is; the nearby lines of the photo (or
of an avatar) decide its shape (:func:`~robocodraw.parts.snap.snap_to_lines`). The photo's own
lines, sorted by zone (:mod:`robocodraw.parts.zones`), add the hair and its flow, a beard, glasses,
clothes and expression within a drawing-time budget (:mod:`robocodraw.parts.likeness`).
"""

from robocodraw.parts.attributes import beard_score, glasses_score
from robocodraw.parts.flow import FlowConfig, flow_strokes
from robocodraw.parts.likeness import Likeness, LikenessConfig, likeness_strokes
from robocodraw.parts.portrait import PartsConfig, PortraitParts, draw_parts
from robocodraw.parts.snap import snap_to_lines
from robocodraw.parts.zones import FaceZones, face_zones

#: The part settings of the likeness drawing: brows as dark or light as the person's, no lid
#: creases (the photo's lines draw the lids where they are strong; the time goes to the hair, a
#: beard, glasses and clothes).
LIKENESS_PARTS = PartsConfig(creases=False, brow_tone=True)

__all__ = ["LIKENESS_PARTS", "FaceZones", "FlowConfig", "Likeness", "LikenessConfig", "PartsConfig", "PortraitParts",
           "beard_score", "draw_parts", "face_zones", "flow_strokes", "glasses_score", "likeness_strokes", "snap_to_lines"]
