"""A portrait drawn part by part: jaw, ears, eyes and pupils, brows, nose, mouth, hair, hairline, strands, neck and shoulders.

Every part starts from the face mesh's geometry (or, for the hair, neck and shoulders, from the
person's silhouette) in the aligned frame, is moved onto the avatar's own lines within a few
pixels (:func:`~robocodraw.parts.snap.snap_to_lines`), smoothed and simplified into one or two
strokes. The hairline is where the avatar's dark hair meets the forehead; a few long hair strands
come from the avatar's strokes where its hair is dark. What
lies along the frame's edge or the photo's padding is never drawn.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.face import mesh as fm
from robocodraw.face.align import AlignedFace
from robocodraw.face.mesh import FaceMesh
from robocodraw.parts.ears import Piece, ear_pieces
from robocodraw.parts.features import BROW_EDGE, DARK_BROW, LIGHT_BROW, brow_tone, pupil_spiral
from robocodraw.parts.snap import line_distance, snap_to_lines
from robocodraw.parts.zones import FaceZones, face_zones, mouth_is_open, pixels
from robocodraw.strokes.extract import polyline_length, resample_polyline, simplify, smooth_polyline
from robocodraw.strokes.geometry import true_runs


@dataclass(frozen=True)
class PartsConfig:
    """How the parts are drawn (distances in pixels of the 256² aligned frame).

    Attributes
    ----------
    feature_snap : float
        Farthest move of an eye, brow, nose or mouth curve onto the avatar's lines.
    outline_snap : float
        Farthest move of the jaw and the hair outline.
    smooth : float
        Gaussian sigma (pixels) of the final smoothing along each stroke.
    simplify : float
        Douglas–Peucker tolerance of the final strokes.
    brow_tone : bool
        Draw each brow as dark or light as the photo's: a heavy brow (much darker than the skin)
        with a line along its middle too, a light one as its upper edge only.
    pupils : bool
        Draw a filled pupil in each eye, where the photo's iris is darkest.
    pupil_size : float
        Pupil radius as a share of the eye's opening.
    creases : bool
        Draw the fold above each eye.
    temples : int
        Face-oval points drawn above the ears on each side (0: the jaw from ear to ear).
    nose_sides : int
        Sides of the nose bridge drawn: 0, 1 (the one in shadow on the photo) or 2.
    nose_tip : bool
        Draw the curve over the tip of the nose, from one nose wing to the other.
    hairline : bool
        Draw where the avatar's dark hair meets the forehead (a fringe, a hairline), where
        that lies clear of the hair outline.
    strands : int
        Longest avatar hair strokes kept inside the hair.
    min_strand : float
        Shortest strand.
    min_outline : float
        Shortest piece of the silhouette (hair, ears, neck, shoulders) that is drawn.
    border : float
        Nothing is drawn within this distance of the frame's edge or the photo's padding.
    hair_level : int
        Avatar grey level under which a pixel counts as hair (for the strands).
    """

    feature_snap: float = 1.0
    outline_snap: float = 1.5
    smooth: float = 1.2
    simplify: float = 0.35
    brow_tone: bool = False
    pupils: bool = True
    pupil_size: float = 0.4
    creases: bool = True
    temples: int = 4
    nose_sides: int = 1
    nose_tip: bool = True
    hairline: bool = True
    strands: int = 3
    min_strand: float = 24.0
    min_outline: float = 14.0
    border: float = 5.0
    hair_level: int = 110


@dataclass
class PortraitParts:
    """The part-aware drawing.

    Attributes
    ----------
    drawing : Drawing
        The strokes, part after part.
    parts : list of str
        The part of each stroke (``jaw``, ``eye``, ``pupil``, ``brow``, ``nose``, ``mouth``,
        ``hair``, ``hairline``, ``strand``, ``ear``, ``neck``).
    """

    drawing: Drawing
    parts: list[str] = field(default_factory=list)


def _finish(points: np.ndarray, config: PartsConfig) -> np.ndarray:
    return simplify(smooth_polyline(points, config.smooth), config.simplify)


def _mean_along(gray: np.ndarray, curve: np.ndarray) -> float:
    """Mean grey level of an image along a curve."""
    points = np.clip(np.round(resample_polyline(curve, 1.0)).astype(int), 0, np.array(gray.shape[::-1]) - 1)
    return float(gray[points[:, 1], points[:, 0]].mean())


def _runs(keep: np.ndarray) -> list[np.ndarray]:
    """Index runs of consecutive True values around a loop."""
    n = len(keep)
    if keep.all():
        return [np.arange(n)]
    start = int(np.argmin(keep))  # a False: runs never wrap past it
    order = (np.arange(n) + start) % n
    runs, current = [], []
    for i in order:
        if keep[i]:
            current.append(i)
        elif current:
            runs.append(np.array(current))
            current = []
    if current:
        runs.append(np.array(current))
    return runs


def _distance_to(curves: list[np.ndarray], shape: tuple[int, ...]) -> np.ndarray:
    """Distance (pixels) from every pixel of an image to the nearest of some curves (drawn 1 px wide)."""
    canvas = np.full(shape[:2], 255, np.uint8)
    for curve in curves:
        cv2.polylines(canvas, [np.round(np.asarray(curve) * 16).astype(np.int32)], False, 0, 1, cv2.LINE_8, shift=4)
    return cv2.distanceTransform(canvas, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)


def _near(points: np.ndarray, distance_map: np.ndarray, distance: float) -> np.ndarray:
    """Which points lie within ``distance`` of the curves of a :func:`_distance_to` map (outside the image: not near)."""
    rows, cols = pixels(points, distance_map.shape)
    inside = (points[:, 0] >= 0) & (points[:, 1] >= 0) & (points[:, 0] <= distance_map.shape[1] - 1) & (points[:, 1] <= distance_map.shape[0] - 1)
    return inside & (distance_map[rows, cols] <= distance)


def _silhouette(person: np.ndarray) -> np.ndarray | None:
    """The outline (closed, smoothed, one point per pixel) of the largest person region."""
    mask = (person > 0.5).astype(np.uint8)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return None
    outline = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(np.float64)
    if len(outline) < 20:
        return None
    closed = np.vstack([outline, outline[:1]])
    return smooth_polyline(resample_polyline(closed, 1.0), 2.0)[:-1]


def draw_parts(avatar: np.ndarray | None, lines: np.ndarray, face: AlignedFace, config: PartsConfig = PartsConfig(),
               zones: FaceZones | None = None) -> PortraitParts:
    """Draw a portrait part by part from the face structure and the nearby lines of an avatar or of the photo.

    Parameters
    ----------
    avatar : ndarray of uint8, shape (S, S), or None
        The avatar (AvatarGAN) in the aligned frame; its dark hair gives the hairline and the
        strands. None: no hairline and no strands (the photo's own lines draw the hair,
        :mod:`robocodraw.parts.likeness`).
    lines : ndarray of bool, shape (S, S)
        The cleaned contour lines the parts snap onto: the avatar's
        (:func:`~robocodraw.pipeline.sketch.line_layers`; the strands are traced from them) or the
        photo's.
    face : AlignedFace
        The aligned photo the avatar was made from: its face mesh and person silhouette in the
        frame, and where the frame shows the photo; pupils go where its iris is darkest.
    config : PartsConfig
    zones : FaceZones, optional
        The face's zones (:func:`~robocodraw.parts.zones.face_zones`), whose skin the brows' tone is
        read against (made when None and ``config.brow_tone`` asks for it).

    Returns
    -------
    PortraitParts

    Raises
    ------
    RobocodrawError
        Inputs of different sizes, or a mesh outside the frame.
    """
    mesh, person, photo, inside = face.mesh, face.person, face.image, face.inside
    size = lines.shape
    if avatar is not None and avatar.shape != size:
        raise RobocodrawError(f"the avatar ({avatar.shape}) and its lines ({size}) must share one size")
    if lines.shape != size or person.shape != size or photo.shape != size or inside.shape != size:
        raise RobocodrawError(f"the avatar, its lines, the silhouette and the photo must share one size, got {size}, "
                              f"{lines.shape}, {person.shape}, {photo.shape}, {inside.shape}")
    height, width = size
    xy = mesh.points[:, :2]
    if not np.isfinite(xy).all() or xy[:, 0].min() < -width or xy[:, 0].max() > 2 * width:
        raise RobocodrawError("the face landmarks lie outside the frame")
    distance = line_distance(lines)
    skin = (zones if zones is not None else face_zones(mesh, person)).skin if config.brow_tone else None
    skin_grey = float(np.median(photo[skin])) if skin is not None and skin.any() else 255.0
    pieces = _face_parts(mesh, photo, distance, config, skin_grey)
    jaw = pieces[0][0]
    allowed = drawable_area(inside, int(round(config.border)))
    pieces += _outline_parts(person, mesh, jaw, allowed, distance, config, photo, skin_grey)
    drawn = [stroke for stroke, part in pieces if part in ("hair", "jaw", "ear")]
    if avatar is not None:
        hairline = _hairline(avatar, person, mesh, drawn, allowed, distance, config) if config.hairline else []
        pieces += hairline
        drawn += [stroke for stroke, _ in hairline]
        pieces += _strands(avatar, lines, person, mesh, drawn, allowed, config)
    out = PortraitParts(Drawing(width, height))
    for points, part in pieces:
        stroke = points if part == "pupil" else _finish(points, config)
        if len(stroke) >= 2 and polyline_length(stroke) > 0:
            out.drawing.strokes.append(np.asarray(stroke, np.float64))
            out.drawing.layers.append(1)
            out.parts.append(part)
    return out


def _face_parts(mesh: FaceMesh, photo: np.ndarray, distance: np.ndarray, config: PartsConfig,
                skin_grey: float = 255.0) -> list[Piece]:
    """Jaw (first), eyes with creases and pupils, brows, nose, mouth: landmark curves snapped onto the avatar's lines."""
    xy = mesh.points[:, :2]
    feature = config.feature_snap

    def snapped(points: np.ndarray, part: str, radius: float = feature, closed: bool = False) -> Piece:
        return snap_to_lines(points, distance, radius, closed=closed)[0], part

    reach = int(np.clip(config.temples, 0, 7))
    pieces = [snapped(mesh.part(fm.FACE_OVAL[7 - reach : 30 + reach]), "jaw", config.outline_snap)]
    for contour, crease, (upper, lower) in ((fm.EYE_IMAGE_LEFT, fm.CREASE_IMAGE_LEFT, fm.LIDS_IMAGE_LEFT),
                                            (fm.EYE_IMAGE_RIGHT, fm.CREASE_IMAGE_RIGHT, fm.LIDS_IMAGE_RIGHT)):
        eye = mesh.part(contour)
        pieces.append(snapped(eye, "eye", closed=True))
        if config.creases:
            pieces.append(snapped(mesh.part(crease), "eye"))
        pupil = pupil_spiral(photo, eye, xy[upper], xy[lower], config.pupil_size) if config.pupils else None
        if pupil is not None:
            pieces.append((pupil, "pupil"))
    tone = brow_tone(photo, mesh, skin_grey) if config.brow_tone else None
    for brow in (fm.BROW_IMAGE_LEFT, fm.BROW_IMAGE_RIGHT):
        outline = mesh.part(brow)
        upper, lower = outline[:BROW_EDGE], outline[BROW_EDGE:][::-1]  # both from the outer end inwards
        if tone is not None and tone > LIGHT_BROW:  # a light brow: its upper edge only
            pieces.append(snapped(upper, "brow"))
            continue
        pieces.append(snapped(outline, "brow", closed=True))
        if tone is not None and tone < DARK_BROW:  # a dark, heavy brow: a line along its middle too
            pieces.append(snapped((upper + lower) / 2, "brow"))
    pieces.append(snapped(mesh.part(fm.NOSE_BASE), "nose"))
    if config.nose_tip:
        pieces.append(snapped(mesh.part(fm.NOSE_TIP_CURVE), "nose"))
    sides = sorted((mesh.part(fm.NOSE_SIDE_IMAGE_LEFT), mesh.part(fm.NOSE_SIDE_IMAGE_RIGHT)),
                   key=lambda side: _mean_along(photo, side))  # the darker (shadow) side first
    pieces += [snapped(side, "nose") for side in sides[: config.nose_sides]]
    pieces.append(snapped(mesh.part(fm.LIPS_OUTER), "mouth", closed=True))
    upper, lower = mesh.part(fm.LIPS_INNER_UPPER), mesh.part(fm.LIPS_INNER_LOWER)
    if mouth_is_open(mesh):  # the inner contour
        pieces.append(snapped(np.vstack([upper, lower[-2:0:-1]]), "mouth", closed=True))
    else:
        pieces.append(snapped((upper + lower) / 2, "mouth"))
    return pieces


