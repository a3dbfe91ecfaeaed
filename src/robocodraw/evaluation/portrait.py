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

import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.evaluation.landmarks import dlib_68, dlib_faces
from robocodraw.evaluation.readability import Readability, identity_top1, photo_reference, readability
from robocodraw.strokes.extract import resample_polyline

FEATURES = ("jaw", "eye_left", "eye_right", "brow_left", "brow_right", "nose", "mouth", "hair")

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


def read_tem(path: str | os.PathLike) -> np.ndarray:
    """Points (N, 2) of a WebMorph/Psychomorph template file (first line: N; then ``x y`` lines)."""
    try:
        rows = Path(path).read_text().split("\n")
        count = int(rows[0])
        points = np.array([[float(v) for v in row.split()[:2]] for row in rows[1 : count + 1]], np.float64)
    except (OSError, ValueError, IndexError):
        raise RobocodrawError(f"{path}: not a readable landmark template (.tem)") from None
    if points.shape != (count, 2) or not np.isfinite(points).all():
        raise RobocodrawError(f"{path}: malformed landmark template")
    return points


def _midline(first: np.ndarray, second: np.ndarray, n: int = 24) -> np.ndarray:
    """The curve halfway between two curves with the same end points (brows, lips)."""
    a = resample_polyline(first)
    b = resample_polyline(second)
    ia = np.linspace(0, len(a) - 1, n).round().astype(int)
    ib = np.linspace(0, len(b) - 1, n).round().astype(int)
    return 0.5 * (a[ia] + b[ib])


