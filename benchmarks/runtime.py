"""A lean runtime: the base install's size and what it holds, cold and warm timings of the commands.

Builds a fresh virtual environment with ``pip install .`` (the base install, as a user would from a
clone; PyPI's index, no extras), measures its site-packages, checks that no torch, numba, llvmlite
or nvidia package is in it and that ``pip check`` is clean, then times there: a cold
``robocodraw draw PHOTO --out DIR`` (the simulator), a cold ``robocodraw avatar``, ``robocodraw
serve`` until its page answers, and ``rcd.draw(photo)`` warm in one process.

Run: ``.venv/bin/python benchmarks/runtime.py [--repeats 5] [--venv DIR] [--no-write]``; writes the
``runtime`` section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, publish, table  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
PHOTO = REPO / "src/robocodraw/data/examples/photo.jpg"
HEAVY = ("torch", "numba", "llvmlite", "nvidia", "dlib", "tensorboard")


def site_packages(venv: Path) -> Path:
    return next((venv / "lib").glob("python3*/site-packages"))


def folder_mb(path: Path) -> float:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file() and not f.is_symlink()) / 1e6


def build_venv(venv: Path) -> float:
    """A fresh venv with the base install from this checkout (a copy, so no build files are left here)."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    source = venv.parent / "source"
    shutil.copytree(REPO, source, ignore=shutil.ignore_patterns(".venv", ".git", "out", "build", "*.egg-info", "__pycache__"))
    subprocess.run([str(venv / "bin/pip"), "install", "-q", str(source)], check=True)
    return time.perf_counter() - start


def timed(command: list[str], repeats: int, env: dict) -> list[float]:
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, env=env)
        seconds.append(time.perf_counter() - start)
    return seconds


def serve_ready(venv: Path, env: dict, work: Path) -> float:
    """Seconds from starting ``robocodraw serve`` to its page answering."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    start = time.perf_counter()
    process = subprocess.Popen([str(venv / "bin/robocodraw"), "serve", "--port", str(port), "--runs", str(work / "booth")],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    try:
        while time.perf_counter() - start < 60:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=1) as reply:
                    if reply.status == 200:
                        return time.perf_counter() - start
            except OSError:
                time.sleep(0.02)
        return float("nan")
    finally:
        process.terminate()
        process.wait(10)


WARM = """
import json, sys, time
import robocodraw as rcd
photo = rcd.load_photo(sys.argv[1])
rcd.draw(photo)
seconds = []
for _ in range(int(sys.argv[2])):
    start = time.perf_counter()
    result = rcd.draw(photo)
    seconds.append(time.perf_counter() - start)
print(json.dumps({"seconds": seconds, "stages": result.summary["seconds"], "modules": sorted({m.split('.')[0] for m in sys.modules})}))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--venv", type=Path, default=None, help="Use this base venv instead of building one.")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="runtime-bench-"))
    try:
        venv = args.venv or work / "venv"
        install_s = build_venv(venv) if args.venv is None else float("nan")
        packages = site_packages(venv)
        size = folder_mb(packages)
        biggest = sorted(((folder_mb(p), p.name) for p in packages.iterdir() if p.is_dir()), reverse=True)[:8]
        names = sorted(p.name.lower() for p in packages.iterdir())
        heavy = [n for n in names if n.startswith(HEAVY)]
        check = subprocess.run([str(venv / "bin/pip"), "check"], capture_output=True, text=True)
        env = {**os.environ, "OMP_NUM_THREADS": "1"}
        cli = str(venv / "bin/robocodraw")
        draw = timed([cli, "draw", str(PHOTO), "--out", str(work / "run")], args.repeats, env)
        avatar = timed([cli, "avatar", str(PHOTO), "--out", str(work / "avatar.png")], args.repeats, env)
        serve = [serve_ready(venv, env, work) for _ in range(args.repeats)]
        warm = json.loads(subprocess.run([str(venv / "bin/python"), "-c", WARM, str(PHOTO), str(2 * args.repeats)], check=True,
                                         capture_output=True, text=True, env=env).stdout)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    loaded_heavy = [m for m in warm["modules"] if m.startswith(HEAVY)]
    median = lambda values: float(np.median(values))  # noqa: E731
    rows = [
        f"| cold `robocodraw draw PHOTO --out DIR` (simulator) | {median(draw):.2f} s (min {min(draw):.2f}, max {max(draw):.2f}) | ≤ 1.5 s |",
        f"| warm `rcd.draw(photo)` | {median(warm['seconds']):.3f} s | ≤ 0.35 s |",
        f"| cold `robocodraw avatar PHOTO` | {median(avatar):.2f} s | ≤ 0.8 s |",
        f"| `robocodraw serve` until its page answers | {median(serve):.2f} s | ≤ 1 s |",
        f"| base install, site-packages | {size:.0f} MB | ≤ 600 MB |",
        f"| torch / numba / llvmlite / nvidia / dlib installed | {', '.join(heavy) or 'none'} | none |",
        f"| ... imported by `rcd.draw` | {', '.join(loaded_heavy) or 'none'} | none |",
        f"| `pip check` | {'clean' if check.returncode == 0 else check.stdout.strip()[:200]} | clean |",
    ]
    stages = ", ".join(f"{k} {1000 * v:.0f} ms" for k, v in warm["stages"].items())
    lines = [
        "## A lean runtime (`benchmarks/runtime.py`)",
        "",
        f"{machine()}, git {git_revision()}; a fresh venv with `pip install .` from this checkout"
        + (f" ({install_s:.0f} s)" if install_s == install_s else "") + f"; median of {args.repeats} runs, `OMP_NUM_THREADS=1`.",
        "",
        *table(["what", "measured", "target"], rows),
        "",
        f"Warm `rcd.draw` by stage (last run): {stages}.",
        "",
        "Largest packages: " + ", ".join(f"{name} {mb:.0f} MB" for mb, name in biggest) + ".",
    ]
    publish("runtime", lines, not args.no_write)


if __name__ == "__main__":
    main()
