"""What makes a portrait the person's own: the hair's flow and texture, a beard, glasses, clothes, expression lines.

The photo's own lines (FDoG of the aligned photo, traced as ``robocodraw sketch`` traces them) are
sorted by the zone they lie in (:func:`~robocodraw.parts.zones.face_zones`) and kept where they say
who the person is: curls, a fringe or a parting, a beard, the frames of glasses, a collar or a tie,
the teeth of an open mouth, deep smile lines. Dark hair (and a dark beard) is also filled with
strokes along its own flow (:func:`~robocodraw.parts.flow.flow_strokes`). Everything is spent
within a drawing-time budget, the most telling strokes first (the brows, nose and mouth:
:mod:`robocodraw.parts.own`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from robocodraw.contours.etf import ETFConfig, TangentField, edge_tangent_flow
from robocodraw.face import mesh as fm
from robocodraw.parts.attributes import beard_region, beard_score, glasses_score
from robocodraw.parts.budget import Candidate, chained, price, select
from robocodraw.parts.flow import FlowConfig, flow_strokes
from robocodraw.parts.zones import FaceZones, face_zones, mouth_is_open, pixels
from robocodraw.strokes.extract import polyline_length, resample_polyline, simplify, smooth_polyline
from robocodraw.strokes.geometry import hub_rays, true_runs
from robocodraw.strokes.render import stroke_mask


@dataclass(frozen=True)
class LikenessConfig:
    """Which of the photo's own lines join the drawing, and how much time they may take.

    Attributes
    ----------
    hair_lines : bool
        The photo's lines inside the hair (curls, a fringe, a parting, waves).
    hair_flow : bool
        Strokes along the flow of dark hair, denser the darker it is.
    hair_dark : float
        A hair pixel for the flow strokes is darker than this share of the skin's median grey.
    facial_hair : bool
        A beard, moustache or goatee, when the photo has one: its lines and strokes along it.
    beard_contrast, beard_full : float
        A beard is drawn when the face's :func:`~robocodraw.parts.attributes.beard_score` is above the
        first (stubble: a few strokes), in full from the second up (a full beard): its strokes, its
        share of ``beard_s`` and its quota grow in between. On the labelled training photos a shaven
        face scores 1.0 to 2.4 and a beard 1.7 to 4.5; the held-out beards, short ones, 2.05 to 2.34.
    beard_open : float
        Added to both when the mouth is open (a smile's teeth and folds look like texture below the nose:
        shaven faces of press photos speaking scored up to 3.37, short beards speaking 3.13 to 3.17, so
        those go undrawn).
    glasses : bool
        Frames of glasses, when the photo has them (:func:`~robocodraw.parts.attributes.glasses_score` at least 1).
    clothes : int
        Most lines drawn below the chin (a collar, a neckline, lapels, a tie, straps).
    details : bool
        Lines near the features that the template lacks (the teeth of an open mouth, a lower lid,
        a deep smile line), and strong lines on the skin (wrinkles only where strong).
    own_features : bool
        The person's own brows, nose and mouth, from the photo's lines (:func:`~robocodraw.parts.own.own_features`).
    min_length : float
        Shortest photo line kept (pixels; features and the mouth: half of it).
    duplicate : float
        A photo line that runs within this distance of a stroke already drawn is left out.
    budget_s : float
        Estimated drawing time that the whole portrait may take (seconds; the part-aware
        strokes come first and count against it).
    beard_s, glasses_s : float
        Seconds added to the budget for a beard and for glasses (more to draw).
    start_s, stroke_s, pixel_s, turn_s : float
        The budget's price model, fitted to the UR5 time estimate (default board and motion) of 40
        portraits of 20 training people at two budgets (within 1.4 s of it, 0.5 s rms):
        ``start_s`` once, ``stroke_s`` per stroke (lift, travel, lowering), ``pixel_s`` per pixel of
        pen-down line (about 1 mm on the default board) and ``turn_s`` per radian the line turns
        (the arm slows in curves).
    curls : bool
        Curly hair (:func:`~robocodraw.parts.attributes.hair_coherence` under
        :data:`~robocodraw.parts.attributes.CURLY_COHERENCE`) gets a scalloped outline above the
        ears, as illustrators draw curls: bumps ``curl_width`` apart, ``curl_height`` high.
    curl_width, curl_height : float
        The bumps' spacing and height (pixels); a bump costs about 0.14 s of arm time (it turns
        about 2.6 rad), so the crown of a head costs 2 to 3 s more.
    chain : float
        Hair (and beard) strokes whose ends lie this near (pixels) are drawn as one, pen down,
        where the join runs inside the hair (0: never).
    flow : FlowConfig
        The spacing of the hair's flow strokes (the darkest hair; lighter hair gets wider spacing).
    """

    hair_lines: bool = True
    hair_flow: bool = True
    hair_dark: float = 0.7
    facial_hair: bool = True
    beard_contrast: float = 2.0
    beard_full: float = 3.0
    beard_open: float = 1.4
    glasses: bool = True
    clothes: int = 5
    details: bool = True
    own_features: bool = True
    min_length: float = 10.0
    duplicate: float = 2.5
    budget_s: float = 28.5
    beard_s: float = 3.5
    glasses_s: float = 3.0
    start_s: float = 1.15
    stroke_s: float = 0.41
    pixel_s: float = 0.0052
    turn_s: float = 0.054
    curls: bool = True
    curl_width: float = 12.0
    curl_height: float = 3.0
    chain: float = 8.0
    flow: FlowConfig = field(default_factory=FlowConfig)


@dataclass
class Likeness:
    """The extra strokes and what was found on the photo.

    Attributes
    ----------
    strokes : list of ndarray
        The extra strokes, in the frame's pixels.
    parts : list of str
        The part of each stroke: ``hair``, ``hair-flow``, ``beard``, ``glasses``, ``clothes``,
        ``detail``.
    beard : float
        :func:`~robocodraw.parts.attributes.beard_score` of the photo.
    beard_strength : float
        How much of a beard is drawn: 0 (none) to 1 (a full beard), from ``beard``.
    glasses : int
        :func:`~robocodraw.parts.attributes.glasses_score` of the photo.
    hair_coherence : float
        :func:`~robocodraw.parts.attributes.hair_coherence` of the photo (under
        :data:`~robocodraw.parts.attributes.CURLY_COHERENCE`: curly, and its outline is scalloped).
    estimate_s : float
        The budget model's estimate of the whole portrait's drawing time.
    """

    strokes: list[np.ndarray] = field(default_factory=list)
    parts: list[str] = field(default_factory=list)
    beard: float = 0.0
    beard_strength: float = 0.0
    glasses: int = 0
    hair_coherence: float = 1.0
    estimate_s: float = 0.0


def _samples(stroke: np.ndarray) -> np.ndarray:
    return resample_polyline(np.asarray(stroke, np.float64), 1.0)


def _at(mask: np.ndarray, points: np.ndarray) -> np.ndarray:
    return mask[pixels(points, mask.shape)]


def _median(gray: np.ndarray, zone: np.ndarray, default: float = 160.0) -> float:
    return float(np.median(gray[zone])) if zone.any() else default


#: Gaussian sigma (pixels) the photo is blurred by before its dark hair is found: cropped hair's dark
#: strands with skin between them read as one mass (not as specks that the opening removes).
HAIR_BLUR = 1.5


def _hair_flow_region(gray: np.ndarray, zones: FaceZones, config: LikenessConfig) -> tuple[np.ndarray, float]:
    """Dark hair pixels (inside the hair zone, away from the silhouette's edge) and their spacing."""
    skin = _median(gray, zones.skin)
    dark = (cv2.GaussianBlur(gray, (0, 0), HAIR_BLUR) < config.hair_dark * skin) & zones.hair
    dark = cv2.morphologyEx(dark.astype(np.uint8), cv2.MORPH_OPEN, np.ones((5, 5), np.uint8))
    dark = cv2.erode(dark, np.ones((3, 3), np.uint8)).astype(bool)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(dark.astype(np.uint8), connectivity=8)
    big = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] >= 150)
    dark = np.isin(labels, big[big > 0])
    if not dark.any():
        return dark, 0.0
    level = float(np.median(gray[dark])) / max(skin, 1.0)  # 0 black hair .. hair_dark
    spacing = config.flow.spacing * (1.0 + 1.2 * level / config.hair_dark)
    return dark, spacing


