"""Choosing the line stage on avatars: feature coverage, precision and cleanliness per setting.

The avatars of the held-out photos are computed once with a model; each line-stage setting
(FDoG, centre lines, stroke smoothing, fragment handling) then draws them and is scored by the
portrait evaluation (:mod:`robocodraw.evaluation.portrait`).

Run: ``.venv/bin/python benchmarks/portrait_lines.py [--model DIR] [--faces N]``; writes the
``portrait-lines`` section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, publish, table  # noqa: E402

from robocodraw.contours import CentreLineConfig, FDoGConfig  # noqa: E402
from robocodraw.evaluation import feature_curves as fc  # noqa: E402
from robocodraw.evaluation import gan as ev  # noqa: E402
from robocodraw.evaluation import portrait as pq  # noqa: E402
from robocodraw.face import align_face  # noqa: E402
from robocodraw.images import load_rgb  # noqa: E402
from robocodraw.pipeline.sketch import avatar_fdog_config, avatar_short_stroke_config, sketch_image  # noqa: E402
from robocodraw.strokes import ShortStrokeConfig, StrokeConfig  # noqa: E402
from robocodraw.style.inference import AvatarPostProcessing, default_model_dir, load_generator, photo_to_avatar  # noqa: E402

FACES = Path(__file__).resolve().parent.parent.parent / "shared/data/faces"


def variants() -> dict[str, tuple[FDoGConfig, CentreLineConfig, StrokeConfig, ShortStrokeConfig | None]]:
    """The settings compared, by name; the first is the line stage before the portrait work."""
    kang, fdog, centre, strokes, short = FDoGConfig(), avatar_fdog_config(), CentreLineConfig(), StrokeConfig(), avatar_short_stroke_config()
    off = CentreLineConfig(max_width=0)
    old = dataclasses.replace(strokes, smoothing=0.0, join_distance=1.5, fragment_length=0.0, bridge_distance=0.0)
    smooth = dataclasses.replace(old, smoothing=strokes.smoothing, join_distance=strokes.join_distance)
    rho995 = dataclasses.replace(fdog, rho=0.995)
    return {
        "before (FDoG rho 0.99, no centre lines, no smoothing)": (kang, off, old, None),
        f"+ centre lines (<= {centre.max_width} px)": (kang, centre, old, None),
        "+ smoothing sigma 1.5, join 3 px": (kang, centre, smooth, None),
        "+ fragments merged, gaps bridged": (kang, centre, strokes, None),
        "+ FDoG rho 0.995": (rho995, centre, strokes, None),
        "+ short strokes pruned (< 12 px unless a clear facial detail)": (rho995, centre, strokes, short),
        "+ FDoG rho 0.997 (default now)": (fdog, centre, strokes, short),
        "default, FDoG rho 0.996": (dataclasses.replace(fdog, rho=0.996), centre, strokes, short),
        "default, prune below 10 px": (fdog, centre, strokes, dataclasses.replace(short, min_length=10.0)),
        "default, prune below 15 px": (fdog, centre, strokes, dataclasses.replace(short, min_length=15.0)),
        "default, short strokes kept only if 45 grey levels of contrast": (fdog, centre, strokes, dataclasses.replace(short, min_contrast=45.0)),
        "default, no short-stroke pruning": (fdog, centre, strokes, None),
        "default, centre lines <= 4 px": (fdog, dataclasses.replace(centre, max_width=4), strokes, short),
        "default, no centre lines": (fdog, off, strokes, short),
        "default, FDoG sigma_c 1.2": (dataclasses.replace(fdog, sigma_c=1.2), centre, strokes, short),
        "default, FDoG tau 0.8": (dataclasses.replace(fdog, tau=0.8), centre, strokes, short),
        "default, no smoothing": (fdog, centre, dataclasses.replace(strokes, smoothing=0.0), short),
    }


def draw(avatar: np.ndarray, fdog: FDoGConfig, centre: CentreLineConfig, strokes: StrokeConfig, short: ShortStrokeConfig | None):
    return sketch_image(avatar, fdog_config=fdog, centre_config=centre, stroke_config=strokes, short_config=short,
                        source="the avatar")[1]


#: Avatar finishing settings compared (``AvatarPostProcessing`` fields), with the default line stage.
FINISHING = {
    "before: unsharp 0.5, not flattened": {"sharpen": 0.5, "flatten": False, "flatten_face_skin": False},
    "unsharp 0.8, not flattened": {"flatten": False, "flatten_face_skin": False},
    "unsharp 0.8, surroundings flattened (2026-12-16 default)": {"flatten_face_skin": False},
    "unsharp 0.8, surroundings and skin flattened (default now)": {},
    "unsharp 1.0, surroundings and skin flattened": {"sharpen": 1.0},
}


def held_out_cases(model, n_faces: int) -> list[tuple[dict[str, np.ndarray], np.ndarray]]:
    """(feature curves in the avatar frame, aligned face) of up to ``n_faces`` photos of the model's
    held-out people."""
    by_person = ev.photos_by_person(FACES, list(model.info.get("test_people", [])))
    paths = sorted(p for v in by_person.values() for p in v)[:n_faces]
    cases = []
    for path in paths:
        photo = load_rgb(path)
        try:
            curves, _ = fc.photo_feature_curves(path, cv2.cvtColor(photo, cv2.COLOR_RGB2GRAY))
            aligned = align_face(photo)
        except Exception as error:  # a face the detector misses is reported, not fatal
            print(f"skipped {path.name}: {error}")
            continue
        cases.append(({k: aligned.to_frame(v) for k, v in curves.items()}, aligned.image))
    return cases


def score_all(cases, avatars, config) -> dict:
    """Portrait-evaluation aggregate of one line-stage setting over all cases."""
    scores = []
    for (curves, _), avatar in zip(cases, avatars):
        drawing = draw(avatar, *config)
        scores.append(pq.PortraitScore("", "", pq.feature_scores(curves, drawing), pq.cleanliness(drawing), pq.avatar_style(avatar)))
    return scores


def reference_renders(n: int = 100, seed: int = 7) -> pq.AvatarStyle:
    """Style of ``n`` real Avataaars renders (``make-avatars --n 100 --seed 7``, used in no training)."""
    import tempfile

    from robocodraw.images import load_gray
    from robocodraw.style.avatars import make_avatars

    with tempfile.TemporaryDirectory() as folder:
        return pq.reference_style(np.stack([load_gray(p) for p in make_avatars(n, folder, seed=seed)]))


def model_and_cases(description: str):
    """The command line (``--model``, ``--faces``, ``--no-write``), the model and its held-out cases."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--model", type=Path, default=default_model_dir())
    parser.add_argument("--faces", type=int, default=41, help="held-out photos to use (at most)")
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args()
    model = load_generator(args.model)
    return args, model, held_out_cases(model, args.faces)


