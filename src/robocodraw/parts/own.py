"""The person's own brows, nose and mouth: the photo's lines in place of the template's curves.

:func:`~robocodraw.parts.draw_parts` draws every part from the face mesh, the same clean curves
on everyone. The photo's own lines (FDoG of the aligned photo) round the brows, the nose and the
lips carry what makes them the person's: a brow's thickness and arch, a nose's length and nostrils,
the lips' line. Here they take the template's place, part by part, where the photo has enough of
them; the template's eyes and pupils stay (the photo's lines round a 25 px eye are a tangle), and
the photo's other lines round the eyes (a lower lid, a fold) join them.

Measured by blind matching (the cross sheets of ``benchmarks/likeness.py``: each person's neutral
photo drawn, matched to their smiling photo): 52 of 60 with the photo's features against 44 of 60
with the template's, over three rounds of judges (docs/portraits.md).
"""

from __future__ import annotations

import cv2
import numpy as np

from robocodraw.face import mesh as fm
from robocodraw.face.mesh import FaceMesh
from robocodraw.parts.portrait import PortraitParts
from robocodraw.parts.zones import fill_polygons, grow_mask, pixels
from robocodraw.strokes.extract import polyline_length, resample_polyline, simplify
from robocodraw.strokes.geometry import longest_true_run
from robocodraw.strokes.render import stroke_mask

#: The template's parts that the photo's lines may replace.
OWN_PARTS = ("brow", "nose", "mouth")
#: A part's zone reaches this share of the eye distance beyond its mesh outline (about 7 px at the
#: default alignment: a brow's hairs, the nose's shadowed sides, the lips' corners).
ZONE_REACH = 0.11
#: A photo line joins a part when at least this share of it lies in the features' zones.
INSIDE_SHARE = 0.7
#: ... and at least this share of it lies farther than :data:`EYE_CLEARANCE` pixels from the
#: template's eyes and pupils (which stay): the eye's own outline is not drawn twice.
CLEAR_SHARE, EYE_CLEARANCE = 0.6, 2.5
#: Shortest photo line taken (pixels): shorter ones are the FDoG's specks.
MIN_LENGTH = 5.0
#: Douglas–Peucker tolerance (pixels) of a photo line cut to its part's zone.
SIMPLIFY = 0.35
#: Most photo lines kept per part, the longest first (each costs a pen lift, about 0.4 s of arm
#: time, that the hair's strokes would otherwise get): one per brow, the nose's side and wings,
#: the lips' line and edges, a lower lid or fold round each eye.
MOST = {"eye": 2, "brow": 2, "nose": 3, "mouth": 3}
#: A photo line with more than this share of it in ``avoid`` (the frames of glasses) is not a feature's.
AVOID_SHARE = 0.3
#: A part is drawn from the photo only where the photo's lines in its zone are at least this share
#: of the template curves' length; else (a soft or low-contrast photo) the template stays.
MIN_SHARE = 0.25


def _inside(samples: np.ndarray, keep: np.ndarray) -> np.ndarray | None:
    """The longest run of a polyline's kept points (1 px apart), simplified; None if none is kept."""
    run = longest_true_run(keep)
    return simplify(samples[run[0] : run[1]], SIMPLIFY) if run is not None and run[1] - run[0] >= 2 else None