#: How much a pixel of each part's line says about the person (the selection's weights).
WEIGHTS = {"glasses": 6.0, "beard": 3.0, "detail-mouth": 3.0, "hair": 2.0, "hair-flow": 2.0, "clothes": 2.0, "detail": 1.0}
#: Strokes of each part chosen first (the best by score per second, one part after the other in turn),
#: before the rest compete for the budget: no part is crowded out by another part's long strokes.
QUOTAS = {"glasses": 4, "beard": 4, "clothes": 3, "hair": 3, "hair-flow": 3, "detail-mouth": 2}
#: A clothes line's worth falls off with its distance from the body's middle (a Gaussian of this many
#: eye distances): the neckline, the collar, a tie and the lapels say more than the sleeves' folds.
CLOTHES_SPREAD = 1.0


def _clothes_worth(samples: np.ndarray, middle_x: float, eye_distance: float) -> float:
    """How much a line below the chin says (0 to 1): the nearer the body's middle, the more."""
    offset = float(np.abs(samples[:, 0] - middle_x).mean()) / max(CLOTHES_SPREAD * eye_distance, 1.0)
    return float(np.exp(-0.5 * offset**2))


def _photo_candidates(photo_strokes: list[np.ndarray], zones: FaceZones, near_drawn: np.ndarray, allowed: np.ndarray,
                      beard: bool, glasses: bool, mouth_open: bool, config: LikenessConfig,
                      mesh, beard_lines: bool = True) -> list[Candidate]:
    """The photo's lines that say something about the person, each with its part and a score (a
    beard's only with ``beard_lines``: where its patches were found, their edge draws it instead).
    ``near_drawn``: each pixel's distance to the strokes already drawn; ``mesh`` places the body's
    middle, which clothes lines near it are worth more (:func:`_clothes_worth`)."""
    xy = mesh.points[:, :2]
    middle_x = float(xy[fm.CHIN, 0])
    eye_distance = float(np.linalg.norm(xy[fm.OUTER_EYE_CORNERS[0]] - xy[fm.OUTER_EYE_CORNERS[1]]))
    names = ("hair", "beard", "eyes", "mouth", "clothes", "skin", "person")
    bits = np.zeros(near_drawn.shape, np.uint16)  # one bit per zone, and one for "fresh and allowed"
    for bit, name in enumerate(names):
        bits |= getattr(zones, name).astype(np.uint16) << bit
    bits |= ((near_drawn > config.duplicate).astype(np.uint16) << len(names)) | (allowed.astype(np.uint16) << (len(names) + 1))
    every = names + ("fresh", "allowed")
    rays = hub_rays(photo_strokes)
    out = []
    for index, stroke in enumerate(photo_strokes):
        samples = _samples(stroke)
        length = polyline_length(samples)
        if length < 0.5 * config.min_length or index in rays:
            continue
        at = _at(bits, samples)
        shares = dict(zip(every, ((at[:, None] >> np.arange(len(every))) & 1).mean(axis=0).tolist()))
        if shares["fresh"] < 0.5 or shares["person"] < 0.6 or shares["allowed"] < 0.9:
            continue
        part = None
        if config.glasses and glasses and shares["eyes"] >= 0.5:
            part = "glasses"
        elif config.hair_lines and shares["hair"] >= 0.6 and length >= config.min_length:
            part = "hair"
        elif beard and shares["beard"] >= 0.6:
            if not beard_lines:
                continue  # a beard's texture lines scribble; its edge and its flow draw it (:func:`_patch_edges`)
            part = "beard"
        elif config.details and mouth_open and shares["mouth"] >= 0.6:
            part = "detail-mouth"
        elif config.clothes and shares["clothes"] >= 0.6 and length >= 1.5 * config.min_length:
            part = "clothes"
        elif config.details and shares["skin"] + shares["beard"] >= 0.7 and length >= 2.5 * config.min_length:
            part = "detail"  # a deep smile line, a strong wrinkle
        if part is not None:
            worth = _clothes_worth(samples, middle_x, eye_distance) if part == "clothes" else 1.0
            out.append(Candidate(stroke, part, WEIGHTS[part] * length * worth))
    clothes = sorted((c for c in out if c.part == "clothes"), key=lambda c: c.score, reverse=True)[: config.clothes]
    return [c for c in out if c.part != "clothes"] + clothes


