"""Portraits people recognise: beards, hair, glasses and drawing time of ``draw`` against ``sketch`` and the template.

On photos whose attributes were labelled by eye (benchmarks/labels/*.csv: the shipped model's
held-out people and the training people), each aligned photo is drawn three ways: ``draw``'s
default (the part-aware strokes plus the photo's own lines by zone, no avatar), the part-aware
template of before 2026-12-22 (snapped onto the avatar, hairline and strands from it) and a plain
``sketch`` of the aligned photo. It reports:

- beards: the AUC of the ink in the beard zone (the face oval below the nose wings, without the
  lips), bearded against clean-shaven photos;
- hair: the ink inside the hair zone against the sketch's, and the share of hair strokes under 10 px;
- glasses: none of the photos has any, so thin frames are drawn onto each aligned photo (as
  tests/test_likeness.py draws them): frames detected and drawn with them, and without them;
- time: the UR5 estimate of each drawing (default board and motion), mean and worst, and the
  warm photo -> strokes time;
- face recognition: dlib's ResNet descriptor (``pip install face_recognition_models``) picks each
  held-out London person from their other photo, given the drawing, the sketch or the photo;
- blind matching sheets of 2 × 10 held-out people (``draw`` and ``sketch``, keys apart) in --sheets,
  and a figure of held-out people with beards, curls, a bald head and drawn-on glasses
  (docs/images/likeness.png).

Run: ``.venv/bin/python benchmarks/likeness.py [--wild DIR [DIR ...]] [--sheets DIR] [--no-write]``; writes the
``likeness`` section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, publish, table  # noqa: E402

from robocodraw.evaluation.attributes import auc, auc_interval, ink_in, with_glasses  # noqa: E402
from robocodraw.evaluation.readability import render_drawing  # noqa: E402

HERE = Path(__file__).resolve().parent
FACES = HERE.parent.parent / "shared/data/faces"
FIGURE = HERE.parent / "docs/images/likeness.png"
LABELS = {"held-out": HERE / "labels/held-out-attributes.csv", "training": HERE / "labels/training-attributes.csv"}
#: Beards and glasses of the press photos (``PERSON/FILE`` inside a ``--wild`` folder), labelled by eye.
PRESS_LABELS = HERE / "labels/press-attributes.csv"
FIGURE_PEOPLE = ("london/neutral/096_03", "london/neutral/143_03", "canada/020f", "london/neutral/013_03",
                 "london/neutral/061_03", "london/neutral/017_03")
#: The held-out person shown with drawn-on glasses (none of the photos has a pair).
GLASSES_PERSON = "london/neutral/063_03"


def read_labels(path: Path) -> list[dict]:
    with open(path, encoding="utf-8") as handle:
        return list(csv.DictReader(line for line in handle if not line.startswith("#")))


def photo_path(faces: Path, name: str) -> Path:
    return faces / f"{name}.jpg"


def smiling(name: str) -> str:
    """The London set's smiling photo of the person in a neutral one (``london/neutral/NNN_03`` -> ``london/smiling/NNN_08``)."""
    return name.replace("neutral", "smiling").replace("_03", "_08")


def estimate_s(drawing) -> float:
    from robocodraw.planning import DEFAULT_SOLVER, PlanConfig
    from robocodraw.planning.layers import plan_layers
    from robocodraw.robot.board import default_board
    from robocodraw.robot.plan import PlanStrokes
    from robocodraw.robot.program import build_program, estimate_time

    board = default_board()
    plan = plan_layers(drawing, DEFAULT_SOLVER, config=PlanConfig())
    return estimate_time(build_program(PlanStrokes.from_plan(plan), board), board.motion).total_s