def main() -> None:
    args, model, cases = model_and_cases(__doc__.splitlines()[0])
    avatars = [photo_to_avatar(frame, model) for _, frame in cases]
    rows = []
    for name, config in variants().items():
        start = time.perf_counter()
        a = pq.aggregate(score_all(cases, avatars, config), None)
        c = a["cleanliness"]
        rows.append(
            f"| {name} | {a['coverage_mean']:.3f} | {a['features']['jaw']['coverage']:.3f} | {a['all_features_half_covered']:.0%} "
            f"| {a['f1_mean']:.3f} | {c['strokes']:.0f} | {c['short_share']:.1%} | {c['wobble']:.3f} | {c['pen_down_px']:.0f} "
            f"| {(time.perf_counter() - start) / len(cases) * 1000:.0f} |"
        )
        print(rows[-1], flush=True)
    reference = reference_renders()
    default = variants()["+ FDoG rho 0.997 (default now)"]
    finishing_rows = []
    for name, options in FINISHING.items():
        post = AvatarPostProcessing(**options)
        finished = [photo_to_avatar(frame, model, post=post) for _, frame in cases]
        a = pq.aggregate(score_all(cases, finished, default), reference)
        c, st = a["cleanliness"], a["style"]
        finishing_rows.append(
            f"| {name} | {a['coverage_mean']:.3f} | {a['f1_mean']:.3f} | {c['strokes']:.0f} | {c['short_share']:.1%} "
            f"| {c['pen_down_px']:.0f} | {st['dark_ratio']:.2f}× | {st['gradient_ratio']:.3f}× |"
        )
        print(finishing_rows[-1], flush=True)
    lines = [
        f"Line-stage settings on the avatars of {len(cases)} held-out photos, model `{args.model.name}` "
        f"({model.info.get('steps', '?')} steps; avatars as `photo_to_avatar` makes them by default); "
        f"machine: {machine()}; revision {git_revision()}.",
        "Rerun: `.venv/bin/python benchmarks/portrait_lines.py --model MODEL`.",
        "",
        *table(["setting", "coverage", "jaw", "all 8 ≥ 50 %", "F1", "strokes", "short", "wobble rad/px", "pen-down px",
                "ms/face"], rows),
        "",
        "Avatar finishing (`photo_to_avatar` options), default line stage; style as ratios to the median of 100 real "
        "Avataaars renders (`make-avatars --n 100 --seed 7`):",
        "",
        *table(["finishing", "coverage", "F1", "strokes", "short", "pen-down px", "dark share", "p99 gradient"],
               finishing_rows),
    ]
    publish("portrait-lines", lines, not args.no_write)


if __name__ == "__main__":
    main()
