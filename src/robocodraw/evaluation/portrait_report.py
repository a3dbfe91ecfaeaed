"""The portrait evaluation run (``robocodraw eval-portrait``): held-out photos scored by
:mod:`robocodraw.evaluation.portrait`, the quality targets checked, ``portrait.json``, the figure
``portrait.png`` and the terminal report."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import cv2
import numpy as np

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.evaluation.feature_curves import photo_feature_curves
from robocodraw.evaluation.portrait import (
    PortraitScore,
    aggregate,
    reference_style,
    score_portrait,
)

#: Quality targets (coverage and cleanliness; readability and likeness), checked by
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


def _score_photos(paths: list[Path], root: Path, to_avatar, soft_side: int | None,
                  progress: Callable[[int, int], None] | None) -> tuple[list[PortraitScore], list[str]]:
    """Every photo scored (:func:`score_portrait`), and a line for each one that could not be."""
    from robocodraw.images import load_rgb
    from robocodraw.style.data import person_id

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
            scores.append(score_portrait(photo, curves, to_avatar, name, kind, person_id(path, root)))
        except RobocodrawError as error:
            skipped.append(f"{name}: {error}")
        if progress is not None:
            progress(i + 1, len(paths))
    return scores, skipped


def _cycle_losses(model_dir: Path, scores: list[PortraitScore], avatar_frames: np.ndarray) -> dict:
    """Table 1's cycle losses of the model on the scored photos and the reference avatars."""
    from robocodraw.evaluation import gan as ev
    from robocodraw.style.torch_generator import load_torch_generator

    photos = np.stack([s.images["photo"] for s in scores])
    return asdict(ev.cycle_losses(load_torch_generator(model_dir, "xy"), load_torch_generator(model_dir, "yx"), photos, avatar_frames))


def _likeness_other_photo(scores: list[PortraitScore]) -> dict | None:
    """Likeness of the avatar of each person's first photo against their second photo (another
    expression; both among those scored, already aligned); None with fewer than two such people."""
    from robocodraw.evaluation import gan as ev

    by_person: dict[str, list[PortraitScore]] = {}
    for s in scores:
        by_person.setdefault(s.person, []).append(s)
    pairs = [v[:2] for _, v in sorted(by_person.items()) if len(v) > 1]
    if len(pairs) < 2:
        return None
    others = np.stack([second.images["photo"] for _, second in pairs])
    generated = np.stack([first.images["avatar"] for first, _ in pairs])
    return asdict(ev.likeness(others, generated))


def _face_row(s: PortraitScore) -> dict:
    """One face's scores as ``portrait.json`` lists them."""
    return {
        "photo": s.photo,
        "landmarks": s.landmarks,
        "features": {k: asdict(v) for k, v in s.features.items()},
        "cleanliness": asdict(s.cleanliness),
        "style": asdict(s.style),
        "readability": {k: {"detected": r.detected, "located": r.located, "score": round(r.score, 4), "nme": round(r.nme, 4)}
                        for k, r in s.readability.items()},
    }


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
    from robocodraw.images import save_gray
    from robocodraw.style.data import list_images, load_frames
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
    scores, skipped = _score_photos(paths, root, lambda f: photo_to_avatar(f, g_xy), soft_side, progress)
    reference = None
    gan: dict = {}
    if avatars is not None:
        avatar_frames = load_frames(list_images(avatars, "avatar")[:max_avatars], 256)
        reference = reference_style(avatar_frames)
        if (model_dir / "g_yx.safetensors").exists() or (model_dir / "checkpoint.json").exists():
            gan["cycle_losses"] = _cycle_losses(model_dir, scores, avatar_frames)
    like = _likeness_other_photo(scores)
    if like is not None:
        gan["likeness_other_photo"] = like
    summary = aggregate(scores, reference)
    report = {
        "model": str(model_dir),
        "soft_side": soft_side,
        "aggregate": summary,
        "targets": targets(summary),
        "gan": gan,
        "skipped": skipped,
        "faces": [_face_row(s) for s in scores],
    }
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "portrait.json", report)
    save_gray(out / "portrait.png", figure([scores[i] for i in np.linspace(0, len(scores) - 1, min(rows, len(scores))).round().astype(int)]))
    write_sheets(scores, out / "sheets")
    return report


def write_sheets(scores: list[PortraitScore], out: Path, people: int = 10) -> list[Path]:
    """Blind matching sheets (the paper's user study) of up to ``people`` people, one photo each:
    ``sheet-drawing.png`` and ``sheet-sketch.png`` in ``out``, each with its key apart
    (:func:`robocodraw.evaluation.matching.write_matching_sheet`; score answers with ``robocodraw score-sheet``)."""
    from robocodraw.evaluation.matching import write_matching_sheet
    from robocodraw.evaluation.readability import render_drawing

    firsts = list({s.person or s.photo: s for s in reversed(scores)}.values())[::-1][:people]
    if len(firsts) < 2:
        return []
    return [write_matching_sheet(out, f"sheet-{kind}", [render_drawing(s.drawings[kind]) for s in firsts],
                                 [s.images["photo"] for s in firsts], [s.photo for s in firsts], seed=len(kind))[0]
            for kind in ("drawing", "sketch")]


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