def part_zones(mesh: FaceMesh, shape: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Each feature's zone in the aligned frame: ``eye``, ``brow``, ``nose``, ``mouth`` (masks of ``shape``).

    Each is its mesh outline grown by :data:`ZONE_REACH` of the eye distance.
    """
    xy = mesh.points[:, :2]
    eye_distance = float(np.linalg.norm(xy[fm.OUTER_EYE_CORNERS[0]] - xy[fm.OUTER_EYE_CORNERS[1]]))
    reach = max(2, int(round(ZONE_REACH * eye_distance)))
    nose = fm.NOSE_BASE + fm.NOSE_SIDE_IMAGE_RIGHT[::-1] + fm.NOSE_SIDE_IMAGE_LEFT
    outlines = {"eye": (fm.EYE_IMAGE_LEFT, fm.EYE_IMAGE_RIGHT), "brow": (fm.BROW_IMAGE_LEFT, fm.BROW_IMAGE_RIGHT),
                "nose": (nose,), "mouth": (fm.LIPS_OUTER,)}
    return {part: grow_mask(fill_polygons(shape[:2], *(mesh.part(o) for o in parts)), reach) for part, parts in outlines.items()}


def own_features(parts: PortraitParts, photo_strokes: list[np.ndarray], mesh: FaceMesh,
                 avoid: np.ndarray | None = None, replace: tuple[str, ...] = OWN_PARTS) -> PortraitParts:
    """The part-aware drawing with the photo's own lines in place of the template's brows, nose and mouth.

    Parameters
    ----------
    parts : PortraitParts
        The part-aware drawing (:func:`~robocodraw.parts.draw_parts`).
    photo_strokes : list of ndarray
        The photo's strokes (traced from its FDoG lines, as ``robocodraw sketch`` traces them), in
        the same frame.
    mesh : FaceMesh
        The face's landmarks in the frame.
    avoid : ndarray of bool, optional
        Where the photo's lines are something else's (round the eyes when glasses are worn: their
        frames are drawn as glasses, :func:`~robocodraw.parts.likeness.likeness_strokes`).
    replace : tuple of str
        The template's parts that may be replaced (some of :data:`OWN_PARTS`).

    Returns
    -------
    PortraitParts
        The same strokes, less each of the template's brows, nose and mouth that the photo's lines
        replace (:data:`MIN_SHARE`), plus those lines, each cut to its part's zone (named by their
        part; the photo's lines round the eyes as ``eye``). The template's other parts keep their order, the photo's lines follow.
    """
    shape = (parts.drawing.height, parts.drawing.width)
    zones = part_zones(mesh, shape)
    anywhere = np.logical_or.reduce(list(zones.values()))
    eyes = [s for s, p in zip(parts.drawing.strokes, parts.parts) if p in ("eye", "pupil")]
    clearance = cv2.distanceTransform((~stroke_mask(eyes, shape)).astype(np.uint8), cv2.DIST_L2, 3)
    names = list(zones)
    found: dict[str, list[np.ndarray]] = {name: [] for name in names}
    for stroke in photo_strokes:
        samples = resample_polyline(np.asarray(stroke, np.float64), 1.0)
        if polyline_length(samples) < MIN_LENGTH:
            continue
        at = pixels(samples, shape)
        if anywhere[at].mean() < INSIDE_SHARE or (clearance[at] > EYE_CLEARANCE).mean() < CLEAR_SHARE:
            continue
        if avoid is not None and avoid[at].mean() > AVOID_SHARE:
            continue
        part = names[int(np.argmax([zones[name][at].mean() for name in names]))]
        inside = _inside(samples, zones[part][at])  # a brow's line stops where the brow does
        if inside is not None and polyline_length(inside) >= MIN_LENGTH:
            found[part].append(inside)
    found = {part: sorted(lines, key=polyline_length, reverse=True)[: MOST[part]] for part, lines in found.items()}
    replaced = set()
    for part in replace:
        template = sum(polyline_length(s) for s, p in zip(parts.drawing.strokes, parts.parts) if p == part)
        if sum(polyline_length(s) for s in found[part]) >= MIN_SHARE * template:
            replaced.add(part)
    out = PortraitParts(type(parts.drawing)(parts.drawing.width, parts.drawing.height))
    kept = [(s, layer, p) for s, layer, p in zip(parts.drawing.strokes, parts.drawing.layers, parts.parts) if p not in replaced]
    added = [(s, 1, part) for part in ("eye", *sorted(replaced)) for s in found[part]]
    for stroke, layer, part in kept + added:
        out.drawing.strokes.append(stroke)
        out.drawing.layers.append(layer)
        out.parts.append(part)
    return out
