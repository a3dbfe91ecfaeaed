"""Estimated drawing time of a default portrait: the part-aware drawing against the paper's line stage.

Each held-out person's first photo goes through ``rcd.draw`` (in memory, the default UR5 board
and motion model: 0.25 m/s, 1.2 m/s²), once as ``draw`` makes it and once with
``DrawConfig(parts=False)``; the estimate splits into drawing, pen-up travel and lifts.

Run: ``.venv/bin/python benchmarks/drawing_time.py [--no-write]``; writes the ``drawing-time``
section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, publish, table  # noqa: E402

FACES = Path(__file__).resolve().parent.parent.parent / "shared/data/faces"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    import robocodraw as rcd
    from robocodraw.pipeline.draw import DrawConfig
    from robocodraw.style.evaluate import photos_by_person
    from robocodraw.style.inference import load_default_model

    start = time.time()
    people = load_default_model().info["test_people"]
    rows: dict[bool, list[tuple[float, int, float]]] = {True: [], False: []}
    for _, paths in sorted(photos_by_person(FACES, people).items()):
        photo = rcd.load_photo(sorted(paths)[0])
        for parts in (True, False):
            summary = rcd.draw(photo, config=DrawConfig(parts=parts)).summary
            rows[parts].append((summary["estimated_drawing_s"]["chosen"], summary["strokes"], summary["plan"]["lifts"]))
    lines = [
        "## Drawing time of a default portrait (`benchmarks/drawing_time.py`)",
        "",
        f"{machine()}, git {git_revision()}, {time.time() - start:.0f} s. The first photo of each of the "
        f"{len(rows[True])} held-out people, UR5 motion model (0.25 m/s, 1.2 m/s²), the default solver; the paper "
        "measured 43.2 s of physical drawing per portrait.",
        "",
        *table(["drawing", "estimated s, mean (min – max)", "strokes", "pen lifts"], [
            f"| {'`draw` (part-aware)' if parts else 'the paper’s line stage (`--paper-lines`)'} | "
            f"{np.mean([r[0] for r in v]):.1f} ({min(r[0] for r in v):.1f} – {max(r[0] for r in v):.1f}) | "
            f"{np.mean([r[1] for r in v]):.1f} | {np.mean([r[2] for r in v]):.1f} |"
            for parts, v in rows.items()
        ]),
    ]
    publish("drawing-time", lines, not args.no_write)


if __name__ == "__main__":
    main()