def _seconds(strokes: list[np.ndarray], config: LikenessConfig) -> float:
    """The budget's price of some strokes (:func:`~robocodraw.parts.budget.price`, without ``start_s``)."""
    return price(strokes, config.stroke_s, config.pixel_s, config.turn_s)


def _flow_candidates(gray: np.ndarray, zones: FaceZones, near_drawn: np.ndarray, allowed: np.ndarray,
                     beard_area: np.ndarray | None, field_: TangentField, config: LikenessConfig) -> list[Candidate]:
    """Strokes along the flow of dark hair and its edge inside the hair zone (the hairline: cropped
    hair is a thin cap, too short for streamlines), and in ``beard_area`` (None: no beard) of a beard."""
    avoid = (near_drawn <= 0) | ~allowed  # on a stroke drawn, or out of bounds
    out = []
    if config.hair_flow:
        region, spacing = _hair_flow_region(gray, zones, config)
        if spacing > 0:
            flow = replace(config.flow, spacing=spacing, separation=0.65 * spacing)
            out += [Candidate(s, "hair-flow", WEIGHTS["hair-flow"] * polyline_length(s)) for s in flow_strokes(field_, region, flow, avoid)]
            out += _patch_edges(region, zones.hair, near_drawn, allowed, "hair-flow", config)  # the hairline
    if beard_area is not None:
        flow = replace(config.flow, min_length=8.0, max_length=30.0)
        out += [Candidate(s, "beard", WEIGHTS["beard"] * polyline_length(s)) for s in flow_strokes(field_, beard_area, flow, avoid)]
    return out


