"""End to end: ``robocodraw draw`` from a photo to a simulated drawing, resume, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import SAMPLE_PHOTO, run_cli
from PIL import Image

from robocodraw.errors import RobocodrawError
from robocodraw.images import load_rgb
from robocodraw.pipeline.draw import DrawConfig, draw_photo
from robocodraw.robot.backends import FaultKind, SimBackend, SimFault
from robocodraw.robot.job import load_job, run_job

OUTPUTS = ("photo.png", "face.png", "contours.png", "strokes.json", "sketch.svg", "preview.png",
           "plan.json", "plan.svg", "program.urscript", "job.json", "drawing.png", "drawing.gif", "report.png",
           "summary.json")


@pytest.fixture(scope="module")
def photo() -> np.ndarray:
    return load_rgb(SAMPLE_PHOTO)


def test_draw_writes_every_intermediate_and_a_consistent_summary(tmp_path, photo):
    result = draw_photo(photo, tmp_path / "run", config=DrawConfig(solver="greedy-2opt", gif=True))
    out = result.out_dir
    for name in OUTPUTS:
        assert (out / name).exists(), name
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["finished"]) >= {"align", "contours", "strokes", "plan", "program", "robot", "report"}
    assert not (out / "avatar.png").exists()  # the default drawing makes no avatar
    assert all(v >= 0 for v in summary["seconds"].values())
    strokes = json.loads((out / "strokes.json").read_text())["strokes"]
    assert summary["strokes"] == len(strokes) and 5 <= len(strokes) <= 400
    plan = json.loads((out / "plan.json").read_text())
    assert sorted(plan["order"]) == list(range(len(strokes)))
    assert summary["compared"] == [] and "greedy" not in summary  # no comparison unless asked
    assert not (out / "greedy").exists()
    assert summary["estimated_drawing_s"]["chosen"] > 0
    job = json.loads((out / "job.json").read_text())
    assert job["status"] == "done" and job["strokes_done"] == len(strokes)
    report = Image.open(out / "report.png")
    assert report.width > 5 * report.height // 2  # a row of panels
    drawn = np.asarray(Image.open(out / "drawing.png").convert("L"))
    assert (drawn < 128).mean() > 0.002  # ink on the simulated board


def test_interrupted_draw_resumes_without_redrawing(tmp_path, photo):
    out = tmp_path / "run"
    faulty: list[SimBackend] = []

    def execute_with_fault(job, spec, speed, yes, preview):
        backend = SimBackend(job.config.motion, speed=0, fault=SimFault(3, FaultKind.INTERRUPT))
        faulty.append(backend)
        run_job(job, backend, robot=spec)

    with pytest.raises(RobocodrawError, match="resume"):
        draw_photo(photo, out, config=DrawConfig(solver="greedy"), execute=execute_with_fault)
    summary = json.loads((out / "summary.json").read_text())
    assert "plan" in summary["finished"] and "robot" not in summary["finished"]
    assert load_job(out).strokes_done == 3
    plan_before = (out / "plan.json").read_bytes()

    resumed: list[SimBackend] = []

    def execute_plain(job, spec, speed, yes, preview):
        backend = SimBackend(job.config.motion, speed=0)
        resumed.append(backend)
        run_job(job, backend, robot=spec)

    result = draw_photo(photo, out, config=DrawConfig(solver="greedy"), resume=True, execute=execute_plain)
    assert (out / "plan.json").read_bytes() == plan_before  # finished stages are kept
    total = len(json.loads(plan_before)["order"])
    assert sorted(faulty[0].completed + resumed[0].completed) == list(range(total))
    assert result.summary["finished"][-1] == "report"


def test_resume_refuses_another_photo(tmp_path, photo):
    out = tmp_path / "run"
    draw_photo(photo, out, config=DrawConfig(solver="greedy"))
    with pytest.raises(RobocodrawError, match="another photo"):
        draw_photo(photo[::-1].copy(), out, config=DrawConfig(solver="greedy"), resume=True)


def test_cli_draw_urscript_and_bad_input(tmp_path, shared_dir):
    photo = shared_dir / "data" / "faces" / "london" / "neutral" / "005_03.jpg"
    script = tmp_path / "drawing.script"
    done = run_cli("draw", photo, "--out", tmp_path / "run", "--robot", f"urscript:{script}", "--solver", "greedy")
    assert done.returncode == 0, done.stderr
    assert script.read_text().startswith("def robocodraw():")
    blank = tmp_path / "blank.png"
    Image.new("RGB", (300, 300), "white").save(blank)
    for args, message in (
        ((tmp_path / "missing.jpg",), "not found"),
        ((blank,), "face"),
        ((photo, "--solver", "best"), "unknown solver"),
        ((photo, "--robot", "robot9"), "unknown robot"),
        ((), "PHOTO"),
    ):
        bad = run_cli("draw", *args, "--out", tmp_path / "bad")
        assert bad.returncode != 0
        assert "Traceback" not in bad.stderr
        assert message in bad.stderr and len(bad.stderr.strip().splitlines()) == 1, bad.stderr


def test_draw_is_part_aware_by_default_and_the_paper_lines_one_option_away(tmp_path, photo):
    from robocodraw.pipeline.sketch import sketch_avatar

    parts = draw_photo(photo, config=DrawConfig(solver="greedy"))
    paper = draw_photo(photo, config=DrawConfig(solver="greedy", parts=False))
    shaped = draw_photo(photo, config=DrawConfig(solver="greedy", avatar=True))
    assert parts.avatar is None and np.array_equal(shaped.avatar, paper.avatar)  # the default makes no avatar
    expected = sketch_avatar(paper.avatar)[1]
    assert len(paper.drawing) == len(expected) and all(np.allclose(a, b) for a, b in zip(paper.drawing.strokes, expected.strokes))
    assert len(parts.drawing) <= 50 and parts.drawing.length() <= 2400 and len(parts.drawing) < len(paper.drawing)
    # a run folder keeps the landmarks and the silhouette, and a resumed run reads them back
    out = tmp_path / "run"
    draw_photo(photo, out, config=DrawConfig(solver="greedy"), stop_before_robot=True)
    face = json.loads((out / "face.json").read_text())
    assert len(face["mesh"]) == 468 and face["faces"] == 1 and (out / "person.png").exists()
    resumed = draw_photo(photo, out, config=DrawConfig(solver="greedy"), resume=True)
    assert len(resumed.drawing) == len(parts.drawing)
    with pytest.raises(RobocodrawError, match="another `parts`"):
        draw_photo(photo, out, config=DrawConfig(solver="greedy", parts=False), resume=True)
    (out / "face.json").write_text('{"mesh": [[1, 2]]}')
    with pytest.raises(RobocodrawError, match="damaged"):
        draw_photo(photo, out, config=DrawConfig(solver="greedy"), resume=True)


def test_cli_draw_two_faces_and_a_cut_face(tmp_path, shared_dir):
    big = load_rgb(shared_dir / "data/faces/london/neutral/001_03.jpg")
    small = load_rgb(shared_dir / "data/faces/canada/003f.jpg")
    canvas = np.full((460, 760, 3), 255, np.uint8)
    canvas[10:450, 10:450] = np.asarray(Image.fromarray(big).resize((440, 440)))
    canvas[150:410, 500:695] = np.asarray(Image.fromarray(small).resize((195, 260)))
    two = tmp_path / "two.png"
    Image.fromarray(canvas).save(two)
    done = run_cli("draw", two, "--out", tmp_path / "two", "--solver", "greedy")
    assert done.returncode == 0, done.stderr
    assert "2 faces, the largest drawn" in done.stdout + done.stderr
    cut = tmp_path / "cut.png"
    Image.fromarray(np.ascontiguousarray(big[:, :380])).save(cut)
    bad = run_cli("draw", cut, "--out", tmp_path / "cut")
    assert bad.returncode == 2 and "cut off" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1, bad.stderr


def test_greedy_and_stop_and_go_only_when_asked_and_no_numba_by_default(tmp_path):
    """The default draw plans once (no greedy, so no numba kernels); ``--compare`` adds greedy's
    plan and the stop-and-go estimate, and the summary says which were made."""
    import subprocess
    import sys
    from pathlib import Path

    import robocodraw

    sample = Path(robocodraw.__file__).parent / "data" / "examples" / "photo.jpg"
    code = ("import sys, robocodraw as rcd; rcd.draw(rcd.load_photo(sys.argv[1]));"
            "print('numba' in sys.modules, 'robocodraw.planning._kernels' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code, str(sample)], capture_output=True, text=True, check=True)
    assert done.stdout.split() == ["False", "False"]
    done = run_cli("draw", sample, "--out", tmp_path / "run", "--compare", "--solver", "greedy")
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["compared"] == ["greedy", "stop_and_go"] and summary["options"]["compare"] is True
    assert summary["plan"]["cost"] <= summary["greedy"]["cost"] + 1e-6
    assert summary["estimated_drawing_s"]["stop_and_go"]["total"] > summary["estimated_drawing_s"]["chosen"]
    assert (tmp_path / "run" / "greedy" / "plan.json").exists()
