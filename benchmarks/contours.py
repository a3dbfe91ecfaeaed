"""Benchmark of the image-to-strokes stage: FDoG, XDoG, stroke extraction, the whole `robocodraw sketch`.

Run: ``.venv/bin/python benchmarks/contours.py`` (writes section "contours" of docs/benchmarks.md).
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import git_revision, machine, write_section  # noqa: E402
from avatar_fixtures import render_avatar  # noqa: E402

from robocodraw.contours import fdog, xdog  # noqa: E402
from robocodraw.pipeline.sketch import sketch_image  # noqa: E402
from robocodraw.strokes import StrokeConfig, coverage, extract_strokes  # noqa: E402

EXAMPLE = ROOT / "src" / "robocodraw" / "data" / "examples" / "avatar.png"
SEEDS = range(12)


def median_time(fn, repeats: int) -> float:
    """Median wall time of ``fn()`` over ``repeats`` runs, after one warm-up run."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def cold_sketch(repeats: int = 3) -> float:
    """Median wall time of a whole ``python -m robocodraw sketch`` process on the example avatar."""
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "robocodraw", "-q", "sketch", str(EXAMPLE), "--out", f"{tmp}/{i}"],
                           check=True)
            times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    header = machine()
    small, large = render_avatar(0, 256), render_avatar(0, 512)
    rng = np.random.default_rng(0)
    noisy = np.clip(small + rng.normal(0, 4, small.shape), 0, 255).astype(np.uint8)
    lines = fdog(small)
    rows = [
        ("FDoG 256² (3 ETF passes μ = 5, 2 iterations)", median_time(lambda: fdog(small), 7), 0.15),
        ("FDoG 512²", median_time(lambda: fdog(large), 3), 0.8),
        ("FDoG 256², noisy copy (every pixel has a tangent: no sparse speed-up)", median_time(lambda: fdog(noisy), 3), None),
        ("XDoG 256²", median_time(lambda: xdog(small), 21), None),
        ("stroke extraction 256² (clean → strokes)", median_time(lambda: extract_strokes(lines), 11), 0.05),
        ("whole `robocodraw sketch` process, cold", cold_sketch(), 3.0),
    ]
    quality, coarse = [], []
    for seed in SEEDS:
        clean, drawing = sketch_image(render_avatar(seed))
        cov = coverage(clean, drawing, 1.5)
        quality.append((seed, len(drawing), drawing.n_points, cov.ink_covered, cov.strokes_on_ink))
        clean, drawing = sketch_image(render_avatar(seed), stroke_config=StrokeConfig(simplify_tolerance=0.5))
        coarse.append((drawing.n_points, coverage(clean, drawing, 1.5).ink_covered))
    body = [
        "## contours",
        "",
        f"Written by `benchmarks/contours.py` at revision {git_revision()}.",
        f"Machine: {header}.",
        "",
        "| step | median time | target |",
        "| --- | --- | --- |",
    ]
    for name, seconds, target in rows:
        verdict = "" if target is None else f"≤ {target:g} s ({'met' if seconds <= target else 'NOT met'})"
        body.append(f"| {name} | {seconds * 1000:.1f} ms | {verdict} |")
    body += [
        "",
        "Quality on py-avataaars avatars (256², FDoG defaults, `tests/avatar_fixtures.py` seeds 0–11): strokes,",
        "waypoints, and the share of contour pixels within 1.5 px of a stroke / of stroke points within 1.5 px of ink.",
        "",
        "| seed | strokes | points | ink covered | strokes on ink |",
        "| --- | --- | --- | --- | --- |",
    ]
    for seed, n, points, ink, on in quality:
        body.append(f"| {seed} | {n} | {points} | {ink:.1%} | {on:.1%} |")
    counts = [q[1] for q in quality]
    inks = [q[3] for q in quality]
    body += ["", f"Strokes {min(counts)}–{max(counts)}; ink covered {min(inks):.1%}–{max(inks):.1%} (mean {statistics.mean(inks):.1%})."]
    fewer = 1 - sum(c[0] for c in coarse) / sum(q[2] for q in quality)
    coarse_inks = [c[1] for c in coarse]
    body += [f"With `--simplify 0.5` (default 0.25): {fewer:.0%} fewer points in all, ink covered "
             f"{min(coarse_inks):.1%}–{max(coarse_inks):.1%} (mean {statistics.mean(coarse_inks):.1%})."]
    path = write_section("contours", "\n".join(body))
    print("\n".join(body))
    print(f"\nwrote {path}")


if __name__ == "__main__":
    main()