def measure(name: str, faces: Path, model) -> dict:
    """One labelled photo's three drawings and their measures."""
    from robocodraw.face import align_face
    from robocodraw.images import load_rgb
    from robocodraw.parts import face_zones
    from robocodraw.pipeline.sketch import sketch_image, sketch_likeness, sketch_portrait
    from robocodraw.strokes.extract import polyline_length
    from robocodraw.style import photo_to_avatar

    face = align_face(load_rgb(photo_path(faces, name)))
    zones = face_zones(face.mesh, face.person)
    start = time.perf_counter()
    _, drawing, likeness = sketch_likeness(face)
    seconds = time.perf_counter() - start
    template = sketch_portrait(photo_to_avatar(face.image, model), face)[1]
    sketch = sketch_image(face.image, source=name)[1]
    hair = [s for s, p in zip(likeness.strokes, likeness.parts) if p.startswith("hair")]
    return {
        "name": name, "face": face, "drawing": drawing, "sketch": sketch, "likeness": likeness, "strokes_s": seconds,
        "beard_ink": {k: ink_in(d.strokes, zones.beard) for k, d in (("draw", drawing), ("template", template), ("sketch", sketch))},
        "hair_ink": {k: ink_in(d.strokes, zones.hair) for k, d in (("draw", drawing), ("template", template), ("sketch", sketch))},
        "hair_short": sum(polyline_length(s) < 10 for s in hair), "hair_strokes": len(hair),
        "estimate_s": estimate_s(drawing),
    }


def glasses_check(face) -> tuple[float, bool]:
    """(the share of the drawn-on frames within 2 px of a glasses stroke, anything taken for glasses without them)."""
    from dataclasses import replace

    from robocodraw.pipeline.sketch import sketch_likeness

    plain = sketch_likeness(face)[2]
    image = with_glasses(face.image, face.mesh)
    worn = sketch_likeness(replace(face, image=image))[2]
    frames = np.abs(image.astype(int) - face.image.astype(int)) > 20
    canvas = np.full(frames.shape, 255, np.uint8)
    for stroke, part in zip(worn.strokes, worn.parts):
        if part == "glasses":
            cv2.polylines(canvas, [np.round(stroke).astype(np.int32)], False, 0, 1)
    near = cv2.distanceTransform(canvas, cv2.DIST_L2, 3) <= 2.0
    return float((near & frames).sum() / max(1, frames.sum())), plain.glasses >= 1 or "glasses" in plain.parts


def glasses_row(row: dict) -> dict:
    """A figure row of a held-out person with thin frames drawn onto the aligned photo."""
    from dataclasses import replace

    from robocodraw.pipeline.sketch import sketch_image, sketch_likeness

    face = replace(row["face"], image=with_glasses(row["face"].image, row["face"].mesh))
    return {"face": face, "drawing": sketch_likeness(face)[1], "sketch": sketch_image(face.image)[1]}


def cross_sheets(held: list[dict], training: list[dict], faces: Path, out: Path) -> list[str]:
    """Blind matching sheets c and d: each London person's neutral photo drawn (``draw``, ``draw`` with the
    template's brows, nose and mouth, ``sketch``), their *smiling* photo below (another photo of them, as in
    the press test): the held-out people first, then training people up to 20."""
    from robocodraw.evaluation.matching import write_matching_sheet
    from robocodraw.face import align_face
    from robocodraw.images import load_rgb
    from robocodraw.parts import LikenessConfig
    from robocodraw.pipeline.sketch import sketch_likeness

    london = [r for r in held + training if r["name"].startswith("london/neutral/")][:20]
    template = LikenessConfig(own_features=False)
    others = [align_face(load_rgb(photo_path(faces, smiling(r["name"])))).image for r in london]
    kinds = {"drawing": [render_drawing(r["drawing"]) for r in london],
             "template": [render_drawing(sketch_likeness(r["face"], likeness_config=template)[1]) for r in london],
             "sketch": [render_drawing(r["sketch"]) for r in london]}
    for group, people in (("c", slice(0, 10)), ("d", slice(10, 20))):
        for kind, drawings in kinds.items():
            write_matching_sheet(out, f"sheet-{group}-{kind}", drawings[people], others[people],
                                 [r["name"] for r in london[people]], seed=sum(map(ord, group + kind)))
    return [f"Cross sheets c and d ({len(london)} London people, {sum(r in held for r in london)} held-out): the drawing of "
            "each neutral photo, their smiling photo below; `draw`, `draw` with the template's brows, nose and mouth "
            f"(sheet-*-template), `sketch`: {out}/sheet-[cd]-*.png."]


def figure(rows: list[dict]) -> np.ndarray:
    from robocodraw.evaluation.matching import _cell

    cells = []
    for r in rows:
        photo = np.asarray(_cell(r["face"].image, 256))
        cells.append(np.hstack([photo, np.asarray(_cell(render_drawing(r["drawing"]), 256)),
                                np.asarray(_cell(render_drawing(r["sketch"]), 256))]))
    return np.vstack(cells)


