"""A portrait drawn part by part: jaw, ears, eyes and pupils, brows, nose, mouth, hair, strands, neck and shoulders.

Every part starts from the face mesh's geometry (or, for the hair, neck and shoulders, from the
person's silhouette) in the aligned frame, is moved onto the avatar's own lines within a few
pixels (:func:`~robocodraw.parts.snap.snap_to_lines`), smoothed and simplified into one or two
strokes. A few long hair strands come from the avatar's strokes where its hair is dark. What
lies along the frame's edge or the photo's padding is never drawn.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.face import mesh as fm
from robocodraw.face.mesh import FaceMesh
from robocodraw.parts.snap import line_distance, snap_to_lines
from robocodraw.strokes.extract import polyline_length, resample_polyline, simplify, smooth_polyline

#: The jaw: the face oval from the image-right temple round the chin to the image-left one.
JAW = fm.FACE_OVAL[7:30]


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
    pupils : bool
        Draw a filled pupil in each eye, where the photo's iris is darkest.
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

    feature_snap: float = 2.0
    outline_snap: float = 3.5
    smooth: float = 1.2
    simplify: float = 0.35
    pupils: bool = True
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
        ``hair``, ``strand``, ``ear``, ``neck``).
    from_avatar : list of float
        For each stroke, the share of it that follows the avatar's own lines (0: drawn from the
        landmarks alone, where the avatar lost the part).
    """

    drawing: Drawing
    parts: list[str] = field(default_factory=list)
    from_avatar: list[float] = field(default_factory=list)


def _finish(points: np.ndarray, config: PartsConfig) -> np.ndarray:
    return simplify(smooth_polyline(points, config.smooth), config.simplify)


def _pupil(gray: np.ndarray, eye: np.ndarray, upper: np.ndarray, lower: np.ndarray) -> np.ndarray | None:
    """A filled pupil (a spiral) where the photo is darkest inside the eye contour, or None for a closed eye."""
    mask = np.zeros(gray.shape, np.uint8)
    cv2.fillPoly(mask, [np.round(eye).astype(np.int32)], 1)
    ys, xs = np.nonzero(mask)
    opening = float(np.linalg.norm(upper - lower))
    width = float(np.ptp(eye[:, 0]))
    if len(xs) < 6 or opening < 2.0:
        return None
    values = gray[ys, xs].astype(np.float64)
    dark = values <= np.percentile(values, 30)
    weights = (255.0 - values[dark]) ** 2
    centre = np.array([np.average(xs[dark], weights=weights), np.average(ys[dark], weights=weights)])
    radius = float(np.clip(0.4 * opening, 1.5, 0.18 * width))
    turns = max(1.0, radius / 1.0)
    theta = np.linspace(0.0, 2 * np.pi * turns, max(12, int(24 * turns)))
    r = radius * (1.0 - theta / theta[-1] * (1.0 - 0.6 / radius))
    return centre + np.column_stack([r * np.cos(theta), r * np.sin(theta)])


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


def _near(points: np.ndarray, curve: np.ndarray, distance: float) -> np.ndarray:
    from scipy.spatial import cKDTree

    return cKDTree(resample_polyline(curve, 1.0)).query(points)[0] <= distance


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