def drawable_area(inside: np.ndarray, border: int) -> np.ndarray:
    """Where strokes may go: at least ``border`` pixels from the frame's edge and from the photo's padding."""
    allowed = cv2.erode(inside.astype(np.uint8), np.ones((2 * border + 1, 2 * border + 1), np.uint8)).astype(bool)
    if border > 0:
        allowed[:border] = allowed[-border:] = False
        allowed[:, :border] = allowed[:, -border:] = False
    return allowed


#: The silhouette is not drawn within this many pixels of the jaw (the jaw is).
JAW_CLEARANCE = 4.0
#: A piece of silhouette is an ear when it starts no higher than this share of the ear-to-chin
#: height above the ears, and is shorter than this many pixels (longer: hair down the side).
EAR_REACH, MAX_EAR_LENGTH = 0.6, 60.0


def _outline_parts(person: np.ndarray, mesh: FaceMesh, jaw: np.ndarray, allowed: np.ndarray, distance: np.ndarray,
                   config: PartsConfig, photo: np.ndarray, skin_grey: float) -> list[Piece]:
    """The silhouette: hair and ears above the chin, neck and shoulders below; never over the jaw or the padding.

    Where the silhouette beside the face runs round an ear (the photo's skin between it and the jaw),
    that run is drawn as an ear joined to the jaw (:func:`~robocodraw.parts.ears.ear_pieces`), not as
    hair falling to it."""
    outline = _silhouette(person)
    if outline is None:
        return []
    xy = mesh.points[:, :2]
    chin_y = float(xy[fm.CHIN, 1])
    ear_y = float(xy[list(fm.EARS), 1].mean())
    jaw_distance = _distance_to([jaw], allowed.shape)
    keep = allowed[pixels(outline, allowed.shape)] & ~_near(outline, jaw_distance, JAW_CLEARANCE)
    pieces: list[Piece] = []
    for run in _runs(keep):
        piece = outline[run]
        for below in (False, True):
            for start, stop in true_runs((piece[:, 1] > chin_y) == below):
                segment = piece[start:stop]
                length = polyline_length(segment)
                if length < config.min_outline:
                    continue
                if below:
                    pieces.append((segment, "neck"))
                    continue
                moved = snap_to_lines(segment, distance, config.outline_snap)[0]
                is_ear = segment[:, 1].min() > ear_y - EAR_REACH * (chin_y - ear_y) and length < MAX_EAR_LENGTH
                if is_ear:
                    pieces.append((moved, "ear"))
                else:
                    pieces += [p for p in ear_pieces(moved, jaw, jaw_distance, mesh, photo, skin_grey)
                               if polyline_length(p[0]) >= config.min_outline]
    return pieces