def _left_right(first: np.ndarray, second: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return (first, second) if first[:, 0].mean() <= second[:, 0].mean() else (second, first)


def _below(curve: np.ndarray, y: float) -> np.ndarray:
    return curve[curve[:, 1] > y]


def tem_feature_curves(points: np.ndarray) -> dict[str, np.ndarray]:
    """Feature curves (source pixels) from the 189-point Face Research Lab template.

    Parameters
    ----------
    points : ndarray, shape (189, 2)
        From :func:`read_tem`.

    Returns
    -------
    dict
        Feature name (:data:`FEATURES`) -> polyline (N, 2).
    """
    if len(points) != 189:
        raise RobocodrawError(f"expected the 189-point template, got {len(points)} points")
    p = points
    eyes_y = float(p[[0, 1], 1].mean())
    eye_a, eye_b = p[[*range(2, 10), 2]], p[[*range(10, 18), 10]]
    brow_a = _midline(p[71:77], p[[71, 83, 84, 76]])
    brow_b = _midline(p[77:83], p[[77, 85, 86, 82]])
    eye_left, eye_right = _left_right(eye_a, eye_b)
    brow_left, brow_right = _left_right(brow_a, brow_b)
    nose = np.concatenate([p[[61, 62, 63, 64, 65, 179, 180, 55]], p[[55, 181, 182, 70, 69, 68, 67, 66]]])
    mouth = _midline(p[[87, 94, 95, 96, 97, 98, 93]], p[[87, 99, 100, 101, 102, 103, 93]])
    jaw = _below(resample_polyline(p[[111, 125, *range(126, 133), 133, 114]]), eyes_y)
    hair = p[145:158]
    hair = hair[hair[:, 1] < eyes_y]
    return {
        "jaw": jaw,
        "eye_left": eye_left,
        "eye_right": eye_right,
        "brow_left": brow_left,
        "brow_right": brow_right,
        "nose": nose,
        "mouth": mouth,
        "hair": hair,
    }


def ibug68_feature_curves(points: np.ndarray) -> dict[str, np.ndarray]:
    """Feature curves from the 68 iBUG points (dlib's model; no hair silhouette)."""
    p = points
    eyes_y = float(np.concatenate([p[36:42], p[42:48]])[:, 1].mean())
    eye_left, eye_right = _left_right(p[[*range(36, 42), 36]], p[[*range(42, 48), 42]])
    brow_left, brow_right = _left_right(p[17:22], p[22:27])
    mouth = _midline(p[[60, 61, 62, 63, 64]], p[[60, 67, 66, 65, 64]])
    return {
        "jaw": _below(resample_polyline(p[0:17]), eyes_y),
        "eye_left": eye_left,
        "eye_right": eye_right,
        "brow_left": brow_left,
        "brow_right": brow_right,
        "nose": p[31:36],
        "mouth": mouth,
    }


def detect_feature_curves(gray: np.ndarray) -> dict[str, np.ndarray]:
    """Feature curves of the largest face in a photo, by dlib's detector and 68-point model (evaluation only).

    Raises
    ------
    RobocodrawError
        No face found.
    """
    faces = dlib_faces(gray, 1) or dlib_faces(cv2.equalizeHist(gray), 1)
    if not faces:
        raise RobocodrawError("dlib finds no face in the photo")
    box = max(faces, key=lambda f: f[0][2] * f[0][3])[0]
    return ibug68_feature_curves(dlib_68(gray, box))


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
    """The three drawings of :data:`DRAWINGS` for an aligned photo and its avatar."""
    from robocodraw.pipeline.sketch import sketch_image, sketch_portrait

    return {
        "drawing": sketch_portrait(avatar, aligned)[1],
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
    from robocodraw.style.align import align_face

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


def photo_feature_curves(path: Path, gray: np.ndarray) -> tuple[dict[str, np.ndarray], str]:
    """Curves from the ``.tem`` beside a photo when there is one, else from dlib's 68 points."""
    tem = path.with_suffix(".tem")
    if tem.exists():
        points = read_tem(tem)
        if len(points) == 189:
            return tem_feature_curves(points), "template"
    return detect_feature_curves(gray), "dlib-68"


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


def _identity(scores: list[PortraitScore], kind: str, other_photo: bool) -> tuple[float, int]:
    """Top-1 retrieval of each drawing's person among every person's first photo (see :func:`readability_summary`)."""
    firsts: dict[str, PortraitScore] = {}
    for s in sorted(scores, key=lambda s: s.photo):
        firsts.setdefault(s.person, s)
    gallery = {person: s.images["reference"] for person, s in firsts.items()}
    probes = [s for s in scores if not other_photo or firsts[s.person] is not s]
    if len(gallery) < 2 or not probes:
        return 0.0, 0
    top1 = identity_top1([s.readability[kind].landmarks for s in probes], [s.person for s in probes], gallery)
    return round(top1, 4), len(probes)


def readability_summary(scores: list[PortraitScore]) -> dict:
    """Per drawing kind (:data:`DRAWINGS`): located, detected, detector score, landmark error, identity, size.

    ``identity`` is the share of drawings whose dlib landmarks are nearest (Procrustes) to their
    own person's photo landmarks, the gallery holding each person's first photo;
    ``identity_other_photo`` counts only drawings of a person's second photo (another
    expression), so that the drawing must match a photo it was not made from.
    """
    out = {}
    for kind in DRAWINGS:
        rows = [s.readability[kind] for s in scores if kind in s.readability]
        if not rows:
            continue
        clean = [s.others[kind] for s in scores]
        identity, probes = _identity(scores, kind, False)
        other, other_probes = _identity(scores, kind, True)
        out[kind] = {
            "located": round(float(np.mean([r.located for r in rows])), 4),
            "detected": round(float(np.mean([r.detected for r in rows])), 4),
            "score": round(float(np.mean([r.score for r in rows])), 4),
            "nme": round(float(np.mean([r.nme for r in rows])), 4),
            "identity": identity,
            "identity_probes": probes,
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


#: Targets of the portrait issues (9: coverage and cleanliness; 21: readability and likeness), checked by
#: :func:`targets`; ``"sketch"`` compares with the aligned photo's own sketch, measured in the same run.
TARGETS = {
    "located": (">= sketch and >=", 0.85),
    "detector_score": (">= sketch -", 0.02),
    "identity": (">= sketch", None),
    "strokes": ("<=", 50.0),
    "pen_down_px": ("<=", 2400.0),
    "short_share": ("<=", 0.05),
    "coverage_mean": (">=", 0.95),
    "jaw_coverage": (">=", 0.85),
    "wobble": ("<=", 0.15),
    "dark_ratio": ("in", (0.6, 1.6)),
    "gradient_ratio": (">=", 0.8),
}


def targets(summary: dict) -> dict[str, dict]:
    """Each target with the measured value and whether it is met."""
    read = summary.get("readability", {})
    drawn, sketch = read.get("drawing", {}), read.get("sketch", {})
    clean = summary["cleanliness"]
    values = {
        "located": (drawn.get("located"), sketch.get("located")),
        "detector_score": (drawn.get("score"), sketch.get("score")),
        "identity": (drawn.get("identity"), sketch.get("identity")),
        "strokes": (clean["strokes"], None),
        "pen_down_px": (clean["pen_down_px"], None),
        "short_share": (clean["short_share"], None),
        "coverage_mean": (summary["coverage_mean"], None),
        "jaw_coverage": (summary["features"].get("jaw", {}).get("coverage", 0.0), None),
        "wobble": (clean["wobble"], None),
        "dark_ratio": (summary["style"].get("dark_ratio"), None),
        "gradient_ratio": (summary["style"].get("gradient_ratio"), None),
    }
    out = {}
    for key, (op, goal) in TARGETS.items():
        value, reference = values[key]
        if value is None or (op.startswith(">= sketch") and reference is None):
            continue
        if op == ">= sketch and >=":
            met, text = value >= reference and value >= goal, f">= {reference} (sketch) and >= {goal}"
        elif op == ">= sketch -":
            met, text = value >= reference - goal, f">= {reference} (sketch) - {goal}"
        elif op == ">= sketch":
            met, text = value >= reference, f">= {reference} (sketch)"
        elif op == "in":
            met, text = goal[0] <= value <= goal[1], f"in {goal}"
        else:
            met, text = (value >= goal if op == ">=" else value <= goal), f"{op} {goal}"
        out[key] = {"value": value, "target": text, "met": bool(met)}
    return out


def _render(drawing: Drawing | None, cell: int) -> np.ndarray:
    canvas = np.full((cell, cell, 3), 255, np.uint8)
    for stroke in drawing.strokes if drawing is not None else []:
        points = np.round(np.asarray(stroke) * cell / max(drawing.width, drawing.height) * 16).astype(np.int32)
        cv2.polylines(canvas, [points], False, (0, 0, 0), 1, cv2.LINE_AA, shift=4)
    return canvas


#: Column titles of :func:`figure`.
FIGURE_COLUMNS = ("photo (aligned)", "avatar", "before: the paper's lines", "now: part-aware drawing", "sketch of the photo")


def figure(scores: list[PortraitScore], cell: int = 256) -> np.ndarray:
    """Rows of photo | avatar | the paper's drawing | ``draw``'s drawing | the photo's sketch (RGB), titled."""
    gap = np.full((cell, 3, 3), 255, np.uint8)
    rows = []
    for s in scores:
        photo = cv2.cvtColor(cv2.resize(s.images["photo"], (cell, cell)), cv2.COLOR_GRAY2RGB)
        avatar = cv2.cvtColor(cv2.resize(s.images["avatar"], (cell, cell)), cv2.COLOR_GRAY2RGB)
        cells = [photo, avatar] + [_render(s.drawings.get(k, s.drawing if k == "drawing" else None), cell)
                                   for k in ("paper", "drawing", "sketch")]
        row = np.concatenate([part for c in cells for part in (c, gap)][:-1], axis=1)
        cv2.putText(row, s.photo, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (200, 0, 0), 1, cv2.LINE_AA)
        rows += [row, np.full((3, row.shape[1], 3), 255, np.uint8)]
    if not rows:
        return np.full((cell, cell, 3), 255, np.uint8)
    header = np.full((22, rows[0].shape[1], 3), 255, np.uint8)
    for i, title in enumerate(FIGURE_COLUMNS):
        cv2.putText(header, title, (i * (cell + 3) + 4, 15), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
    return np.concatenate([header, *rows[:-1]])


def soften(photo: np.ndarray, side: int, blur: float = 0.8) -> np.ndarray:
    """A soft, low-resolution version of a photo: its longer side taken down to ``side`` pixels, then blurred."""
    scale = side / max(photo.shape[:2])
    small = cv2.resize(photo, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA) if scale < 1 else photo
    return cv2.GaussianBlur(small, (0, 0), blur) if blur > 0 else small


def evaluate_portraits(
    faces: str | os.PathLike,
    out: str | os.PathLike,
    model: str | os.PathLike | None = None,
    avatars: str | os.PathLike | None = None,
    all_people: bool = False,
    rows: int = 8,
    max_avatars: int = 100,
    soft_side: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """The portrait-quality evaluation: write ``portrait.json`` and ``portrait.png`` into ``out``.

    Parameters
    ----------
    faces : path-like
        Folder of face photos; the model's held-out people are used (every person when none
        of them is there, or with ``all_people``). A ``.tem`` beside a photo gives its curves.
    out : path-like
        Output folder.
    model : path-like, optional
        Model or run folder (default: the shipped model).
    avatars : path-like, optional
        Real Avataaars renders not used in training: the style reference and Table 1.
    all_people : bool
        Score every photo in ``faces``, not only held-out people.
    rows : int
        Faces shown in the figure (> 0).
    soft_side : int, optional
        Judge soft, low-resolution photos: each one's longer side taken down to this many
        pixels and blurred (:func:`soften`) before the pipeline sees it.
    progress : callable, optional
        ``progress(done, total)`` per photo.

    Returns
    -------
    dict
        The summary (aggregate, targets, per-face rows, GAN metrics) also written to JSON.
    """
    from robocodraw.evaluation import gan as ev
    from robocodraw.files import write_json
    from robocodraw.images import load_rgb, save_gray
    from robocodraw.style.data import list_images, load_frames, person_id
    from robocodraw.style.inference import default_model_dir, load_generator, photo_to_avatar

    if rows <= 0:
        raise RobocodrawError(f"`rows` must be positive, got {rows}")
    out = Path(out)
    model_dir = Path(model) if model is not None else default_model_dir()
    g_xy = load_generator(model_dir, "xy")
    root = Path(faces)
    test_people = [] if all_people else list(g_xy.info.get("test_people", []))
    by_person = ev.photos_by_person(root, test_people) if test_people else {}
    paths = sorted(p for v in by_person.values() for p in v) if by_person else list_images(root, "face photo")
    scores: list[PortraitScore] = []
    skipped: list[str] = []
    for i, path in enumerate(paths):
        photo = load_rgb(path)
        name = str(path.relative_to(root))
        try:
            curves, kind = photo_feature_curves(path, cv2.cvtColor(photo, cv2.COLOR_RGB2GRAY))
            if soft_side is not None:
                scale = min(1.0, soft_side / max(photo.shape[:2]))
                photo = soften(photo, soft_side)
                curves = {k: v * scale for k, v in curves.items()}
            scores.append(score_portrait(photo, curves, lambda f: photo_to_avatar(f, g_xy), name, kind,
                                         person_id(path, root)))
        except RobocodrawError as error:
            skipped.append(f"{name}: {error}")
        if progress is not None:
            progress(i + 1, len(paths))
    reference = None
    gan: dict = {}
    if avatars is not None:
        avatar_frames = load_frames(list_images(avatars, "avatar")[:max_avatars], 256)
        reference = reference_style(avatar_frames)
        if (model_dir / "g_yx.safetensors").exists() or (model_dir / "checkpoint.json").exists():
            photos = np.stack([s.images["photo"] for s in scores])
            from robocodraw.style.torch_generator import load_torch_generator

            cycles = ev.cycle_losses(load_torch_generator(model_dir, "xy"), load_torch_generator(model_dir, "yx"), photos, avatar_frames)
            gan["cycle_losses"] = asdict(cycles)
    # likeness of the avatar of each person's first photo against their second photo (another
    # expression); both photos are among those just scored, already aligned
    scored_by_person: dict[str, list[PortraitScore]] = {}
    for s in scores:
        scored_by_person.setdefault(s.person, []).append(s)
    pairs = [v[:2] for _, v in sorted(scored_by_person.items()) if len(v) > 1]
    if len(pairs) >= 2:
        others = np.stack([second.images["photo"] for _, second in pairs])
        generated = np.stack([first.images["avatar"] for first, _ in pairs])
        gan["likeness_other_photo"] = asdict(ev.likeness(others, generated))
    summary = aggregate(scores, reference)
    report = {
        "model": str(model_dir),
        "soft_side": soft_side,
        "aggregate": summary,
        "targets": targets(summary),
        "gan": gan,
        "skipped": skipped,
        "faces": [
            {
                "photo": s.photo,
                "landmarks": s.landmarks,
                "features": {k: asdict(v) for k, v in s.features.items()},
                "cleanliness": asdict(s.cleanliness),
                "style": asdict(s.style),
                "readability": {k: {"detected": r.detected, "located": r.located, "score": round(r.score, 4), "nme": round(r.nme, 4)}
                                for k, r in s.readability.items()},
            }
            for s in scores
        ],
    }
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "portrait.json", report)
    picked = np.linspace(0, len(scores) - 1, min(rows, len(scores))).round().astype(int)
    save_gray(out / "portrait.png", figure([scores[i] for i in picked]))
    return report


def format_report(report: dict) -> str:
    """A few lines for the terminal: per-feature coverage / precision, cleanliness, style, targets."""
    a = report["aggregate"]
    lines = [f"{a['faces']} faces; feature coverage mean {a['coverage_mean']:.3f}, F1 mean {a['f1_mean']:.3f}, "
             f"all features >= 50 % covered on {a['all_features_half_covered']:.0%} of faces"]
    lines.append("  " + "  ".join(f"{k} {v['coverage']:.2f}/{v['precision']:.2f}" for k, v in a["features"].items())
                 + "  (coverage/precision)")
    names = {"drawing": "draw (part-aware)", "paper": "the paper's lines", "sketch": "sketch of the photo"}
    for kind, r in a.get("readability", {}).items():
        lines.append(f"  {names[kind]:20s} located {r['located']:.0%}, detected {r['detected']:.0%}, detector score {r['score']:.3f}, "
                     f"landmark error {r['nme']:.3f}, identity {r['identity']:.0%} of {r['identity_probes']} "
                     f"(other photo {r['identity_other_photo']:.0%} of {r['identity_other_probes']}; chance {1 / max(1, r['people']):.0%}), "
                     f"{r['strokes']:.0f} strokes, {r['pen_down_px']:.0f} px")
    c = a["cleanliness"]
    lines.append(f"  strokes {c['strokes']:.1f}, pen-down {c['pen_down_px']:.0f} px, short {c['short_share']:.1%}, wobble {c['wobble']:.3f} rad/px")
    s = a["style"]
    ratios = f" ({s['dark_ratio']:.2f}x / {s['gradient_ratio']:.2f}x of real renders)" if "dark_ratio" in s else ""
    lines.append(f"  avatar dark share {s['dark_share']:.4f}, p99 gradient {s['gradient_p99']:.0f}{ratios}")
    gan = report.get("gan", {})
    if "likeness_other_photo" in gan:
        like = gan["likeness_other_photo"]
        lines.append(f"  likeness against the other photo {like['top1']:.0%} of {like['n']}")
    if "cycle_losses" in gan:
        lines.append("  cycle L1 " + ", ".join(f"{k} {v:.4f}" for k, v in gan["cycle_losses"].items()))
    lines.append("  targets: " + ", ".join(f"{k} {'met' if v['met'] else 'NOT met'}" for k, v in report["targets"].items()))
    return "\n".join(lines)