#: The share of ``beard_s`` that even a little stubble gets (its edge and a stroke or two inside).
BEARD_FLOOR = 0.3
#: A patch's edge (a beard's, dark hair's) is worth this much more per pixel than a line inside it:
#: its shape is the beard, or the hairline.
EDGE_WEIGHT = 1.5
#: Gaussian sigma (pixels) of the smoothing along a patch's edge: a ragged border drawn as a clean line.
EDGE_SMOOTH = 3.0
#: Gaussian sigma (pixels) by which a patch's shape is blurred (and thresholded at a half) before its
#: outline is taken: a blocky, notched texture patch outlined as the shape an illustrator would see.
EDGE_SHAPE_SIGMA = 1.5
#: A patch's edge is drawn only this far (pixels) from the strokes already drawn (the jaw, the mouth,
#: the head's outline).
EDGE_CLEARANCE = 3.0


def _patch_edges(area: np.ndarray, searched: np.ndarray, near_drawn: np.ndarray, allowed: np.ndarray, part: str,
                 config: LikenessConfig) -> list[Candidate]:
    """The outline of ``area``'s patches where it is their own edge (not the border of ``searched``,
    where they were looked for) and not a stroke already drawn: a beard's shape, dark hair's hairline."""
    clear = near_drawn > EDGE_CLEARANCE
    clear &= cv2.erode(searched.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    shape = cv2.GaussianBlur(area.astype(np.float32), (0, 0), EDGE_SHAPE_SIGMA) > 0.5  # notches and specks go
    contours, _ = cv2.findContours(shape.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    out = []
    for contour in contours:
        points = contour[:, 0, :].astype(np.float64)
        keep = _at(clear & allowed, points)
        for start, stop in true_runs(keep):
            piece = simplify(smooth_polyline(points[start:stop], EDGE_SMOOTH), 0.35)
            if len(piece) >= 2 and polyline_length(piece) >= config.min_length:
                out.append(Candidate(piece, part, EDGE_WEIGHT * WEIGHTS[part] * polyline_length(piece)))
    return out


def beard_strength(score: float, mouth_open: bool, config: LikenessConfig = LikenessConfig()) -> float:
    """How much of a beard to draw (0: none, 1: a full beard) for a :func:`~robocodraw.parts.attributes.beard_score`.

    Parameters
    ----------
    score : float
    mouth_open : bool
        The mouth is open (both thresholds rise by ``config.beard_open``).
    config : LikenessConfig

    Returns
    -------
    float
        0 at or below ``beard_contrast``, rising linearly to 1 at ``beard_full``; 0 when
        ``facial_hair`` is off.
    """
    if not config.facial_hair:
        return 0.0
    low = config.beard_contrast + config.beard_open * mouth_open
    high = max(config.beard_full + config.beard_open * mouth_open, low + 1e-6)
    return float(np.clip((score - low) / (high - low), 0.0, 1.0))


def likeness_strokes(face, photo_lines: np.ndarray, photo_strokes: list[np.ndarray], drawn: list[np.ndarray],
                     config: LikenessConfig = LikenessConfig(), allowed: np.ndarray | None = None,
                     flow: TangentField | None = None, zones: FaceZones | None = None) -> Likeness:
    """The strokes that make a part-aware drawing the person's: hair, beard, glasses, clothes, details.

    Parameters
    ----------
    face : AlignedFace
        The aligned photo, its face mesh and silhouette.
    photo_lines : ndarray of bool, shape (S, S)
        The photo's line image (FDoG, cleaned).
    photo_strokes : list of ndarray
        The photo's strokes traced from it.
    drawn : list of ndarray
        The strokes already drawn (the part-aware drawing): photo lines along them are left out,
        and they count against the budget.
    config : LikenessConfig
    allowed : ndarray of bool, shape (S, S), optional
        Where strokes may go (away from the frame's edge and the photo's padding; everywhere when None).
    flow : TangentField, optional
        The photo's edge tangent flow, which the hair's and the beard's strokes follow (made when None).
    zones : FaceZones, optional
        The face's zones (:func:`~robocodraw.parts.zones.face_zones`; made when None).

    Returns
    -------
    Likeness
        The strokes chosen, most telling per second first, within ``config.budget_s`` (plus
        ``beard_s`` and ``glasses_s`` when the photo has them).
    """
    gray, mesh = face.image, face.mesh
    zones = zones if zones is not None else face_zones(mesh, face.person)
    allowed = np.ones(gray.shape, bool) if allowed is None else allowed
    drawn_mask = stroke_mask(drawn, gray.shape)
    near_drawn = cv2.distanceTransform((~drawn_mask).astype(np.uint8), cv2.DIST_L2, 3)  # one map for every source
    beard, glasses = beard_score(gray, mesh), glasses_score(photo_lines, mesh)
    mouth_open = mouth_is_open(mesh)
    strength = beard_strength(beard, mouth_open, config)
    has_beard = strength > 0
    has_glasses = config.glasses and glasses >= 1
    beard_area, searched = beard_region(gray, zones, mesh) if has_beard else (None, None)
    patches = beard_area is not None and bool(beard_area.any())
    candidates = _photo_candidates(photo_strokes, zones, near_drawn, allowed, has_beard, has_glasses,
                                   mouth_open, config, mesh, beard_lines=not patches)
    if patches:
        candidates += _patch_edges(beard_area, searched, near_drawn, allowed, "beard", config)
    elif has_beard:  # no patch of texture (a dark beard on dark skin): its dark pixels, and the photo's lines
        beard_area = cv2.morphologyEx((zones.beard & (gray < 0.8 * _median(gray, zones.cheeks))).astype(np.uint8),
                                      cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)).astype(bool)
    if config.hair_flow or has_beard:
        field_ = flow if flow is not None else edge_tangent_flow(gray, ETFConfig())
        candidates += _flow_candidates(gray, zones, near_drawn, allowed, beard_area, field_, config)
    if config.chain > 0:  # hair and beard strokes joined pen-down across the hair: fewer lifts, more hair
        hair_zone = cv2.dilate(zones.hair.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool) & allowed
        beard_zone = zones.beard & ~zones.mouth
        candidates = ([c for c in candidates if c.part not in ("hair", "hair-flow", "beard")]
                      + chained([c for c in candidates if c.part in ("hair", "hair-flow")], hair_zone, config.chain)
                      + chained([c for c in candidates if c.part == "beard"], beard_zone, config.chain))
    beard_s = config.beard_s * (BEARD_FLOOR + (1 - BEARD_FLOOR) * strength) if has_beard else 0.0
    total = config.budget_s + beard_s + config.glasses_s * has_glasses
    budget = total - config.start_s - _seconds(drawn, config)
    candidates = [replace(c, score=c.score * strength) if c.part == "beard" else c for c in candidates]  # stubble: worth less
    costs = {id(c): _seconds([c.points], config) for c in candidates}  # priced once
    ranked = sorted(candidates, key=lambda c: c.score / costs[id(c)], reverse=True)
    quotas = dict(QUOTAS, beard=int(np.ceil(QUOTAS["beard"] * strength)))  # stubble: a stroke or two
    reserves = {"beard": beard_s, "glasses": config.glasses_s * has_glasses}
    chosen, budget = select(ranked, costs, budget, quotas, reserves, near_drawn, config.duplicate)
    return Likeness(strokes=[np.asarray(c.points, np.float64) for c in chosen],
                    parts=[c.part.split("-mouth")[0] for c in chosen], beard=beard, beard_strength=round(strength, 3),
                    glasses=glasses,
                    estimate_s=round(total - budget, 2))