#: Mesh points at the temples: the hairline is looked for between them.
TEMPLES = fm.TEMPLES
#: Shortest hairline, as a share of the distance between the temples (shorter: a tuft, not a hairline).
HAIRLINE_SHARE = 0.3


def _hairline(avatar: np.ndarray, person: np.ndarray, mesh: FaceMesh, drawn: list[np.ndarray], allowed: np.ndarray,
              distance: np.ndarray, config: PartsConfig) -> list[Piece]:
    """Where the avatar's dark hair meets the skin below it, above the brows and between the temples,
    away from the strokes already drawn (the hair outline, the jaw)."""
    xy = mesh.points[:, :2]
    inside_person = person > 0.5
    hair = cv2.morphologyEx(((avatar < config.hair_level) & inside_person).astype(np.uint8), cv2.MORPH_OPEN,
                            np.ones((3, 3), np.uint8))
    skin = (avatar >= config.hair_level) & inside_person
    brow_top = _brow_top(mesh)
    left, right = sorted(float(xy[i, 0]) for i in TEMPLES)
    near_drawn = _distance_to(drawn, avatar.shape) if drawn else None
    contours, _ = cv2.findContours(hair, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    pieces: list[Piece] = []
    for contour in contours:
        edge = contour.reshape(-1, 2).astype(np.float64)
        rows, cols = pixels(edge + [0.0, 3.0], avatar.shape)
        keep = (skin[rows, cols] & allowed[pixels(edge, allowed.shape)] & (edge[:, 0] > left + 4) & (edge[:, 0] < right - 4)
                & (edge[:, 1] < brow_top - 4))
        if near_drawn is not None:
            keep &= ~_near(edge, near_drawn, 6.0)
        for run in _runs(keep):  # a contour is a loop
            if polyline_length(edge[run]) >= max(config.min_strand, HAIRLINE_SHARE * (right - left)):
                moved = snap_to_lines(edge[run], distance, config.outline_snap)[0]
                pieces.append((smooth_polyline(moved, 2.0), "hairline"))
    return pieces


def _strands(avatar: np.ndarray, lines: np.ndarray, person: np.ndarray, mesh: FaceMesh, drawn: list[np.ndarray],
             allowed: np.ndarray, config: PartsConfig) -> list[Piece]:
    """A few hair strands: the avatar's longest open lines beside its dark hair, away from the outline and the features."""
    from robocodraw.strokes import strokes_from_clean

    if config.strands <= 0:
        return []
    chin_y = float(mesh.points[fm.CHIN, 1])
    hair = ((avatar < config.hair_level) & (person > 0.5)).astype(np.uint8)
    hair[int(np.clip(chin_y, 0, avatar.shape[0])) :] = 0
    zone = cv2.dilate(hair, np.ones((7, 7), np.uint8)).astype(bool) & allowed
    features = np.zeros(avatar.shape, np.uint8)
    for indices in (fm.EYE_IMAGE_LEFT, fm.EYE_IMAGE_RIGHT, fm.BROW_IMAGE_LEFT, fm.BROW_IMAGE_RIGHT, fm.LIPS_OUTER):
        cv2.fillPoly(features, [np.round(mesh.part(indices)).astype(np.int32)], 1)
    zone &= ~cv2.dilate(features, np.ones((9, 9), np.uint8)).astype(bool)
    zone &= ~_face_below_brows(mesh, avatar.shape)  # dark skin is not hair
    ink = (lines & cv2.dilate(zone.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)).astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(ink, connectivity=8)
    big = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] >= config.min_strand)
    ink = np.isin(labels, big[big > 0])  # a line of fewer pixels than a strand's length is none
    if not ink.any():
        return []
    near_drawn = _distance_to(drawn, avatar.shape) if drawn else None
    candidates = []
    for stroke in strokes_from_clean(ink).strokes:
        samples = resample_polyline(stroke, 1.0)
        in_hair = zone[pixels(samples, avatar.shape)]
        if near_drawn is not None:
            in_hair &= ~_near(samples, near_drawn, 4.0)
        length = polyline_length(samples)
        open_curve = np.linalg.norm(samples[-1] - samples[0]) >= 0.35 * length  # a strand, not a curl or a loop
        if length >= config.min_strand and open_curve and in_hair.mean() >= 0.8:
            candidates.append(samples[in_hair])
    longest = sorted(candidates, key=polyline_length, reverse=True)[: config.strands]
    return [(smooth_polyline(strand, 1.5), "strand") for strand in longest]


def _brow_top(mesh: FaceMesh) -> float:
    """Image row of the highest point of either brow."""
    return float(mesh.points[list(fm.BROW_IMAGE_LEFT) + list(fm.BROW_IMAGE_RIGHT), 1].min())


def _face_below_brows(mesh: FaceMesh, shape: tuple[int, ...]) -> np.ndarray:
    """The face oval below the top of the brows (cheeks, nose, mouth, chin), as a boolean mask."""
    face = np.zeros(shape[:2], np.uint8)
    cv2.fillPoly(face, [np.round(mesh.part(fm.FACE_OVAL)).astype(np.int32)], 1)
    brow_top = _brow_top(mesh)
    face[: int(np.clip(np.floor(brow_top), 0, shape[0]))] = 0
    return face.astype(bool)