def _recognition_models():
    """Dlib's 5-point shape model and ResNet face descriptor from the ``face_recognition_models`` package
    (CC0; not a dependency: ``pip install face_recognition_models``), or None."""
    import importlib.util

    spec = importlib.util.find_spec("face_recognition_models")
    if spec is None or not spec.submodule_search_locations:
        return None
    import dlib

    models = Path(list(spec.submodule_search_locations)[0]) / "models"  # found without importing it (it needs pkg_resources)
    return (dlib.shape_predictor(str(models / "shape_predictor_5_face_landmarks.dat")),
            dlib.face_recognition_model_v1(str(models / "dlib_face_recognition_resnet_model_v1.dat")))


def _descriptor(image: np.ndarray, box, models) -> np.ndarray | None:
    """Dlib's 128-d face descriptor of a face in an image (RGB or gray), in ``box`` or the largest face HOG finds."""
    import dlib

    from robocodraw.evaluation.landmarks import dlib_faces

    rgb = np.ascontiguousarray(np.dstack([image] * 3) if image.ndim == 2 else image)
    if box is None:
        faces = dlib_faces(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), 1)
        if not faces:
            return None
        box = max(faces, key=lambda f: f[0][2] * f[0][3])[0]
    x, y, w, h = (int(v) for v in box)
    shape = models[0](rgb, dlib.rectangle(x, y, x + w, y + h))
    return np.asarray(models[1].compute_face_descriptor(rgb, shape))


def recognition(held: list[dict], faces: Path) -> dict[str, tuple[int, int]] | None:
    """How often dlib's face-recognition model picks a held-out person from their *other* photo (the
    smiling one of the London set), given the aligned photo, ``draw``'s drawing or the sketch of the
    neutral one; each probe against the other photos of all these people. None without the models."""
    from robocodraw.evaluation.readability import RENDER_SIZE, photo_reference
    from robocodraw.images import load_rgb

    models = _recognition_models()
    if models is None:
        return None
    people = [r for r in held if r["name"].startswith("london/neutral/") and photo_path(faces, smiling(r["name"])).exists()]
    gallery, probes = [], {"photo": [], "drawing": [], "sketch": []}
    for r in people:
        other = load_rgb(photo_path(faces, smiling(r["name"])))
        reference = photo_reference(r["face"].image)
        if reference is None:
            continue
        found = _descriptor(other, None, models)
        if found is None:
            continue
        gallery.append(found)
        probes["photo"].append(_descriptor(cv2.resize(r["face"].image, (RENDER_SIZE, RENDER_SIZE)), reference[0], models))
        for kind in ("drawing", "sketch"):
            probes[kind].append(_descriptor(render_drawing(r[kind]), reference[0], models))
    if not gallery:
        return None
    bank = np.array(gallery)
    return {kind: (sum(int(np.argmin(np.linalg.norm(bank - d, axis=1)) == i) for i, d in enumerate(ds)), len(ds))
            for kind, ds in probes.items()}


