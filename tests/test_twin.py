"""The digital twin (robocodraw twin): a UR5 in MuJoCo follows short programs and reports what it saw."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="the digital twin needs the twin extra (pip install 'robocodraw[twin]')")

from robocodraw.robot.board import Board, default_board  # noqa: E402
from robocodraw.robot.kinematics import forward  # noqa: E402
from robocodraw.robot.plan import PlanStrokes  # noqa: E402
from robocodraw.robot.program import build_program  # noqa: E402
from robocodraw.twin.config import TwinConfig  # noqa: E402
from robocodraw.twin.model import build_scene  # noqa: E402
from robocodraw.twin.picture import planned_image  # noqa: E402
from robocodraw.twin.run import simulate, tip_on_board  # noqa: E402

SQUARE = np.array([[64, 64], [192, 64], [192, 192], [64, 192], [64, 64]], dtype=float)


def square_plan() -> PlanStrokes:
    return PlanStrokes(256, 256, [SQUARE.copy()], [0], [False], (0.0, 256.0))


def twin_of(config=None, twin=TwinConfig()):
    config = config or default_board()
    program = build_program(square_plan(), config)
    return simulate(program, config, twin)


@pytest.fixture(scope="module")
def square():
    return twin_of()


def test_model_kinematics_match_the_dh_model():
    import mujoco

    scene = build_scene(default_board().board, TwinConfig(tool_length_m=0.15))
    rng = np.random.default_rng(0)
    for q in rng.uniform(-3, 3, (5, 6)):
        scene.data.qpos[scene.arm_qpos] = q
        mujoco.mj_kinematics(scene.model, scene.data)
        assert np.allclose(scene.data.site_xpos[scene.tcp_site], forward(q, 0.15)[:3, 3], atol=1e-9)


def test_square_is_drawn_on_the_board(square):
    report = square.report
    assert report.ok, report.failures
    assert report.reached and report.worst_error_m < 0.001
    assert report.collisions == []
    assert report.contact_share >= 0.99 and report.clear_share == 1.0
    assert abs(report.drawing_s / report.estimate_s - 1) < 0.1


def test_contact_picture_matches_the_strokes(square):
    from PIL import ImageFilter

    from robocodraw.twin.picture import contact_image

    drawn = contact_image(square.program.board, tip_on_board(square), square.trace.pen_contact)
    planned = planned_image(square.program)
    ink, plan_ink = np.asarray(drawn) < 128, np.asarray(planned) < 128
    near_plan = np.asarray(planned.filter(ImageFilter.MinFilter(5))) < 128  # within 2 px (1 mm)
    near_ink = np.asarray(drawn.filter(ImageFilter.MinFilter(5))) < 128
    assert ink.sum() > 0.9 * plan_ink.sum()
    assert (ink & ~near_plan).sum() <= 0.01 * ink.sum()  # no ink off the strokes
    assert (plan_ink & ~near_ink).sum() <= 0.01 * plan_ink.sum()  # every stroke drawn


def test_pose_out_of_reach_is_reported_not_drawn():
    far = replace(default_board(), board=Board(origin=(-0.15, -0.95, 0.0)))
    report = twin_of(far).report
    assert not report.reached and not report.ok
    assert report.contact_share < 0.5
    assert "out of the UR5's reach" in report.failures[0] and "stroke 0" in report.failures[0] and "joint" in report.failures[0]


def test_board_inside_the_table_is_a_collision():
    sunk = replace(default_board(), board=Board(origin=(-0.15, -0.60, -0.03)))
    report = twin_of(sunk).report
    parts = [set(c["parts"]) for c in report.collisions]
    assert {"board", "table"} in parts and any("table" in p and p & {"tip", "pen", "holder"} for p in parts)
    assert any("inside the table" in f for f in report.failures)
    assert report.contact_share == 0.0


#: A safety configuration that keeps the upper arm from leaning back past 10° behind upright (a wall behind the robot).
SHOULDER_LIFT_LIMIT = {"shoulder_lift": (-180.0, -80.0)}


def test_a_long_tool_against_a_restricted_joint_is_one_sentence():
    from robocodraw.twin.config import restrict_joints

    report = twin_of(twin=restrict_joints(TwinConfig(tool_length_m=0.4), SHOULDER_LIFT_LIMIT)).report
    assert not report.ok and len(report.failures) == 1, report.failures
    assert "stroke 0" in report.failures[0] and "shoulder_lift past its upper limit" in report.failures[0]
    assert report.contact_share < 0.5 and report.collisions == []  # stopped, not drawn, nothing hit
    assert report.restricted_rad == {"shoulder_lift": [round(-np.pi, 6), round(np.radians(-80.0), 6)]}


def test_the_short_tool_keeps_the_same_range():
    from robocodraw.twin.config import restrict_joints

    assert twin_of(twin=restrict_joints(TwinConfig(tool_length_m=0.12), SHOULDER_LIFT_LIMIT)).report.ok


def test_joint_ranges_are_checked():
    from robocodraw.errors import RobocodrawError
    from robocodraw.twin.config import URDF_JOINT_LIMITS, restrict_joints

    assert TwinConfig().joint_limits_rad == URDF_JOINT_LIMITS and TwinConfig().restricted() == {}
    for bad in ({"wrist_4": (-10, 10)}, {"elbow": (-200, 0)}, {"wrist_2": (10, -10)}, {"wrist_2": (float("nan"), 0)}):
        with pytest.raises(RobocodrawError):
            restrict_joints(TwinConfig(), bad)


def test_cli_joint_limit_failure_exits_2(tmp_path):
    from click.testing import CliRunner

    from robocodraw.cli.main import cli

    (tmp_path / "plan.json").write_text(json.dumps(_plan_json()))
    result = CliRunner().invoke(cli, ["twin", str(tmp_path), "--tool-length", "0.4", "--joint-limit", "shoulder_lift=-180:-80"])
    assert result.exit_code == 2, result.output
    assert "drives shoulder_lift past its upper limit" in result.output and "Traceback" not in result.output
    bad = CliRunner().invoke(cli, ["twin", str(tmp_path), "--joint-limit", "shoulder_lift=-180"])
    assert bad.exit_code == 2 and "error:" in bad.output and "NAME=LOW:HIGH" in bad.output


def test_mujoco_warnings_are_collected_not_logged_in_the_working_directory(tmp_path, monkeypatch):
    import mujoco

    from robocodraw.twin.model import mujoco_warnings

    monkeypatch.chdir(tmp_path)
    scene = build_scene(default_board().board, TwinConfig())
    with mujoco_warnings() as messages:
        scene.data.qvel[scene.arm_dofs[0]] = 1e30  # MuJoCo: "Nan, Inf or huge value in QVEL", it resets the state
        mujoco.mj_step(scene.model, scene.data)
    assert messages and "unstable" in messages[0]
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists() and mujoco.get_mju_user_warning() is None


def test_cli_writes_twin_into_the_summary(tmp_path):
    from click.testing import CliRunner

    from robocodraw.cli.main import cli

    (tmp_path / "plan.json").write_text(json.dumps(_plan_json()))
    result = CliRunner().invoke(cli, ["twin", str(tmp_path)])
    assert result.exit_code == 0, result.output
    twin = json.loads((tmp_path / "summary.json").read_text())["twin"]
    for key in ("reached", "worst_error_m", "collisions", "contact_share", "clear_share", "peak_joint_speed_ratio",
                "drawing_s", "estimate_s", "joint_margins_rad", "singularity_distance"):
        assert key in twin
    assert twin["reached"] and twin["collisions"] == []
    assert (tmp_path / "twin_contact.png").is_file()


def test_cli_missing_source_is_one_line(tmp_path):
    import subprocess
    import sys


    out = subprocess.run([sys.executable, "-c", "from robocodraw.cli.main import main; main()", "twin", str(tmp_path / "none")],
                         capture_output=True, text=True)
    assert out.returncode == 2 and out.stderr.strip().startswith("error:") and "Traceback" not in out.stderr


def _plan_json() -> dict:
    return {"solver": "given", "order": [0], "reversed": [False], "home": [0.0, 256.0], "width": 256, "height": 256,
            "strokes": [SQUARE.tolist()]}


def test_import_robocodraw_does_not_import_mujoco():
    import subprocess
    import sys

    code = "import sys, robocodraw, robocodraw.twin, robocodraw.twin.run; print('mujoco' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout.strip() == "False"


def test_workspace_map_keeps_the_default_board_and_draws_it():
    from robocodraw.twin.workspace import VERDICTS, workspace_map
    from robocodraw.twin.workspace_picture import workspace_image

    found = workspace_map(default_board(), TwinConfig(), step_m=0.2)
    assert found.current.verdict == "ok", found.current.detail
    assert found.counts["ok"] > 0 and found.counts["outside the safety workspace"] > 0
    assert sum(found.counts.values()) == len(found.placements) and set(found.counts) == set(VERDICTS)
    near = min(found.placements, key=lambda p: np.linalg.norm(p.centre - found.current.centre))
    assert near.verdict == "ok"
    image = workspace_image(found)
    assert image.width > 1000 and image.height > 700
    assert "keep every margin" in found.summary() and "current board" in found.summary()


def test_workspace_far_board_is_out_of_reach():
    from robocodraw.robot.limits import raise_limits
    from robocodraw.twin.workspace import workspace_map

    far = replace(default_board(), board=Board(origin=(-0.15, -1.02, 0.0)))  # centre 0.87 m in front of the base
    assert workspace_map(far, TwinConfig(), step_m=0.5).current.verdict == "outside the safety workspace"
    raised = raise_limits({"max_reach_m": 1.3})  # a UR10's: the safety check passes, the UR5 still cannot reach it
    board = Board(origin=(-0.15, -1.02, 0.0), limits=raised)
    result = workspace_map(replace(far, board=board), TwinConfig(), step_m=0.5, limits=raised)
    assert result.current.verdict == "out of reach" and "out of the UR5's reach" in result.current.detail


def test_cli_workspace_from_a_board_file(tmp_path):
    from click.testing import CliRunner

    from robocodraw.cli.main import cli

    (tmp_path / "board.toml").write_text("[board]\norigin = [-0.15, -0.6, 0.0]\n")
    result = CliRunner().invoke(cli, ["twin", str(tmp_path / "board.toml"), "--workspace", "--workspace-step", "0.5"])
    assert result.exit_code == 0, result.output
    assert "placements of the 0.3 × 0.3 m board keep every margin" in result.output
    assert (tmp_path / "twin_workspace.png").is_file()
    (tmp_path / "far.toml").write_text("[board]\norigin = [-0.15, -1.02, 0.0]\n")
    far = CliRunner().invoke(cli, ["twin", str(tmp_path / "far.toml"), "--workspace", "--workspace-step", "0.5"])
    assert far.exit_code == 2 and "current board's placement fails" in far.output


def test_workspace_refuses_a_board_inside_the_table():
    from robocodraw.errors import RobocodrawError
    from robocodraw.twin.workspace import workspace_map

    sunk = replace(default_board(), board=Board(origin=(-0.15, -0.60, -0.03)))
    with pytest.raises(RobocodrawError, match="inside the table"):
        workspace_map(sunk, TwinConfig(), step_m=0.5)


def test_cli_bad_joint_limits_and_a_board_file_to_draw_are_one_line(tmp_path):
    from click.testing import CliRunner

    from robocodraw.cli.main import cli

    (tmp_path / "board.toml").write_text("[board]\norigin = [-0.15, -0.6, 0.0]\n")
    for args, words in ((["--joint-limit", "elbow=-200:0"], "must be from -180 to 180"),
                        (["--joint-limit", "elbow=-100:-120"], "must lie above its lower end"),
                        (["--joint-limit", "wrist_9=0:1"], "unknown joint"), ([], "is a board file")):
        result = CliRunner().invoke(cli, ["twin", str(tmp_path / "board.toml"), *args])
        assert result.exit_code == 2 and words in result.output and "Traceback" not in result.output, result.output
