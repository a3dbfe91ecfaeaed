"""What the portrait evaluation's F1 gives for drawings of known quality, next to the avatars'.

The per-feature F1 of :mod:`robocodraw.evaluation.portrait` is the harmonic mean of coverage (the
share of a landmark curve with a stroke within 5 px) and precision (the share of stroke length
near the feature, within 10 px, that lies within 5 px of it). This script scores, on the same
held-out faces as ``benchmarks/portrait_lines.py``:

- the landmark curves themselves, moved by a few pixels in random directions, and with a moved
  copy beside them (how strict 5 px is, and what a doubled line costs);
- the aligned photo itself through the avatar line stage and through Kang's FDoG settings (a
  line drawing with every edge of the real face in its true place);
- the avatars of a model through the avatar line stage (what ``robocodraw draw`` does).

Run: ``.venv/bin/python benchmarks/portrait_f1_references.py [--model DIR]``; writes the
``portrait-f1-references`` section of docs/benchmarks.md.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, publish, table  # noqa: E402
from portrait_lines import model_and_cases  # noqa: E402

from robocodraw.contours import FDoGConfig  # noqa: E402
from robocodraw.drawing import Drawing  # noqa: E402
from robocodraw.evaluation import portrait as pq  # noqa: E402
from robocodraw.pipeline.sketch import sketch_avatar, sketch_image  # noqa: E402
from robocodraw.style.inference import photo_to_avatar  # noqa: E402


def moved_curves(curves: dict[str, np.ndarray], distance: float, rng: np.random.Generator, doubled: bool = False,
                 size: int = 256) -> Drawing:
    """The feature curves as strokes, each moved ``distance`` px in a random direction; with
    ``doubled``, the curves in place and the moved copies (a doubled line)."""
    strokes = []
    for curve in curves.values():
        if len(curve) < 2:
            continue
        angle = rng.uniform(0.0, 2 * np.pi)
        moved = curve + distance * np.array([np.cos(angle), np.sin(angle)])
        strokes += [curve, moved] if doubled else [moved]
    return Drawing(size, size, strokes)


def summary(cases, drawings: list[Drawing]) -> dict:
    """Coverage, precision and F1 over all features of all faces."""
    rows = [r for (curves, _), d in zip(cases, drawings) for r in pq.feature_scores(curves, d).values()]
    return {key: float(np.mean([getattr(r, key) for r in rows])) for key in ("coverage", "precision", "f1")}


def main() -> None:
    args, model, cases = model_and_cases(__doc__.splitlines()[0])
    rng = np.random.default_rng(0)
    references = {
        "landmark curves": [moved_curves(c, 0.0, rng) for c, _ in cases],
        **{f"landmark curves, each moved {d:g} px in a random direction": [moved_curves(c, d, rng) for c, _ in cases]
           for d in (3.0, 4.0, 5.0, 6.0, 8.0)},
        **{f"landmark curves and a copy {d:g} px away (a doubled line)": [moved_curves(c, d, rng, doubled=True) for c, _ in cases]
           for d in (4.0, 6.0, 8.0)},
        "aligned photo, avatar line stage": [sketch_avatar(frame)[1] for _, frame in cases],
        "aligned photo, Kang's FDoG (rho 0.99)": [sketch_image(frame, fdog_config=FDoGConfig())[1] for _, frame in cases],
        f"avatars of `{args.model.name}`, avatar line stage (`robocodraw draw`)": [
            sketch_avatar(photo_to_avatar(frame, model))[1] for _, frame in cases
        ],
    }
    rows = []
    for name, drawings in references.items():
        s = summary(cases, drawings)
        rows.append(f"| {name} | {s['coverage']:.3f} | {s['precision']:.3f} | {s['f1']:.3f} |")
        print(rows[-1], flush=True)
    lines = [
        f"Per-feature coverage, precision and F1 (means over the 8 features of {len(cases)} held-out photos) of "
        f"reference drawings; machine: {machine()}; revision {git_revision()}.",
        "Rerun: `.venv/bin/python benchmarks/portrait_f1_references.py [--model MODEL]`.",
        "",
        *table(["drawing", "coverage", "precision", "F1"], rows),
    ]
    publish("portrait-f1-references", lines, not args.no_write)


if __name__ == "__main__":
    main()
