"""Portraits that read as the person: readability, likeness, cleanliness and speed of the part-aware drawing.

Runs ``eval-portrait`` (:func:`robocodraw.evaluation.portrait_report.evaluate_portraits`) on the shipped
model's held-out people, once on the photos as they are and once on soft, low-resolution
versions of them (315 px, blurred), and, with ``--all-people``, on every person of the London
set grouped by the ethnicity its ``info.csv`` records (the GAN was trained on those people, the
face models and the judges were not). Each run judges ``draw``'s drawing, the paper's line stage
and a plain ``sketch`` of the aligned photo, side by side. Then it times the face-structure
models and the whole photo -> strokes path, warm, on one thread.

Run: ``.venv/bin/python benchmarks/portrait.py [--all-people] [--no-write]``; writes the
``portrait`` section of docs/benchmarks.md and docs/images/portraits.png.
"""

from __future__ import annotations

import argparse
import csv
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, publish, table  # noqa: E402

FACES = Path(__file__).resolve().parent.parent.parent / "shared/data/faces"
FIGURE = Path(__file__).resolve().parent.parent / "docs/images/portraits.png"
NAMES = {"drawing": "`draw` (parts + likeness)", "paper": "the paper's lines (before)", "sketch": "`sketch` of the aligned photo"}


def readability_rows(read: dict) -> list[str]:
    rows = []
    for kind in ("drawing", "paper", "sketch"):
        r = read[kind]
        rows.append(f"| {NAMES[kind]} | {r['located']:.0%} | {r['detected']:.0%} | {r['score']:.3f} | {r['nme']:.3f} | "
                    f"{r['identity']:.0%} ({r['identity_probes']}) | {r['identity_rank']:.1f} | "
                    f"{r['identity_other_photo']:.0%} ({r['identity_other_probes']}) | "
                    f"{r['strokes']:.1f} | {r['pen_down_px']:.0f} | {r['short_share']:.1%} |")
    return rows


COLUMNS = ["drawing", "located", "detected", "detector score", "landmark error", "identity (probes)",
           "mean rank of own person", "identity, other photo (probes)", "strokes", "pen-down px", "strokes < 10 px"]


def evaluate(faces: Path, out: Path, **options) -> dict:
    from robocodraw.evaluation.portrait_report import evaluate_portraits

    return evaluate_portraits(faces, out, **options)


def ethnicity_rows(report: dict) -> list[str]:
    """Located / detector score / strokes per ethnicity group of the London set."""
    groups: dict[str, str] = {}
    with open(FACES / "london/info.csv", newline="") as f:
        for row in csv.DictReader(f):
            groups[row["face_id"]] = row["face_eth"]
    by_group: dict[str, dict[str, list]] = {}
    for face in report["faces"]:
        if not face["photo"].startswith("london/"):
            continue
        group = groups.get(Path(face["photo"]).stem.split("_")[0], "unknown")
        cell = by_group.setdefault(group, {"drawing": [], "sketch": [], "paper": []})
        for kind in cell:
            cell[kind].append(face["readability"][kind])
    rows = []
    for group, cell in sorted(by_group.items(), key=lambda kv: -len(kv[1]["drawing"])):
        parts = [f"{np.mean([r['located'] for r in cell[k]]):.0%} / {np.mean([r['score'] for r in cell[k]]):.2f}"
                 for k in ("drawing", "paper", "sketch")]
        rows.append(f"| {group} | {len(cell['drawing'])} | " + " | ".join(parts) + " |")
    return rows