def wild(folder: Path, out: Path, sheet: str = "press") -> list[str]:
    """Press photos of public figures (``folder/PERSON/*.jpg``): drawn or refused, located by dlib on the strokes
    alone, beards and glasses found, drawing time, and dlib's face recognition of each person from their first
    photo given the drawing or the sketch of another; a figure in ``out`` (not in docs: the photos' rights vary)."""
    from PIL import Image

    from robocodraw.errors import RobocodrawError
    from robocodraw.evaluation.readability import photo_reference, readability
    from robocodraw.face import align_face
    from robocodraw.images import load_rgb
    from robocodraw.parts import face_zones
    from robocodraw.pipeline.sketch import sketch_image, sketch_likeness

    models = _recognition_models()
    rows, refused, cells = [], [], []
    for path in sorted(p for p in folder.glob("*/*") if p.suffix.lower() in (".jpg", ".jpeg", ".png")):
        try:
            face = align_face(load_rgb(path))
        except RobocodrawError as exc:
            refused.append(f"{path.parent.name}/{path.name}: {exc}")
            continue
        _, drawing, found = sketch_likeness(face)
        sketch = sketch_image(face.image)[1]
        reference = photo_reference(face.image)
        zones = face_zones(face.mesh, face.person)
        row = {"name": path.name, "person": path.parent.name, "photo": load_rgb(path),
               "beard": "beard" in found.parts, "glasses": "glasses" in found.parts, "beard_score": found.beard,
               "beard_ink": ink_in(drawing.strokes, zones.beard),
               "estimate_s": estimate_s(drawing), "drawing": drawing, "sketch": sketch, "reference": reference}
        for kind, d in (("drawing", drawing), ("sketch", sketch)):
            row[f"{kind}_located"] = reference is not None and readability(d, reference).located
            if models is not None and reference is not None:
                row[f"{kind}_descriptor"] = _descriptor(render_drawing(d), reference[0], models)
        row["aligned"] = face.image
        rows.append(row)
        cells.append(np.hstack([np.asarray(Image.fromarray(face.image).convert("RGB").resize((256, 256))),
                                np.dstack([render_drawing(drawing)[::2, ::2]] * 3), np.dstack([render_drawing(sketch)[::2, ::2]] * 3)]))
    if cells:
        out.mkdir(parents=True, exist_ok=True)
        Image.fromarray(np.vstack(cells)).save(out / ("wild.png" if sheet == "press" else f"wild-{sheet}.png"))
    from robocodraw.evaluation.matching import write_matching_sheet

    by_person: dict[str, list[dict]] = {}
    for r in rows:  # in the folder's order
        by_person.setdefault(r["person"], []).append(r)
    pairs = [(ps[1], ps[0]) for ps in by_person.values() if len(ps) > 1]  # each person's second photo drawn, their first below
    for kind in ("drawing", "sketch") if len(pairs) > 1 else ():
        write_matching_sheet(out, f"sheet-{sheet}-{kind}", [render_drawing(a[kind]) for a, _ in pairs], [b["aligned"] for _, b in pairs],
                             [a["person"] for a, _ in pairs], seed=sum(map(ord, sheet + kind)))
    judged = [r for r in rows if r["reference"] is not None]
    times = [r["estimate_s"] for r in rows]
    bearded = ", ".join(f"{r['person']}/{r['name']}" for r in rows if r["beard"])
    lines = [f"Press photos (`--wild {folder}`, {len(rows) + len(refused)} photos of {len({r['person'] for r in rows})} people): "
             f"drawn {len(rows)}, refused {len(refused)}" + (f" ({'; '.join(refused)})" if refused else "") + "; "
             f"located by dlib on the strokes alone: `draw` {sum(r['drawing_located'] for r in judged)} of {len(judged)}, "
             f"`sketch` {sum(r['sketch_located'] for r in judged)} of {len(judged)}"
             + (f" ({len(rows) - len(judged)} photos on which dlib finds no face are not judged)" if len(rows) > len(judged) else "") + "; "
             f"beard strokes drawn on {bearded or 'none'}; "
             f"glasses on {sum(r['glasses'] for r in rows)}; estimated drawing {np.mean(times):.1f} s mean, {max(times):.1f} s worst."]
    labels = {r["photo"]: r for r in read_labels(PRESS_LABELS)}
    labelled = [(r, labels[f"{r['person']}/{r['name']}"]) for r in rows if f"{r['person']}/{r['name']}" in labels]
    y = [int(label["beard"]) for _, label in labelled]
    if 0 < sum(y) < len(y):
        lines[-1] += (f" Labelled ({len(labelled)} photos, {sum(y)} bearded; benchmarks/labels/press-attributes.csv): "
                      f"beard score AUC {auc(y, [r['beard_score'] for r, _ in labelled]):.2f}, beard-zone ink AUC "
                      f"{auc(y, [r['beard_ink'] for r, _ in labelled]):.2f}; beard strokes on "
                      f"{sum(r['beard'] for r, label in labelled if label['beard'] == '1')} of {sum(y)} bearded and on "
                      f"{sum(r['beard'] for r, label in labelled if label['beard'] == '0')} of {len(y) - sum(y)} shaven")
        worn = [r for r, label in labelled if label["glasses"] == "1"]
        lines[-1] += (f"; glasses drawn on {sum(r['glasses'] for r in worn)} of {len(worn)} with glasses and on "
                      f"{sum(r['glasses'] for r, label in labelled if label['glasses'] == '0')} of {len(labelled) - len(worn)} without.")
    if models is not None:
        first: dict[str, int] = {}  # each person's first photo is the gallery, the others are probes
        for i, r in enumerate(judged):
            first.setdefault(r["person"], i)
        gallery = {p: _descriptor(np.asarray(judged[i]["photo"]), None, models) for p, i in first.items()}
        people = [p for p, d in gallery.items() if d is not None]
        bank = np.array([gallery[p] for p in people])
        for kind in ("drawing", "sketch"):
            probes = [r for i, r in enumerate(judged)
                      if r["person"] in people and i != first[r["person"]] and r.get(f"{kind}_descriptor") is not None]
            hits = sum(people[int(np.argmin(np.linalg.norm(bank - r[f"{kind}_descriptor"], axis=1)))] == r["person"] for r in probes)
            lines[-1] += f" Face recognition from each person's first photo, `{kind}` of another: {hits} of {len(probes)}."
        lines[-1] += f" (chance 1 in {len(people)})."
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--faces", type=Path, default=FACES)
    parser.add_argument("--sheets", type=Path, default=Path("out/likeness-sheets"))
    parser.add_argument("--wild", type=Path, nargs="+", default=[], help="Folders of press photos, one subfolder per person "
                        "in each (a blind sheet each: press, press2, ...).")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    for folder in args.wild:
        if not any(folder.glob("*/*")):
            parser.error(f"--wild {folder}: no photos in it (one subfolder per person, with that person's photos)")
    from PIL import Image

    from robocodraw.evaluation.matching import write_matching_sheet
    from robocodraw.style.inference import load_default_model

    started = time.time()
    model = load_default_model()
    results: dict[str, list[dict]] = {}
    for group, path in LABELS.items():
        results[group] = []
        for row in read_labels(path):
            r = measure(row["photo"], args.faces, model)
            r["beard"] = row["beard"]
            r["hair_label"] = row["hair"]
            results[group].append(r)
            print(f"{group} {row['photo']}: beard {r['likeness'].beard:.2f}, {len(r['drawing'])} strokes, {r['estimate_s']:.1f} s",
                  flush=True)
    lines = [f"Machine: {machine()}; git {git_revision()}; {time.time() - started:.0f} s. Photos: the Face Research Lab "
             "London Set and Young Adult White Faces (see the README's Attribution), labelled by eye "
             "(benchmarks/labels/).", ""]
    rows = []
    for group, rs in results.items():
        labelled = [r for r in rs if r["beard"] in ("0", "1")]
        y = [int(r["beard"]) for r in labelled]
        aucs = {k: auc(y, [r["beard_ink"][k] for r in labelled]) for k in ("draw", "template", "sketch")}
        low, high = auc_interval(y, [r["beard_ink"]["draw"] for r in labelled])
        hair = np.mean([r["hair_ink"]["draw"] for r in rs]) / max(np.mean([r["hair_ink"]["sketch"] for r in rs]), 1e-9)
        hair_template = np.mean([r["hair_ink"]["template"] for r in rs]) / max(np.mean([r["hair_ink"]["sketch"] for r in rs]), 1e-9)
        short = sum(r["hair_short"] for r in rs) / max(1, sum(r["hair_strokes"] for r in rs))
        times = [r["estimate_s"] for r in rs]
        rows.append(f"| {group} ({len(rs)} photos, {sum(y)} bearded of {len(y)} labelled) | {aucs['draw']:.2f} "
                    f"({low:.2f}–{high:.2f}) | "
                    f"{aucs['template']:.2f} | {aucs['sketch']:.2f} | {hair:.2f}× ({hair_template:.2f}×) | {short:.1%} | "
                    f"{np.mean(times):.1f} / {max(times):.1f} s | {np.median([r['strokes_s'] for r in rs]) * 1000:.0f} ms |")
    lines += table(["photos", "beard AUC, `draw` (bootstrap 95 % interval)", "beard AUC, template (before)", "beard AUC, `sketch`",
                    "hair ink vs the sketch's (template)", "hair strokes < 10 px", "estimated drawing, mean / worst",
                    "lines + likeness strokes, median (warm)"], rows)
    held = results["held-out"]
    found = [glasses_check(r["face"]) for r in held]
    lines += ["", f"Glasses (thin frames drawn onto the {len(held)} held-out aligned photos): at least half of the frames drawn "
              f"on {sum(f >= 0.5 for f, _ in found)} of {len(held)} (mean share of the frames drawn {np.mean([f for f, _ in found]):.0%}); "
              f"taken for glasses without them: {sum(w for _, w in found)} of {len(held)}."]
    every = [r for rs in results.values() for r in rs]
    errors = np.array([r["likeness"].estimate_s - r["estimate_s"] for r in every])
    lines += ["", f"The budget's price model (`LikenessConfig` start_s, stroke_s, pixel_s, turn_s) against the UR5 estimate "
              f"of the same {len(every)} drawings: mean error {errors.mean():+.2f} s, mean |error| {np.abs(errors).mean():.2f} s, "
              f"worst {np.abs(errors).max():.2f} s."]
    from robocodraw.parts.attributes import CURLY_COHERENCE

    curls = []
    for group, rs in results.items():
        hair = [r for r in rs if r["hair_label"].strip() in ("curly", "other", "bald")]
        y = [int(r["hair_label"].strip() == "curly") for r in hair]
        coherence = [r["likeness"].hair_coherence for r in hair]
        curls.append(f"{group} AUC {auc(y, [-c for c in coherence]):.2f}, under {CURLY_COHERENCE}: "
                     f"{sum(c < CURLY_COHERENCE for c, t in zip(coherence, y) if t)} of {sum(y)} curly heads and "
                     f"{sum(c < CURLY_COHERENCE for c, t in zip(coherence, y) if not t)} of {len(y) - sum(y)} others")
    lines += ["", "Curls: the hair's coherence (`hair_coherence`, energy-weighted), curly against the rest of the labelled "
              "photos: " + "; ".join(curls) + " (a curly outline also needs hair standing off the skull and darker than the skin)."]
    named = recognition(held, args.faces)
    if named is None:
        lines += ["", "Face recognition: skipped (`pip install face_recognition_models` for dlib's ResNet descriptor)."]
    else:
        everyone = recognition(held + results["training"], args.faces)  # ``draw`` learns from none of them: more probes
        lines += ["", "Face recognition (dlib's ResNet descriptor, which the pipeline never uses): the person picked from "
                  f"their other (smiling) photo among {named['photo'][1]} held-out people of the London set, given "
                  + ", ".join(f"{k} {c} of {n} ({c / n:.0%})" for k, (c, n) in named.items())
                  + f" (chance {1 / named['photo'][1]:.0%}); among all {everyone['photo'][1]} London people labelled here "
                  "(held-out and training: `draw` is tuned on the training labels but learns nothing from their faces), "
                  + ", ".join(f"{k} {c} of {n} ({c / n:.0%})" for k, (c, n) in everyone.items()) + "."]
    for group, people in (("a", held[:10]), ("b", held[10:20])):
        for kind in ("drawing", "sketch"):
            write_matching_sheet(args.sheets, f"sheet-{group}-{kind}", [render_drawing(r[kind]) for r in people],
                                 [r["face"].image for r in people], [r["name"] for r in people],
                                 seed=sum(map(ord, group + kind)))
    lines += ["", f"Blind matching sheets of held-out people (a: the first 10, b: the next 10), `draw` and `sketch`: "
              f"{args.sheets}/sheet-*.png, keys in *-key.json (score an answer file with `robocodraw score-sheet KEY ANSWERS`)."]
    lines += ["", *cross_sheets(held, results["training"], args.faces, args.sheets)]
    for number, folder in enumerate(args.wild, 1):
        lines += ["", *wild(folder, args.sheets, "press" if number == 1 else f"press{number}")]
    chosen = [next(r for r in held if r["name"] == name) for name in FIGURE_PEOPLE if any(r["name"] == name for r in held)]
    chosen.append(glasses_row(next(r for r in held if r["name"] == GLASSES_PERSON)))
    if not args.no_write:
        FIGURE.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(figure(chosen)).save(FIGURE)
    publish("likeness", ["## Portraits people recognise (`benchmarks/likeness.py`)", "", *lines], not args.no_write)


if __name__ == "__main__":
    main()
