"""The tuning set of the part-aware drawing: dlib's judgement of drawing settings on training people.

Settings of :class:`robocodraw.parts.PartsConfig` (and the sketch's missed-ink strokes) are chosen
here, on the first 120 people of ``../shared/data/faces`` (sorted by id) that the shipped model does
not hold out (all 118 there are), so that the held-out people of ``benchmarks/portrait.py`` judge them untouched. Each
drawing's strokes alone are judged as ``eval-portrait`` judges them
(:func:`robocodraw.evaluation.readability.readability`: dlib's HOG detector and 68-point model,
which the drawing does not use): located, detector score, landmark error and identity (the
drawing's 68 points nearest, Procrustes-aligned, to their own person's first photo) with the mean
rank of the own person (how many others lie nearer: steadier than the top-1 share).

A reference row draws dlib's own 68 points of each photo (the gallery's points) as clean lines, in
the drawing's line style: what a line drawing of exactly the judge's geometry scores.

Run: ``.venv/bin/python benchmarks/portrait_tuning.py``; prints a table (about 6 minutes).
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, table  # noqa: E402

FACES = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "faces"
PEOPLE = 120
#: dlib's 68 points as curves: jaw, brows, nose bridge, nose base (open); eyes and lips (closed).
DLIB_CURVES = ((range(0, 17), False), (range(17, 22), False), (range(22, 27), False), (range(27, 31), False),
               (range(31, 36), False), (range(36, 42), True), (range(42, 48), True), (range(48, 60), True),
               (range(60, 68), True))


def tuning_photos() -> list[tuple[str, int, object, np.ndarray, tuple]]:
    """(person, photo index, aligned face, avatar, dlib's reference on the aligned photo) of the tuning people."""
    from robocodraw.evaluation.gan import photos_by_person
    from robocodraw.evaluation.readability import photo_reference
    from robocodraw.face import align_face
    from robocodraw.images import load_rgb
    from robocodraw.style import load_default_model, photo_to_avatar

    model = load_default_model()
    held_out = set(model.info["test_people"])
    everyone = photos_by_person(FACES, [])
    people = [p for p in sorted(everyone) if p not in held_out][:PEOPLE]
    rows = []
    for person in people:
        for index, path in enumerate(sorted(everyone[person])):
            aligned = align_face(load_rgb(path))
            reference = photo_reference(aligned.image)
            if reference is not None:
                rows.append((person, index, aligned, photo_to_avatar(aligned.image, model), reference))
    return rows


def dlib_points_drawing(reference: tuple) -> object:
    """The 68 points dlib finds on the aligned photo (render scale), drawn as clean curves in the 256² frame."""
    from robocodraw.drawing import Drawing
    from robocodraw.evaluation.readability import RENDER_SIZE

    points = np.asarray(reference[1], np.float64) * 256 / RENDER_SIZE
    drawing = Drawing(256, 256)
    for indices, closed in DLIB_CURVES:
        curve = points[list(indices)]
        drawing.strokes.append(np.vstack([curve, curve[:1]]) if closed else curve)
        drawing.layers.append(1)
    return drawing


def judge(photos, make_drawing) -> str:
    """One table row's figures for a way of drawing ``(aligned, avatar, reference) -> Drawing``."""
    from robocodraw.evaluation.readability import identity_ranks, readability

    judged = [readability(make_drawing(aligned, avatar, reference), reference) for _, _, aligned, avatar, reference in photos]
    gallery = {person: reference[1] for person, index, _, _, reference in photos if index == 0}
    ranks = identity_ranks([r.landmarks for r in judged], [p[0] for p in photos], gallery)
    return (f"{np.mean([r.located for r in judged]):.0%} | {np.mean([r.score for r in judged]):.3f} | "
            f"{np.mean([r.nme for r in judged]):.4f} | {np.mean(ranks == 0):.0%} | {ranks.mean():.1f}")


def main() -> None:
    from robocodraw.contours import CentreLineConfig
    from robocodraw.parts import PartsConfig
    from robocodraw.pipeline.sketch import sketch_image, sketch_portrait

    start = time.time()
    photos = tuning_photos()
    defaults = PartsConfig()
    ways = {
        "`draw` (defaults)": defaults,
        "`draw`, no hairline": replace(defaults, hairline=False),
        "`draw`, no curve over the nose tip (before 2026-12-22)": replace(defaults, nose_tip=False),
        "`draw`, snap 2 px / 3.5 px (before 2026-12-20)": replace(defaults, feature_snap=2.0, outline_snap=3.5),
    }
    rows = [f"| {name} | {judge(photos, lambda a, av, _, c=config: sketch_portrait(av, a, parts_config=c)[1])} |"
            for name, config in ways.items()]
    rows += [f"| `sketch` of the aligned photo{label} | {judge(photos, lambda a, av, _, c=centre: sketch_image(a.image, centre_config=c)[1])} |"
             for label, centre in (("", CentreLineConfig()), (", no missed-ink strokes", CentreLineConfig(missed_area=0)))]
    rows.append(f"| dlib's own 68 points of the photo, drawn as lines (reference) | {judge(photos, lambda a, av, ref: dlib_points_drawing(ref))} |")
    print(f"{machine()}, git {git_revision()}, {time.time() - start:.0f} s; {len(photos)} photos of "
          f"{len({p[0] for p in photos})} training people (chance of identity {1 / max(1, len({p[0] for p in photos})):.1%}, "
          f"chance mean rank {(len({p[0] for p in photos}) - 1) / 2:.1f}).\n")
    print("\n".join(table(["drawing", "located", "detector score", "landmark error", "identity", "mean rank of own person"], rows)))


if __name__ == "__main__":
    main()