def timings(photos: list[Path]) -> dict[str, float]:
    """Median milliseconds, warm, one thread: face structure (detector + mesh + segmentation) and photo -> strokes."""
    import cv2

    cv2.setNumThreads(1)
    from robocodraw.face import align_face, find_face, person_mask
    from robocodraw.images import load_rgb
    from robocodraw.pipeline.sketch import sketch_likeness
    from robocodraw.style import load_default_model, photo_to_avatar

    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass
    model = load_default_model()
    images = [load_rgb(p) for p in photos]
    stages: dict[str, list[float]] = {"face structure": [], "align": [], "avatar": [], "lines and parts": [], "photo -> strokes": []}
    for rgb in [images[0]] + images:  # the first photo once more, to warm up
        t0 = time.perf_counter()
        find_face(rgb)
        person_mask(cv2.resize(rgb, (256, 256)))
        t1 = time.perf_counter()
        aligned = align_face(rgb)
        t2 = time.perf_counter()
        photo_to_avatar(aligned.image, model)  # timed, though the default drawing no longer makes one
        t3 = time.perf_counter()
        sketch_likeness(aligned)
        t4 = time.perf_counter()
        for key, value in (("face structure", t1 - t0), ("align", t2 - t1), ("avatar", t3 - t2), ("lines and parts", t4 - t3),
                           ("photo -> strokes", (t2 - t1) + (t4 - t3))):
            stages[key].append(1000 * value)
    return {k: float(np.median(v[1:])) for k, v in stages.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--all-people", action="store_true", help="Also judge every person of the London set, by ethnicity.")
    parser.add_argument("--no-write", action="store_true", help="Print only; leave docs/benchmarks.md as it is.")
    args = parser.parse_args()
    start = time.time()
    work = Path(tempfile.mkdtemp(prefix="portrait-bench-"))
    try:
        from robocodraw.style.avatars import make_avatars

        make_avatars(100, work / "avatars", seed=7)  # unseen Avataaars renders: the style reference
        held_out = evaluate(FACES, work / "held-out", avatars=work / "avatars")
        soft = evaluate(FACES, work / "soft", soft_side=315)
        everyone = evaluate(FACES, work / "all", all_people=True) if args.all_people else None
        photos = sorted(FACES.glob("london/neutral/*.jpg"))[:12]
        speed = timings(photos)
        if not args.no_write:
            FIGURE.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(work / "held-out" / "portrait.png", FIGURE)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    a = held_out["aggregate"]
    lines = [
        "## Portraits that read as the person (`benchmarks/portrait.py`)",
        "",
        f"{machine()}, git {git_revision()}, {time.time() - start:.0f} s. "
        "Each drawing's strokes alone (2 px black lines on white, 512²) are shown to dlib's HOG face detector and "
        "68-point model, which the drawing pipeline does not use: *located* = detected and its 68 points within "
        "0.1 inter-ocular distances (mean) of the points the same model finds on the aligned photo; *detector score* = "
        "dlib's SVM margin for that face (-1 when it sees none); *identity* = the drawing's 68 points, Procrustes-aligned, "
        "are nearest to their own person's photo (each person's first photo in the gallery); *other photo* counts only "
        "drawings of a person's second photo (another expression).",
        "",
        f"### {a['faces']} photos of the {a['readability']['drawing']['people']} held-out people (chance of identity "
        f"{1 / a['readability']['drawing']['people']:.0%})",
        "",
        *table(COLUMNS, readability_rows(a["readability"])),
        "",
        f"### The same photos, soft and small (longer side 315 px, Gaussian blur σ 0.8 px): {soft['aggregate']['faces']} photos"
        + (f", {len(soft['skipped'])} without a usable face" if soft["skipped"] else ""),
        "",
        *table(COLUMNS, readability_rows(soft["aggregate"]["readability"])),
        "",
    ]
    if everyone is not None:
        lines += [f"### Every London photo by the ethnicity in `info.csv` ({everyone['aggregate']['faces']} photos; the GAN "
                  "was trained on most of these people, the face models and the judges on none)", "",
                  *table(["group", "photos", "`draw`: located / score", "paper lines", "`sketch`"], ethnicity_rows(everyone)), ""]
    c, s = a["cleanliness"], a["style"]
    lines += [
        "### The issue-9 measures on the held-out photos",
        "",
        f"Feature coverage {a['coverage_mean']:.3f} (" + ", ".join(f"{k} {v['coverage']:.2f}" for k, v in a["features"].items())
        + f"), F1 {a['f1_mean']:.3f}, wobble {c['wobble']:.3f} rad/px; avatar dark share {s['dark_share']:.4f}"
        + (f", {s['dark_ratio']:.2f}× / {s['gradient_ratio']:.2f}× of real Avataaars renders" if "dark_ratio" in s else "") + ".",
        "",
        "### Targets (held-out photos)",
        "",
        *table(["target", "value", "goal", "met"],
               [f"| {k} | {v['value']} | {v['target']} | {'met' if v['met'] else '**NOT met**'} |" for k, v in held_out["targets"].items()]),
        "",
        "### Speed, warm, one thread (median of 12 photos)",
        "",
        *table(["stage", "ms"], [f"| {k} | {v:.0f} |" for k, v in speed.items()]),
        "",
        "*face structure* = MediaPipe's detector and face mesh (one pass, on the detector's crop) on the "
        "photo, and the selfie segmentation at 256²; *photo -> strokes* = align + lines and parts (the default "
        "drawing makes no avatar since 2026-12-22; the avatar row times it all the same).",
    ]
    publish("portrait", lines, not args.no_write)


if __name__ == "__main__":
    main()
