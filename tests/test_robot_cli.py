"""The robot commands end to end: run, resume, estimate, calibrate, export, and their one-line errors."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from conftest import run_cli
from PIL import Image
from robot_fixtures import random_strokes, write_plan

from robocodraw.robot.backends import FaultKind, SimBackend, SimFault
from robocodraw.robot.board import load_board
from robocodraw.robot.job import new_job, run_job
from robocodraw.robot.plan import load_plan_strokes


@pytest.fixture()
def plan_dir(tmp_path):
    write_plan(tmp_path / "plan", random_strokes(40, seed=11))
    return tmp_path / "plan"


def one_line_error(result) -> str:
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    return lines[0]


def test_run_sim_writes_job_and_previews(tmp_path, plan_dir) -> None:
    out = tmp_path / "job"
    result = run_cli("run", plan_dir, "--out", out, "--speed", "0")
    assert result.returncode == 0, result.stderr
    assert "done: 40 of 40 strokes" in result.stdout and "estimated" in result.stdout
    job = json.loads((out / "job.json").read_text())
    assert job["status"] == "done" and job["strokes_done"] == 40
    gif = Image.open(out / "drawing.gif")
    assert gif.n_frames > 10
    final = np.asarray(Image.open(out / "drawing.png").convert("L"))
    assert (final < 100).mean() > 0.005  # ink on the page


def test_dry_run_and_estimate_move_nothing(tmp_path, plan_dir) -> None:
    result = run_cli("run", plan_dir, "--out", tmp_path / "job", "--dry-run", "--robot", "ur:10.0.0.9")
    assert result.returncode == 0, result.stderr
    assert "would run on ur:10.0.0.9" in result.stdout and "inside the board" in result.stdout
    assert not (tmp_path / "job").exists()
    est = run_cli("estimate", plan_dir)
    assert est.returncode == 0 and re.search(r"estimated \d+\.\d s \(drawing", est.stdout)


def test_resume_command_finishes_an_interrupted_job(tmp_path, plan_dir) -> None:
    plan = load_plan_strokes(plan_dir)
    config = load_board(None)
    job = new_job(tmp_path / "job", plan, config, "sim")
    with pytest.raises(Exception, match="resume"):
        run_job(job, SimBackend(config.motion, speed=0, fault=SimFault(17, FaultKind.INTERRUPT)))
    result = run_cli("resume", tmp_path / "job", "--speed", "0")
    assert result.returncode == 0, result.stderr
    assert "resuming at stroke 17 of 40" in result.stdout
    assert json.loads((tmp_path / "job" / "job.json").read_text())["strokes_done"] == 40
    again = run_cli("resume", tmp_path / "job")
    assert again.returncode == 0 and "already drawn" in again.stdout


def test_urscript_backend_file(tmp_path, plan_dir) -> None:
    result = run_cli("run", plan_dir, "--robot", f"urscript:{tmp_path / 'draw.script'}", "--out", tmp_path / "job")
    assert result.returncode == 0, result.stderr
    text = (tmp_path / "draw.script").read_text()
    assert text.startswith("def robocodraw():") and text.count("movel(") > 100


def test_bad_inputs_give_one_line_errors(tmp_path, plan_dir) -> None:
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "plan.json").write_text(
        '{"width": 256, "height": 256, "strokes": [[[0, 0]]], "order": [3], "reversed": [false], "home": [0, 256]}')
    assert "exactly once" in one_line_error(run_cli("run", tmp_path / "bad", "--out", tmp_path / "j1"))
    assert "neither plan.json nor strokes.json" in one_line_error(run_cli("estimate", tmp_path))
    assert "board file not found" in one_line_error(run_cli("run", plan_dir, "--board", tmp_path / "no.toml", "--out", tmp_path / "j2"))
    assert "unknown robot" in one_line_error(run_cli("run", plan_dir, "--robot", "kuka", "--out", tmp_path / "j3"))
    assert "pass --yes" in one_line_error(run_cli("run", plan_dir, "--robot", "ur:127.0.0.1", "--out", tmp_path / "j4"))
    unreachable = one_line_error(run_cli("run", plan_dir, "--robot", "ur:127.0.0.1", "--yes", "--out", tmp_path / "j5", timeout=60))
    assert "cannot reach the UR robot at 127.0.0.1" in unreachable
    assert "job file not found" in one_line_error(run_cli("resume", tmp_path))


def test_refused_plan_names_the_stroke(tmp_path) -> None:
    strokes = random_strokes(5, seed=4)
    strokes[2] = [[100.0, 100.0], [100.0, 330.0]]  # runs off the board's bottom edge
    write_plan(tmp_path / "plan", strokes, order=[4, 3, 2, 1, 0], reversed_=[False] * 5)
    message = one_line_error(run_cli("run", tmp_path / "plan", "--out", tmp_path / "job"))
    assert "stroke 2 (input stroke 2) leaves the board" in message
    assert not (tmp_path / "job").exists()


def test_calibrate_from_poses(tmp_path) -> None:
    out = tmp_path / "board.toml"
    result = run_cli("calibrate", "--from-poses", "0.1,-0.6,0.01", "0.4,-0.6,0.01", "0.1,-0.3,0.01", "--out", out)
    assert result.returncode == 0, result.stderr
    board = load_board(out).board
    assert np.allclose(board.origin, [0.1, -0.6, 0.01]) and np.allclose(board.rotation, np.eye(3))
    assert board.width_m == pytest.approx(0.3) and board.height_m == pytest.approx(0.3)
    assert "collinear" in one_line_error(run_cli("calibrate", "--from-poses", "0,0,0", "0.3,0,0", "0.6,0,0", "--out", out))
    assert "not a point" in one_line_error(run_cli("calibrate", "--from-poses", "0,0", "0.3,0,0", "0,0.3,0", "--out", out))


def test_exports(tmp_path, plan_dir) -> None:
    plan = load_plan_strokes(plan_dir)
    svg = tmp_path / "d.svg"
    assert run_cli("export", plan_dir / "plan.json", "--format", "svg", "--out", svg, "--page", "a4").returncode == 0
    text = svg.read_text()
    assert 'width="210mm"' in text and 'height="297mm"' in text
    assert sum(text.count(tag) for tag in ("<polyline", "<line ", "<polygon")) == len(plan.strokes)
    gcode = tmp_path / "d.gcode"
    result = run_cli("export", plan_dir, "--format", "gcode", "--out", gcode, "--page", "200x150", "--pen-up", "M5",
                     "--pen-down", "M3 S1000", "--draw-feed", "1500")
    assert result.returncode == 0, result.stderr
    lines = gcode.read_text().splitlines()
    assert lines.count("M3 S1000") == len(plan.strokes) and lines.count("M5") == len(plan.strokes) + 1
    xy = np.array([[float(v) for v in re.findall(r"[XY](-?[\d.]+)", line)] for line in lines if line.startswith("G1 X")])
    assert np.allclose(xy[-1], 0)  # back to the origin at the end
    xy = xy[:-1]
    assert (xy[:, 0] >= 15 - 1e-6).all() and (xy[:, 0] <= 185 + 1e-6).all() and (xy[:, 1] >= 15 - 1e-6).all() and (xy[:, 1] <= 135 + 1e-6).all()
    assert any(line.endswith("F1500") for line in lines)
    hpgl = tmp_path / "d.hpgl"
    assert run_cli("export", plan_dir / "plan.json", "--format", "hpgl", "--out", hpgl).returncode == 0
    assert hpgl.read_text().startswith("IN;") and hpgl.read_text().count("PD") == len(plan.strokes)
    assert "does not fit" in one_line_error(run_cli("export", plan_dir, "--format", "svg", "--out", svg, "--size-mm", "400"))
