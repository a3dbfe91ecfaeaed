"""Choosing the line stage on avatars: feature coverage, precision and cleanliness per setting.

The avatars of the held-out photos are computed once with a model; each line-stage setting
(FDoG, centre lines, stroke smoothing, fragment handling) then draws them and is scored by the
portrait evaluation (:mod:`robocodraw.pipeline.portrait`).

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
from _report import git_revision, machine, write_section  # noqa: E402

from robocodraw.contours import CentreLineConfig, FDoGConfig  # noqa: E402
from robocodraw.images import load_rgb  # noqa: E402
from robocodraw.pipeline import portrait as pq  # noqa: E402
from robocodraw.pipeline.sketch import avatar_fdog_config, sketch_image  # noqa: E402
from robocodraw.strokes import StrokeConfig  # noqa: E402
from robocodraw.style import align_face  # noqa: E402
from robocodraw.style import evaluate as ev  # noqa: E402
from robocodraw.style.inference import default_model_dir, load_generator, photo_to_avatar  # noqa: E402

FACES = Path(__file__).resolve().parent.parent.parent / "shared/data/faces"


def variants() -> dict[str, tuple[FDoGConfig, CentreLineConfig, StrokeConfig]]:
    """The settings compared, by name; the first is the line stage before the portrait work."""
    kang, fdog, centre, strokes = FDoGConfig(), avatar_fdog_config(), CentreLineConfig(), StrokeConfig()
    off = CentreLineConfig(max_width=0)
    old = dataclasses.replace(strokes, smoothing=0.0, join_distance=1.5, fragment_length=0.0, bridge_distance=0.0)
    smooth = dataclasses.replace(old, smoothing=strokes.smoothing, join_distance=strokes.join_distance)
    return {
        "before (FDoG rho 0.99, no centre lines, no smoothing)": (kang, off, old),
        "+ centre lines (<= 4 px)": (kang, centre, old),
        "+ smoothing sigma 1.5, join 3 px": (kang, centre, smooth),
        "+ fragments merged, gaps bridged": (kang, centre, strokes),
        "+ FDoG rho 0.995 (default now)": (fdog, centre, strokes),
        "default, centre lines <= 3 px": (fdog, dataclasses.replace(centre, max_width=3), strokes),
        "default, no centre lines": (fdog, off, strokes),
        "default, FDoG sigma_c 1.2": (dataclasses.replace(fdog, sigma_c=1.2), centre, strokes),
        "default, FDoG tau 0.8": (dataclasses.replace(fdog, tau=0.8), centre, strokes),
        "default, FDoG 1 iteration": (dataclasses.replace(fdog, iterations=1), centre, strokes),
        "default, no smoothing": (fdog, centre, dataclasses.replace(strokes, smoothing=0.0)),
        "default, min length 10 px": (fdog, centre, dataclasses.replace(strokes, min_length=10.0)),
    }


def draw(avatar: np.ndarray, fdog: FDoGConfig, centre: CentreLineConfig, strokes: StrokeConfig):
    return sketch_image(avatar, fdog_config=fdog, centre_config=centre, stroke_config=strokes, source="the avatar")[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=default_model_dir())
    parser.add_argument("--faces", type=int, default=41, help="held-out photos to use (at most)")
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args()
    model = load_generator(args.model)
    by_person = ev.photos_by_person(FACES, list(model.info.get("test_people", [])))
    paths = sorted(p for v in by_person.values() for p in v)[: args.faces]
    cases = []
    for path in paths:
        photo = load_rgb(path)
        try:
            curves, _ = pq.photo_feature_curves(path, cv2.cvtColor(photo, cv2.COLOR_RGB2GRAY))
            aligned = align_face(photo)
        except Exception as error:  # a face the detector misses is reported, not fatal
            print(f"skipped {path.name}: {error}")
            continue
        frame_curves = {k: aligned.to_frame(v) for k, v in curves.items()}
        cases.append((frame_curves, photo_to_avatar(aligned.image, model)))
    rows = []
    for name, (fdog, centre, strokes) in variants().items():
        start = time.perf_counter()
        scores = []
        for curves, avatar in cases:
            drawing = draw(avatar, fdog, centre, strokes)
            scores.append(pq.PortraitScore("", "", pq.feature_scores(curves, drawing), pq.cleanliness(drawing), pq.avatar_style(avatar)))
        a = pq.aggregate(scores, None)
        c = a["cleanliness"]
        rows.append(
            f"| {name} | {a['coverage_mean']:.3f} | {a['features']['jaw']['coverage']:.3f} | {a['all_features_half_covered']:.0%} "
            f"| {a['f1_mean']:.3f} | {c['strokes']:.0f} | {c['short_share']:.1%} | {c['wobble']:.3f} | {c['pen_down_px']:.0f} "
            f"| {(time.perf_counter() - start) / len(cases) * 1000:.0f} |"
        )
        print(rows[-1], flush=True)
    lines = [
        f"Line-stage settings on the avatars of {len(cases)} held-out photos, model `{args.model.name}` "
        f"({model.info.get('steps', '?')} steps); machine: {machine()}; revision {git_revision()}.",
        "Rerun: `.venv/bin/python benchmarks/portrait_lines.py --model MODEL`.",
        "",
        "| setting | coverage | jaw | all 8 ≥ 50 % | F1 | strokes | short | wobble rad/px | pen-down px | ms/face |",
        "|---|---|---|---|---|---|---|---|---|---|",
        *rows,
    ]
    if not args.no_write:
        write_section("portrait-lines", "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
