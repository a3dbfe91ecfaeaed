"""Portrait quality: does the drawing read as a face and as the person, and draw every feature once and smoothly?

For each photo the pipeline runs as ``draw`` runs it (alignment, avatar, contours, strokes, the
part-aware drawing); the paper's line stage (the avatar's traced contours) and a plain
``sketch`` of the aligned photo are drawn beside it. Each drawing is judged by dlib's detector
and 68-point model on its rendered strokes alone (:mod:`robocodraw.evaluation.readability`),
and its pen-down strokes are compared with feature curves of the photo mapped into the aligned
256² frame: the jaw below the eyes, each eye, each brow, the lower nose, the line where the lips
meet, and the hair silhouette above the eyes. Curves come from the hand-placed 189-point
WebMorph templates (``.tem`` files beside the London and Canada photos) or, for any other photo,
from dlib's 68-point model (evaluation only: its training data excludes commercial use; no hair
curve then). Avatar style is measured against real Avataaars renders.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import cv2
import numpy as np

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.evaluation.feature_curves import FEATURES
from robocodraw.evaluation.readability import Readability, identity_ranks, photo_reference, readability
from robocodraw.strokes.extract import resample_polyline

#: A pen-down stroke within this distance (frame pixels, 256² frame) covers a curve point.
RADIUS_PX = 5.0
#: Stroke points within this distance of some feature curve count for that feature's precision.
NEARBY_PX = 10.0
#: Strokes shorter than this count as fragments.
SHORT_PX = 10.0
#: Pixels darker than this count as dark in the avatar style measure.
DARK_LEVEL = 64


@dataclass(frozen=True)
class FeatureScore:
    """One feature curve of one face.

    Attributes
    ----------
    coverage : float
        Share of the curve with a pen-down stroke within ``RADIUS_PX``.
    precision : float
        Share of the stroke length near this feature (within ``NEARBY_PX`` and nearer to it than
        to any other feature) that lies within ``RADIUS_PX`` of it; 0 when no stroke is near.
    f1 : float
        Harmonic mean of coverage and precision.
    strokes : int
        Distinct strokes that cover the curve.
    """

    coverage: float
    precision: float
    f1: float
    strokes: int


@dataclass(frozen=True)
class Cleanliness:
    """How clean a drawing is: few fragments, smooth lines, a sensible amount of ink.

    Attributes
    ----------
    strokes : int
    pen_down_px : float
        Total pen-down length in frame pixels.
    short_share : float
        Share of strokes shorter than ``SHORT_PX``.
    wobble : float
        Sum of absolute turning angles along the strokes divided by their length (rad / px):
        a pixel staircase gives about 0.3, a smooth curve well under 0.1.
    """

    strokes: int
    pen_down_px: float
    short_share: float
    wobble: float


@dataclass(frozen=True)
class AvatarStyle:
    """Darkness and edge sharpness of an avatar (absolute; ratios are taken in the aggregate).

    Attributes
    ----------
    dark_share : float
        Share of pixels darker than ``DARK_LEVEL``.
    gradient_p99 : float
        99th percentile of the Sobel gradient magnitude (3x3, 0-255 intensities).
    """

    dark_share: float
    gradient_p99: float


#: The drawings made of each photo: ``draw``'s (the part-aware portrait), the paper's line stage
#: on the same avatar, and a plain ``sketch`` of the aligned photo (the reference).
DRAWINGS = ("drawing", "paper", "sketch")


@dataclass
class PortraitScore:
    """Everything measured on one photo.

    ``features`` and ``cleanliness`` are of ``draw``'s drawing; ``readability`` and
    ``others`` (the cleanliness of the other drawings) hold one entry per name in :data:`DRAWINGS`.
    """

    photo: str
    landmarks: str
    features: dict[str, FeatureScore]
    cleanliness: Cleanliness
    style: AvatarStyle
    person: str = ""
    readability: dict[str, Readability] = field(default_factory=dict, repr=False)
    others: dict[str, Cleanliness] = field(default_factory=dict)
    images: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    curves: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    drawing: Drawing | None = field(default=None, repr=False)
    drawings: dict[str, Drawing] = field(default_factory=dict, repr=False)


def _stroke_samples(drawing: Drawing) -> tuple[np.ndarray, np.ndarray]:
    """Points every pixel along each stroke, and the stroke index of each point."""
    points, owners = [], []
    for i, stroke in enumerate(drawing.strokes):
        samples = resample_polyline(np.asarray(stroke, np.float64))
        points.append(samples)
        owners.append(np.full(len(samples), i))
    if not points:
        return np.zeros((0, 2)), np.zeros(0, int)
    return np.concatenate(points), np.concatenate(owners)


def feature_scores(curves: dict[str, np.ndarray], drawing: Drawing) -> dict[str, FeatureScore]:
    """Coverage, precision, F1 and strokes used of each feature curve (all in frame pixels).

    Parameters
    ----------
    curves : dict
        Feature name -> polyline in the drawing's pixel frame.
    drawing : Drawing
    """
    from scipy.spatial import cKDTree

    samples = {name: resample_polyline(curve) for name, curve in curves.items() if len(curve) >= 2}
    points, owners = _stroke_samples(drawing)
    scores = {}
    names = list(samples)
    if not names:
        return {}
    curve_points = np.concatenate([samples[n] for n in names])
    curve_owner = np.concatenate([np.full(len(samples[n]), k) for k, n in enumerate(names)])
    if len(points):
        stroke_tree = cKDTree(points)
        distance_to_curve, nearest = cKDTree(curve_points).query(points)
        nearest_feature = curve_owner[nearest]
    for k, name in enumerate(names):
        if len(points) == 0:
            scores[name] = FeatureScore(0.0, 0.0, 0.0, 0)
            continue
        dist, index = stroke_tree.query(samples[name])
        covered = dist <= RADIUS_PX
        coverage = float(covered.mean())
        near = (nearest_feature == k) & (distance_to_curve <= NEARBY_PX)
        precision = float((distance_to_curve[near] <= RADIUS_PX).mean()) if near.any() else 0.0
        f1 = 2 * coverage * precision / (coverage + precision) if coverage + precision > 0 else 0.0
        used = np.unique(owners[index[covered]])
        scores[name] = FeatureScore(round(coverage, 4), round(precision, 4), round(f1, 4), int(len(used)))
    return scores


def cleanliness(drawing: Drawing) -> Cleanliness:
    """Stroke count, pen-down length, share of short strokes and wobble of a drawing."""
    lengths, turning = [], 0.0
    for stroke in drawing.strokes:
        pts = np.asarray(stroke, np.float64)
        steps = np.diff(pts, axis=0)
        steps = steps[np.hypot(*steps.T) > 1e-9]
        lengths.append(float(np.hypot(*steps.T).sum()) if len(steps) else 0.0)
        if len(steps) >= 2:
            angles = np.arctan2(steps[:, 1], steps[:, 0])
            turn = np.diff(angles)
            turning += float(np.abs((turn + np.pi) % (2 * np.pi) - np.pi).sum())
    total = float(sum(lengths))
    n = len(lengths)
    return Cleanliness(
        strokes=n,
        pen_down_px=round(total, 1),
        short_share=round(float(np.mean(np.array(lengths) < SHORT_PX)) if n else 0.0, 4),
        wobble=round(turning / total, 4) if total > 0 else 0.0,
    )


def avatar_style(avatar: np.ndarray) -> AvatarStyle:
    """Dark-pixel share and 99th-percentile gradient magnitude of a gray avatar."""
    image = np.asarray(avatar, np.float32)
    gradient = np.hypot(cv2.Sobel(image, cv2.CV_32F, 1, 0, ksize=3), cv2.Sobel(image, cv2.CV_32F, 0, 1, ksize=3))
    return AvatarStyle(round(float((image < DARK_LEVEL).mean()), 5), round(float(np.percentile(gradient, 99)), 2))


def portrait_drawings(aligned, avatar: np.ndarray) -> dict[str, Drawing]:
    """The three drawings of :data:`DRAWINGS` for an aligned photo and its avatar (``drawing``: ``draw``'s default,
    which makes no avatar)."""
    from robocodraw.pipeline.sketch import sketch_image, sketch_likeness, sketch_portrait

    return {
        "drawing": sketch_likeness(aligned)[1],
        "paper": sketch_portrait(avatar, None)[1],
        "sketch": sketch_image(aligned.image, source="the aligned photo")[1],
    }


def score_portrait(
    photo: np.ndarray,
    curves_source: dict[str, np.ndarray],
    avatar_fn: Callable[[np.ndarray], np.ndarray],
    name: str = "photo",
    landmarks: str = "template",
    person: str = "",
) -> PortraitScore:
    """Run alignment, avatar and the drawings on one photo and score them.

    Parameters
    ----------
    photo : ndarray of uint8
        RGB or gray photo.
    curves_source : dict
        Feature curves in the photo's pixels.
    avatar_fn : callable
        Aligned gray frame -> avatar (same size).
    name, landmarks, person : str
        The photo's name, where its curves came from, and its person (for the identity measure).

    Raises
    ------
    RobocodrawError
        No face (for the pipeline's models, or for dlib's on the aligned photo).
    """
    from robocodraw.face.align import align_face

    aligned = align_face(photo)
    avatar = avatar_fn(aligned.image)
    drawings = portrait_drawings(aligned, avatar)
    reference = photo_reference(aligned.image)
    if reference is None:
        raise RobocodrawError("dlib finds no face on the aligned photo, so its drawings cannot be judged")
    curves = {k: aligned.to_frame(v) for k, v in curves_source.items()}
    drawing = drawings["drawing"]
    return PortraitScore(
        photo=name,
        landmarks=landmarks,
        features=feature_scores(curves, drawing),
        cleanliness=cleanliness(drawing),
        style=avatar_style(avatar),
        person=person,
        readability={k: readability(d, reference) for k, d in drawings.items()},
        others={k: cleanliness(d) for k, d in drawings.items()},
        images={"photo": aligned.image, "avatar": avatar, "reference": reference[1]},
        curves=curves,
        drawing=drawing,
        drawings=drawings,
    )


def aggregate(scores: list[PortraitScore], reference: AvatarStyle | None) -> dict:
    """Means over faces, the share of faces with every feature ≥ 50 % covered, style ratios."""
    if not scores:
        raise RobocodrawError("no face could be scored")
    out: dict = {"faces": len(scores), "features": {}}
    for name in FEATURES:
        rows = [s.features[name] for s in scores if name in s.features]
        if rows:
            out["features"][name] = {
                "coverage": round(float(np.mean([r.coverage for r in rows])), 4),
                "precision": round(float(np.mean([r.precision for r in rows])), 4),
                "f1": round(float(np.mean([r.f1 for r in rows])), 4),
                "strokes": round(float(np.mean([r.strokes for r in rows])), 2),
                "faces": len(rows),
            }
    all_rows = [r for s in scores for r in s.features.values()]
    out["coverage_mean"] = round(float(np.mean([r.coverage for r in all_rows])), 4)
    out["f1_mean"] = round(float(np.mean([r.f1 for r in all_rows])), 4)
    out["all_features_half_covered"] = round(
        float(np.mean([all(r.coverage >= 0.5 for r in s.features.values()) for s in scores])), 4
    )
    out["features_half_covered_mean"] = round(float(np.mean([sum(r.coverage >= 0.5 for r in s.features.values()) for s in scores])), 2)
    clean = [s.cleanliness for s in scores]
    strokes = sum(c.strokes for c in clean)
    out["cleanliness"] = {
        "strokes": round(float(np.mean([c.strokes for c in clean])), 1),
        "pen_down_px": round(float(np.mean([c.pen_down_px for c in clean])), 1),
        "short_share": round(float(sum(c.short_share * c.strokes for c in clean) / max(1, strokes)), 4),
        "wobble": round(float(np.mean([c.wobble for c in clean])), 4),
    }
    out["readability"] = readability_summary(scores)
    dark = float(np.median([s.style.dark_share for s in scores]))
    grad = float(np.median([s.style.gradient_p99 for s in scores]))
    out["style"] = {"dark_share": round(dark, 5), "gradient_p99": round(grad, 2)}
    if reference is not None:
        out["style"]["reference"] = asdict(reference)
        out["style"]["dark_ratio"] = round(dark / max(reference.dark_share, 1e-9), 3)
        out["style"]["gradient_ratio"] = round(grad / max(reference.gradient_p99, 1e-9), 3)
    return out


def _identity(scores: list[PortraitScore], kind: str, other_photo: bool) -> tuple[float, int, float]:
    """Top-1 retrieval of each drawing's person among every person's first photo, the probes, and
    the mean rank of the own person (see :func:`readability_summary`)."""
    firsts: dict[str, PortraitScore] = {}
    for s in sorted(scores, key=lambda s: s.photo):
        firsts.setdefault(s.person, s)
    gallery = {person: s.images["reference"] for person, s in firsts.items()}
    probes = [s for s in scores if not other_photo or firsts[s.person] is not s]
    if len(gallery) < 2 or not probes:
        return 0.0, 0, 0.0
    ranks = identity_ranks([s.readability[kind].landmarks for s in probes], [s.person for s in probes], gallery)
    return round(float(np.mean(ranks == 0)), 4), len(probes), round(float(ranks.mean()), 2)


def readability_summary(scores: list[PortraitScore]) -> dict:
    """Per drawing kind (:data:`DRAWINGS`): located, detected, detector score, landmark error, identity, size.

    ``identity`` is the share of drawings whose dlib landmarks are nearest (Procrustes) to their
    own person's photo landmarks, the gallery holding each person's first photo;
    ``identity_other_photo`` counts only drawings of a person's second photo (another
    expression), so that the drawing must match a photo it was not made from; ``identity_rank``
    is the mean number of other people nearer than the own one (0 is best; steadier than the
    top-1 share on few people).
    """
    out = {}
    for kind in DRAWINGS:
        rows = [s.readability[kind] for s in scores if kind in s.readability]
        if not rows:
            continue
        clean = [s.others[kind] for s in scores]
        identity, probes, rank = _identity(scores, kind, False)
        other, other_probes, _ = _identity(scores, kind, True)
        out[kind] = {
            "located": round(float(np.mean([r.located for r in rows])), 4),
            "detected": round(float(np.mean([r.detected for r in rows])), 4),
            "score": round(float(np.mean([r.score for r in rows])), 4),
            "nme": round(float(np.mean([r.nme for r in rows])), 4),
            "identity": identity,
            "identity_probes": probes,
            "identity_rank": rank,
            "identity_other_photo": other,
            "identity_other_probes": other_probes,
            "people": len({s.person for s in scores}),
            "strokes": round(float(np.mean([c.strokes for c in clean])), 1),
            "pen_down_px": round(float(np.mean([c.pen_down_px for c in clean])), 1),
            "short_share": round(float(sum(c.short_share * c.strokes for c in clean) / max(1, sum(c.strokes for c in clean))), 4),
        }
    return out


def reference_style(avatars: np.ndarray) -> AvatarStyle:
    """Median style of real Avataaars renders (the target of the style ratios)."""
    styles = [avatar_style(a) for a in avatars]
    return AvatarStyle(
        round(float(np.median([s.dark_share for s in styles])), 5),
        round(float(np.median([s.gradient_p99 for s in styles])), 2),
    )
