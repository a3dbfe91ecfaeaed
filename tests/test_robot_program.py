"""Board frame, board files, program building, URScript and ur-rtde output, safety checks."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from robot_fixtures import parse_urscript, random_strokes, write_plan
from scipy.spatial.transform import Rotation

from robocodraw.errors import RobocodrawError
from robocodraw.robot.board import (
    BoardConfig,
    Layout,
    PenSettings,
    default_board,
    frame_from_points,
    image_to_board,
    load_board,
    save_board,
)
from robocodraw.robot.plan import PlanStrokes, load_plan_strokes
from robocodraw.robot.program import MoveKind, build_program, check_program, thin_polyline
from robocodraw.robot.urscript import program_to_urscript, rtde_path


def tilted_config() -> BoardConfig:
    """A board rotated 45° about the base z axis and tilted 10°, taught from three points."""
    rot = Rotation.from_euler("zx", [45, 10], degrees=True)
    origin = np.array([0.05, -0.55, 0.02])
    corners = [origin, origin + rot.apply([0.32, 0, 0]), origin + rot.apply([0, 0.30, 0])]
    board = frame_from_points(*corners)
    return BoardConfig(board=board, layout=Layout(rotation_deg=10.0, size_m=0.2))


def test_frame_from_three_points_recovers_board() -> None:
    config = tilted_config()
    board = config.board
    assert board.width_m == pytest.approx(0.32) and board.height_m == pytest.approx(0.30)
    uvz = np.array([[0.0, 0.0, 0.0], [0.32, 0.0, 0.0], [0.1, 0.2, 0.015]])
    assert np.allclose(board.from_base(board.to_base(uvz)), uvz)
    rot = Rotation.from_euler("zx", [45, 10], degrees=True)
    assert np.allclose(board.rotation[:, 2], rot.apply([0, 0, 1]))
    tool_z = Rotation.from_rotvec(board.tool_rotvec()).apply([0, 0, 1])
    assert np.allclose(tool_z, -board.rotation[:, 2])  # tool axis perpendicular to the board, into it
    with pytest.raises(RobocodrawError, match="collinear"):
        frame_from_points([0, 0, 0], [0.3, 0, 0], [0.6, 0.001, 0])


def test_board_file_round_trip_and_bad_files(tmp_path) -> None:
    config = tilted_config()
    config.pen = PenSettings(depth_m=0.003, lift_m=0.02, safe_height_m=0.06)
    path = save_board(config, tmp_path / "board.toml", comment="test")
    loaded = load_board(path)
    assert np.allclose(loaded.board.rotation, config.board.rotation)
    for section, values in config.to_dict().items():
        assert loaded.to_dict()[section].keys() == values.keys()
        for key, value in values.items():
            assert np.allclose(loaded.to_dict()[section][key], value, rtol=1e-12), (section, key)
    assert loaded.pen == config.pen and loaded.layout.rotation_deg == 10.0
    with pytest.raises(RobocodrawError, match="board file not found"):
        load_board(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("[pen\nlift_m = 1")
    with pytest.raises(RobocodrawError, match="not a valid TOML"):
        load_board(tmp_path / "bad.toml")
    (tmp_path / "typo.toml").write_text("[pen]\nlift_mm = 0.01\n")
    with pytest.raises(RobocodrawError, match="unknown key 'lift_mm' in \\[pen\\]"):
        load_board(tmp_path / "typo.toml")
    (tmp_path / "neg.toml").write_text("[motion]\ndraw_speed = -1.0\n")
    with pytest.raises(RobocodrawError, match="draw_speed"):
        load_board(tmp_path / "neg.toml")


def test_plan_order_and_reversal(tmp_path) -> None:
    strokes = [[[0, 0], [10, 0]], [[20, 20], [30, 20], [40, 25]], [[5, 50], [6, 60]]]
    path = write_plan(tmp_path, strokes, order=[2, 0, 1], reversed_=[False, True, False])
    plan = load_plan_strokes(tmp_path)
    assert plan.source_index == [2, 0, 1]
    assert np.allclose(plan.strokes[1], [[10, 0], [0, 0]])
    assert np.allclose(plan.strokes[0], strokes[2])
    assert plan.home == (0.0, 256.0)
    (tmp_path / "only").mkdir()
    (tmp_path / "only" / "strokes.json").write_text(path.read_text().replace('"order"', '"x_order"').replace('"reversed"', '"x_rev"'))
    bare = load_plan_strokes(tmp_path / "only")
    assert bare.source_index == [0, 1, 2] and not any(bare.reversed)


@pytest.mark.parametrize(
    "edit, message",
    [
        ({"order": [0, 0, 1]}, "every one of the 3 strokes exactly once"),
        ({"reversed": [True]}, "'reversed' must be 3 booleans"),
        ({"order": "012"}, "'order' must be a list"),
        ({"home": [1]}, "'home' must be"),
        ({"strokes": [[[0, 0]], [[1, "x"]], [[2, 2]]]}, "stroke 1"),
    ],
)
def test_malformed_plans_refused(tmp_path, edit, message) -> None:
    import json

    path = write_plan(tmp_path, [[[0, 0], [10, 0]], [[20, 20], [30, 20]], [[5, 50], [6, 60]]], order=[0, 1, 2], reversed_=[False] * 3)
    data = json.loads(path.read_text())
    data.update(edit)
    path.write_text(json.dumps(data))
    with pytest.raises(RobocodrawError, match=message):
        load_plan_strokes(path)
    path.write_text("{not json")
    with pytest.raises(RobocodrawError, match="not valid JSON"):
        load_plan_strokes(path)


def lifted_transitions(plan: PlanStrokes, config: BoardConfig) -> int:
    """Pen lowers the program must contain: the first stroke plus every gap over the threshold."""
    ends = [image_to_board(s, plan.width, plan.height, config.board, config.layout)[[0, -1]] for s in plan.strokes]
    gaps = [np.linalg.norm(ends[k + 1][0] - ends[k][1]) for k in range(len(ends) - 1)]
    return 1 + sum(g > config.pen.lift_threshold_m for g in gaps)


def board_moves(text: str, config: BoardConfig) -> list[dict]:
    moves = parse_urscript(text)
    for m in moves:
        m["uvz"] = config.board.from_base(m["pose"][:3].reshape(1, 3))[0]
    return moves


def test_urscript_parsed_back_is_safe_and_complete(tmp_path) -> None:
    config = tilted_config()
    strokes = random_strokes(74, seed=3)
    strokes[5] = [strokes[4][-1], [strokes[4][-1][0] + 20, strokes[4][-1][1]]]  # starts where stroke 4 ends
    write_plan(tmp_path, strokes, order=list(range(74)), reversed_=[False] * 74)
    plan = load_plan_strokes(tmp_path)
    program = build_program(plan, config)
    check_program(program)
    text = program_to_urscript(program)
    assert text.startswith("def robocodraw():") and text.endswith("\nend\n")
    moves = board_moves(text, config)
    assert moves[0]["cmd"] == "movej" and all(m["cmd"] == "movel" for m in moves[1:])
    uvz = np.array([m["uvz"] for m in moves])
    b, pen = config.board, config.pen
    assert (uvz[:, 0] >= -1e-6).all() and (uvz[:, 0] <= b.width_m + 1e-6).all()
    assert (uvz[:, 1] >= -1e-6).all() and (uvz[:, 1] <= b.height_m + 1e-6).all()
    assert (uvz[:, 2] >= b.z_min_m - 1e-6).all() and (uvz[:, 2] <= b.z_max_m + 1e-6).all()
    for m in moves:  # tool perpendicular to the board
        assert np.allclose(Rotation.from_rotvec(m["pose"][3:]).apply([0, 0, 1]), -b.rotation[:, 2], atol=1e-5)
    z = uvz[:, 2]
    down, up = np.isclose(z, -pen.depth_m, atol=1e-6), (z >= pen.lift_m - 1e-6) & (z < pen.safe_height_m - 1e-6)
    same_uv = np.r_[False, np.linalg.norm(np.diff(uvz[:, :2], axis=0), axis=1) < 1e-5]  # URScript keeps 6 decimals
    lowers = [i for i in range(1, len(moves)) if down[i] and up[i - 1] and same_uv[i]]
    lifts = [i for i in range(1, len(moves)) if up[i] and down[i - 1] and same_uv[i]]
    expected = lifted_transitions(plan, config)
    assert len(lowers) == len(lifts) == expected < 74  # stroke 5 joins stroke 4 without a lift
    for i in lowers:  # each lower follows one approach at lift height, right after a lift or the start
        assert up[i - 1] and not same_uv[i - 1]
        assert i - 2 in lifts or i - 2 == 0
    approaches = [i for i in range(1, len(moves)) if up[i] and not same_uv[i]]
    assert approaches == [i - 1 for i in lowers]
    # blend radii: zero where the pen stops, below half of both neighbouring segments elsewhere;
    # pen-up blends only at the top corners of a lift, travel and lower, which run higher by the radius
    seg = np.r_[np.nan, np.linalg.norm(np.diff(uvz, axis=0), axis=1)]
    radii = np.array([m["r"] for m in moves])
    assert radii[-1] == 0 and radii[lowers].max() == 0
    assert (radii[lifts] > 0).any()
    for i in range(1, len(moves) - 1):
        if radii[i] > 0:
            assert (down[i] and down[i + 1]) or (up[i] and up[i - 1] != up[i + 1] and z[i] >= pen.lift_m + radii[i] - 1e-6)
            assert radii[i] < 0.5 * min(seg[i], seg[i + 1]) and radii[i] <= config.motion.blend_radius_m + 1e-12
    # every stroke's ends are drawn (thinning keeps them)
    drawn = uvz[down, :2]
    for s in plan.strokes:
        for end in image_to_board(s[[0, -1]], 256, 256, b, config.layout):
            assert np.min(np.linalg.norm(drawn - end, axis=1)) < 1e-5


def test_rtde_path_renders_the_same_program() -> None:
    config = default_board()
    plan = PlanStrokes(256, 256, [np.array(s) for s in random_strokes(20, seed=1)], home=(0, 256))
    program = build_program(plan, config)
    script = rtde_path(program).toScriptCode()
    from_rtde = parse_urscript(script.replace("\t", " "))
    from_file = parse_urscript(program_to_urscript(program))
    assert len(from_rtde) == len(from_file) == 1 + sum(len(m.targets) for m in program.moves)
    assert from_rtde[0]["cmd"] == "movej"
    for a, b in zip(from_rtde, from_file):
        assert a["cmd"] == b["cmd"]
        assert np.allclose(a["pose"], b["pose"], atol=1e-5)
        assert a["r"] == pytest.approx(b["r"], abs=1e-6)
        if a["cmd"] == "movel":
            assert (a["v"], a["a"]) == pytest.approx((b["v"], b["a"]))
    assert script.count("signal_async_progress") == len(from_rtde)


def test_join_and_lift_decisions() -> None:
    config = default_board()
    px = config.layout.size_m / 256
    near = 0.8 * config.pen.lift_threshold_m / px
    far = 3 * config.pen.lift_threshold_m / px
    for gap, lowers in ((near, 1), (far, 2)):
        plan = PlanStrokes(256, 256, [np.array([[50, 50], [100, 50]]), np.array([[100 + gap, 50], [150, 80]])])
        program = build_program(plan, config)
        kinds = [m.kind for m in program.moves]
        assert kinds.count(MoveKind.LOWER) == lowers and kinds.count(MoveKind.LIFT) == lowers
        assert program.stroke_ends()[0] < program.stroke_ends()[1]


def test_thinning_keeps_ends_and_spacing() -> None:
    t = np.linspace(0, 2 * math.pi, 400)
    circle = np.column_stack([0.05 * np.cos(t), 0.05 * np.sin(t)])
    thin = thin_polyline(circle, 0.005)
    assert np.allclose(thin[0], circle[0]) and np.allclose(thin[-1], circle[-1])
    steps = np.linalg.norm(np.diff(thin, axis=0), axis=1)
    assert (steps[:-1] >= 0.005).all() and (steps > 0).all()
    assert 55 <= len(thin) <= 64
    assert len(thin_polyline(circle[:1], 0.005)) == 1
    assert len(thin_polyline(np.array([[0, 0], [0.001, 0], [0.002, 0]]), 0.005)) == 2


def test_point_outside_board_is_refused_naming_the_stroke() -> None:
    config = default_board()
    strokes = [np.array(s) for s in random_strokes(6, seed=2)]
    strokes[3] = np.array([[40.0, 100.0], [-60.0, 100.0]])
    plan = PlanStrokes(256, 256, strokes, source_index=[5, 4, 3, 2, 1, 0])
    with pytest.raises(RobocodrawError, match=r"stroke 3 \(input stroke 2\) leaves the board"):
        check_program(build_program(plan, config))


def test_unsafe_settings_are_refused() -> None:
    plan = PlanStrokes(256, 256, [np.array([[40.0, 100.0], [60.0, 100.0]])])
    deep = replace(default_board(), pen=PenSettings(depth_m=0.01))
    with pytest.raises(RobocodrawError, match="z limits"):
        check_program(build_program(plan, deep))
    fast = default_board()
    fast.motion.draw_speed = 2.0
    with pytest.raises(RobocodrawError, match="exceed the board's caps"):
        check_program(build_program(plan, fast))
    big = replace(default_board(), layout=Layout(size_m=0.29))
    with pytest.raises(RobocodrawError, match="does not fit"):
        build_program(plan, big)


def test_teach_points_in_teach_mode() -> None:
    from robocodraw.robot.calibrate import calibrated_config, teach_points

    class FakeArm:
        def __init__(self) -> None:
            self.log, self.poses = [], iter([[0.1, -0.6, 0.01, 3.1, 0, 0], [0.4, -0.6, 0.01, 3.1, 0, 0], [0.1, -0.35, 0.01, 3.1, 0, 0],
                                             [0.4, -0.35, 0.0135, 3.1, 0, 0]])  # the fourth corner 3.5 mm high

        def teachMode(self) -> bool:
            self.log.append("teach")
            return True

        def endTeachMode(self) -> None:
            self.log.append("end")

        def getActualTCPPose(self) -> list[float]:
            return next(self.poses)

    arm, asked = FakeArm(), []
    points = teach_points(arm, arm, asked.append)
    assert arm.log == ["teach", "end"] and len(asked) == 4 and "ORIGIN" in asked[0]
    config = calibrated_config(points, default_board())
    assert np.allclose(config.board.origin, [0.1, -0.6, 0.01])
    assert (config.board.width_m, config.board.height_m) == pytest.approx((0.3, 0.25))
    assert config.board.flatness_m == pytest.approx(0.0035)
    assert config.pen.lift_m == pytest.approx(0.0065)  # 3 mm above the flatness
    assert calibrated_config(points[:3], default_board()).pen == default_board().pen
    with pytest.raises(RobocodrawError, match="not flat"):
        calibrated_config(points[:3] + [np.array([0.4, -0.35, 0.03])], default_board())