def draw_parts(avatar: np.ndarray, lines: np.ndarray, avatar_strokes: Drawing, mesh: FaceMesh, person: np.ndarray,
               photo: np.ndarray, inside: np.ndarray, config: PartsConfig = PartsConfig()) -> PortraitParts:
    """Draw a portrait part by part from the avatar, its lines and the face structure.

    Parameters
    ----------
    avatar : ndarray of uint8, shape (S, S)
        The avatar (AvatarGAN) in the aligned frame.
    lines : ndarray of bool, shape (S, S)
        The avatar's contour lines (what :func:`~robocodraw.pipeline.sketch.sketch_image` returns).
    avatar_strokes : Drawing
        The avatar's traced strokes (hair strands are taken from them).
    mesh : FaceMesh
        The face mesh in the aligned frame (:attr:`~robocodraw.style.AlignedFace.mesh`).
    person : ndarray of float, shape (S, S)
        The person's silhouette probability in the frame.
    photo : ndarray of uint8, shape (S, S)
        The aligned gray photo (pupils go where its iris is darkest).
    inside : ndarray of bool, shape (S, S)
        Where the frame shows the photo (False on the padding).
    config : PartsConfig

    Returns
    -------
    PortraitParts

    Raises
    ------
    RobocodrawError
        Inputs of different sizes, or a mesh outside the frame.
    """
    size = avatar.shape
    if lines.shape != size or person.shape != size or photo.shape != size or inside.shape != size:
        raise RobocodrawError(f"the avatar, its lines, the silhouette and the photo must share one size, got {size}, "
                              f"{lines.shape}, {person.shape}, {photo.shape}, {inside.shape}")
    height, width = size
    xy = mesh.points[:, :2]
    if not np.isfinite(xy).all() or xy[:, 0].min() < -width or xy[:, 0].max() > 2 * width:
        raise RobocodrawError("the face landmarks lie outside the frame")
    distance = line_distance(lines)
    out = PortraitParts(Drawing(width, height))

    def add(points: np.ndarray, share: float, part: str, finish: bool = True) -> None:
        stroke = _finish(points, config) if finish else points
        if len(stroke) >= 2 and polyline_length(stroke) > 0:
            out.drawing.strokes.append(np.asarray(stroke, np.float64))
            out.drawing.layers.append(1)
            out.parts.append(part)
            out.from_avatar.append(round(share, 3))

    # the jaw, temple to temple round the chin
    jaw, share = snap_to_lines(mesh.part(JAW), distance, config.outline_snap)
    add(jaw, share, "jaw")
    # eyes and pupils
    for contour, upper, lower in ((fm.EYE_IMAGE_LEFT, 159, 145), (fm.EYE_IMAGE_RIGHT, 386, 374)):
        eye = mesh.part(contour)
        snapped, share = snap_to_lines(eye, distance, config.feature_snap, closed=True)
        add(snapped, share, "eye")
        pupil = _pupil(photo, eye, xy[upper], xy[lower]) if config.pupils else None
        if pupil is not None:
            add(pupil, 0.0, "pupil", finish=False)
    # brows, nose, mouth
    for indices in (fm.BROW_IMAGE_LEFT, fm.BROW_IMAGE_RIGHT):
        add(*snap_to_lines(mesh.part(indices), distance, config.feature_snap, closed=True), "brow")
    add(*snap_to_lines(mesh.part(fm.NOSE_BASE), distance, config.feature_snap), "nose")
    add(*snap_to_lines(mesh.part(fm.LIPS_OUTER), distance, config.feature_snap, closed=True), "mouth")
    upper, lower = mesh.part(fm.LIPS_INNER_UPPER), mesh.part(fm.LIPS_INNER_LOWER)
    if np.linalg.norm(upper - lower, axis=1).max() > 3.0:  # an open mouth: the inner contour
        add(*snap_to_lines(np.vstack([upper, lower[-2:0:-1]]), distance, config.feature_snap, closed=True), "mouth")
    else:
        add(*snap_to_lines((upper + lower) / 2, distance, config.feature_snap), "mouth")
    # the silhouette: hair and ears above the chin, neck and shoulders below; never along the
    # frame's edge or the photo's padding, never over the jaw
    border = int(round(config.border))
    allowed = cv2.erode(inside.astype(np.uint8), np.ones((2 * border + 1, 2 * border + 1), np.uint8)).astype(bool)
    allowed[:border] = allowed[-border:] = False
    allowed[:, :border] = allowed[:, -border:] = False
    outline = _silhouette(person)
    chin_y = float(xy[152, 1])
    ear_y = float(xy[[234, 454], 1].mean())
    if outline is not None:
        ix = np.clip(np.round(outline).astype(int), 0, [width - 1, height - 1])
        keep = allowed[ix[:, 1], ix[:, 0]] & ~_near(outline, jaw, 4.0)
        for run in _runs(keep):
            piece = outline[run]
            for below in (False, True):
                for sub in _runs_open((piece[:, 1] > chin_y) == below):
                    segment = piece[sub]
                    if polyline_length(segment) < config.min_outline:
                        continue
                    if below:
                        add(segment, 0.0, "neck")
                    else:
                        snapped, share = snap_to_lines(segment, distance, config.outline_snap)
                        is_ear = segment[:, 1].min() > ear_y - 0.6 * (chin_y - ear_y) and polyline_length(segment) < 60
                        add(snapped, share, "ear" if is_ear else "hair")
    # a few hair strands: the avatar's longest strokes beside its dark hair, away from the outline and the face
    hair = ((avatar < config.hair_level) & (person > 0.5)).astype(np.uint8)
    hair[int(min(chin_y, height)) :] = 0
    face = np.zeros(size, np.uint8)
    cv2.fillPoly(face, [np.round(mesh.part(fm.FACE_OVAL)).astype(np.int32)], 1)
    near_hair = cv2.dilate(hair, np.ones((7, 7), np.uint8)).astype(bool) & allowed
    features = np.zeros(size, np.uint8)
    for indices in (fm.EYE_IMAGE_LEFT, fm.EYE_IMAGE_RIGHT, fm.BROW_IMAGE_LEFT, fm.BROW_IMAGE_RIGHT, fm.LIPS_OUTER):
        cv2.fillPoly(features, [np.round(mesh.part(indices)).astype(np.int32)], 1)
    features = cv2.dilate(features, np.ones((9, 9), np.uint8)).astype(bool)
    candidates = []
    drawn = [s for s, p in zip(out.drawing.strokes, out.parts) if p in ("hair", "jaw", "ear")]
    for stroke in avatar_strokes.strokes:
        samples = resample_polyline(stroke, 1.0)
        ix = np.clip(np.round(samples).astype(int), 0, [width - 1, height - 1])
        inside_hair = near_hair[ix[:, 1], ix[:, 0]] & ~features[ix[:, 1], ix[:, 0]]
        if drawn:
            inside_hair &= ~np.logical_or.reduce([_near(samples, s, 4.0) for s in drawn])
        if inside_hair.mean() >= 0.8 and polyline_length(samples) >= config.min_strand:
            candidates.append(samples[inside_hair])
    for strand in sorted(candidates, key=polyline_length, reverse=True)[: config.strands]:
        add(smooth_polyline(strand, 1.5), 1.0, "strand")
    return out


def _runs_open(keep: np.ndarray) -> list[np.ndarray]:
    """Index runs of consecutive True values along an open sequence."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], keep.astype(np.int8), [0]])))
    return [np.arange(a, b) for a, b in zip(edges[::2], edges[1::2])]
