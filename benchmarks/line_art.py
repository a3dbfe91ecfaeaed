"""Line art traced once: ``sketch`` of thin-line drawings, with and without centre lines.

Each drawing (``tests/line_art_fixtures.py``, seeds 0–19) holds four wavy lines and a circle, each a dark
line 3 px wide, anti-aliased, crossing and touching at random; the same lines are also drawn with
OpenCV's ``polylines`` (thickness 3, anti-aliased), which makes them about 5 px wide. ``sketch_image``
(what ``robocodraw sketch`` runs) traces each; *ink covered* = the share of ink pixels (darker than
mid-grey) within half the line's width plus half a pixel of a stroke (2 px, 3 px) and within 1.5 px
(the avatar figure's tolerance); *off the ink* = the share of stroke length farther than 1 px from any ink pixel;
*length* = stroke length over the lines' true centre length (1: each line drawn once, 2: an
outline on each side). *Outlines* turns the centre lines off (``CentreLineConfig(max_width=0)``),
which is what every line got before the centre lines were found at half darkness.

Run: ``.venv/bin/python benchmarks/line_art.py [--no-write]``; writes the ``line-art`` section of
docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, publish, table  # noqa: E402
from line_art_fixtures import centre_length, line_art  # noqa: E402

SEEDS = range(20)


def measure(seed: int, centre: bool, opencv: bool) -> dict[str, float]:
    """The four figures of one drawing."""
    from robocodraw.contours import CentreLineConfig
    from robocodraw.pipeline.sketch import sketch_image
    from robocodraw.strokes.metrics import coverage

    image, centres = line_art(seed, opencv=opencv)
    ink = image < 128
    _, drawing = sketch_image(image, centre_config=None if centre else CentreLineConfig(max_width=0))
    length = sum(float(np.linalg.norm(np.diff(s, axis=0), axis=1).sum()) for s in drawing.strokes)
    return {
        "covered": coverage(ink, drawing, 3.0 if opencv else 2.0).ink_covered,
        "covered_15": coverage(ink, drawing, 1.5).ink_covered,
        "off_ink": 1.0 - coverage(ink, drawing, 1.0).strokes_on_ink,
        "length": length / centre_length(centres),
        "strokes": len(drawing),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    start = time.time()
    rows = {(opencv, centre): [measure(seed, centre, opencv) for seed in SEEDS] for opencv in (False, True) for centre in (True, False)}

    def stat(values: list[float], pct: bool = True) -> str:
        fmt = (lambda v: f"{v:.1%}") if pct else (lambda v: f"{v:.2f}")
        return f"{fmt(np.mean(values))} ({fmt(min(values))} – {fmt(max(values))})"

    body = []
    for (opencv, centre), runs in rows.items():
        col = {k: [r[k] for r in runs] for k in runs[0]}
        body.append(f"| {'OpenCV, ≈ 5 px' if opencv else '3 px'} | {'`sketch` (centre lines)' if centre else 'outlines (centre lines off)'} | "
                    f"{np.mean(col['strokes']):.1f} | {stat(col['covered'])} | {stat(col['covered_15'])} | {stat(col['off_ink'])} | "
                    f"{stat(col['length'], False)} |")
    verdicts = []
    for opencv in (False, True):
        now = {k: np.mean([r[k] for r in rows[opencv, True]]) for k in rows[opencv, True][0]}
        met = now["covered"] >= 0.99 and now["off_ink"] <= 0.01 and max(r["length"] for r in rows[opencv, True]) <= 1.1
        verdicts.append(f"{'OpenCV lines' if opencv else '3 px lines'} {'met' if met else '**not met**'}")
    lines = [
        "## Line art traced once (`benchmarks/line_art.py`)",
        "",
        f"{machine()}, git {git_revision()}, {time.time() - start:.0f} s. {len(SEEDS)} synthetic drawings of dark lines "
        "3 px wide (`tests/line_art_fixtures.py`); mean (min – max).",
        "",
        *table(["lines", "tracing", "strokes", "ink covered (2 px / 3 px)", "ink covered (1.5 px)", "stroke length off the ink",
                "length / centre length"], body),
        "",
        f"Target (≥ 99 % of the ink covered, ≤ 1 % of the stroke length off it, each line drawn once, on the mean): "
        f"{'; '.join(verdicts)}. Where two lines run together into one wider band, its centre line misses the "
        "band's sides; those pieces are traced as strokes of their own (`CentreLineConfig.missed_area`). The OpenCV "
        "drawings lose most where three or more lines cross in one solid blob, which is drawn round, not filled.",
    ]
    publish("line-art", lines, not args.no_write)


if __name__ == "__main__":
    main()
