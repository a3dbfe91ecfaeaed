"""Digital twin benchmark: the UR5 in MuJoCo draws the default portrait's program; the issue's targets checked.

Draws ``src/robocodraw/data/examples/photo.jpg`` (``robocodraw draw``, default board) into a temporary
run folder, then times ``run_twin`` on it without video and, where offscreen OpenGL works, with
``--video``. Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/twin.py [--no-write]``.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from _report import git_revision, machine, publish, table  # noqa: E402

from robocodraw.errors import RobocodrawError  # noqa: E402
from robocodraw.twin.run import TwinOptions, run_twin, run_workspace  # noqa: E402

PHOTO = ROOT / "src" / "robocodraw" / "data" / "examples" / "photo.jpg"


FRAMES = ROOT / "docs" / "twin_frames.png"
WORKSPACE = ROOT / "docs" / "twin_workspace.png"


def save_frames(gif: Path, out: Path, n: int = 3) -> None:
    """``n`` frames of the video side by side (a third, two thirds and the end of the drawing)."""
    from PIL import Image

    video = Image.open(gif)
    picks = [round((i + 1) * (video.n_frames - 1) / n) for i in range(n)]
    frames = []
    for i in picks:
        video.seek(i)
        frames.append(video.convert("RGB"))
    strip = Image.new("RGB", (sum(f.width for f in frames), frames[0].height))
    for i, frame in enumerate(frames):
        strip.paste(frame, (i * frame.width, 0))
    strip.save(out)


def main(write: bool) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        subprocess.run([sys.executable, "-m", "robocodraw", "-q", "draw", str(PHOTO), "--out", str(run)], check=True)
        start = time.perf_counter()
        report = run_twin(run).report
        plain_s = time.perf_counter() - start
        video_s: float | None = None
        try:
            start = time.perf_counter()
            run_twin(run, TwinOptions(video=Path(tmp) / "twin.gif"))
            video_s = time.perf_counter() - start
            if write:
                save_frames(Path(tmp) / "twin.gif", FRAMES)
        except (RobocodrawError, ImportError) as exc:
            print(f"no video: {exc}")
        start = time.perf_counter()
        found, picture = run_workspace(run)
        workspace_s = time.perf_counter() - start
        if write:
            shutil.copyfile(picture, WORKSPACE)
    ratio = report.drawing_s / report.estimate_s - 1
    rows = [
        f"| every pose within 1 mm | worst {report.worst_error_m * 1000:.2f} mm | {'met' if report.worst_error_m <= 0.001 else 'NOT met'} |",
        f"| no collision | {len(report.collisions)} | {'met' if not report.collisions else 'NOT met'} |",
        f"| pen-down contact ≥ 99 % | {report.contact_share * 100:.1f} % | {'met' if report.contact_share >= 0.99 else 'NOT met'} |",
        f"| pen-up path clear | {report.clear_share * 100:.1f} % | {'met' if report.clear_share >= 1.0 else 'NOT met'} |",
        f"| twin time within 10 % of the estimate | {report.drawing_s:.1f} s vs {report.estimate_s:.1f} s ({ratio * 100:+.1f} %) | "
        f"{'met' if abs(ratio) <= 0.1 else 'NOT met'} |",
        f"| twin ≤ 60 s without video | {plain_s:.1f} s | {'met' if plain_s <= 60 else 'NOT met'} |",
        f"| twin ≤ 3 min with video | {'n/a' if video_s is None else f'{video_s:.1f} s'} | "
        f"{'not run' if video_s is None else 'met' if video_s <= 180 else 'NOT met'} |",
        f"| twin --workspace well under 60 s (5 cm grid) | {workspace_s:.1f} s, {len(found.placements)} placements | "
        f"{'met' if workspace_s <= 30 else 'NOT met'} |",
        f"| the default board's placement keeps every margin | {found.current.verdict} | "
        f"{'met' if found.current.verdict == 'ok' else 'NOT met'} |",
    ]
    margin = min(report.joint_margins_rad.values())
    lines = [
        "## Digital twin (benchmarks/twin.py)",
        "",
        f"The default portrait (`photo.jpg`, default board, 0.12 m tool) drawn by the MuJoCo UR5; {machine()}, "
        f"git {git_revision()}. Also: peak joint speed {report.peak_joint_speed_ratio * 100:.0f} % of the UR5's limits, "
        f"nearest joint limit {margin:.2f} rad away, singularity distance {report.singularity_distance:.3f}, "
        f"joint move to the start {report.start_move_s:.1f} s (not in the drawing time).",
        "",
        *table(["target", "measured", ""], rows),
    ]
    publish("twin", lines, write)


if __name__ == "__main__":
    main(write="--no-write" not in sys.argv)
