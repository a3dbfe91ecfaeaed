"""The motion-time model against closed-form cases."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from robocodraw.robot.board import PenSettings, default_board, image_to_board
from robocodraw.robot.motion import MotionModel, run_segment_seconds, transition_seconds, trapezoid_seconds
from robocodraw.robot.plan import PlanStrokes
from robocodraw.robot.program import MoveKind, build_program, estimate_time, segment_seconds


def test_trapezoid_closed_forms() -> None:
    v, a = 0.25, 1.2
    assert trapezoid_seconds(0.01, v, a) == pytest.approx(2 * math.sqrt(0.01 / a))
    assert trapezoid_seconds(0.3, v, a) == pytest.approx(0.3 / v + v / a)
    knee = v * v / a  # both branches meet where the peak speed just reaches v
    assert trapezoid_seconds(knee * (1 - 1e-9), v, a) == pytest.approx(trapezoid_seconds(knee * (1 + 1e-9), v, a))
    assert trapezoid_seconds(0.0, v, a) == 0
    assert trapezoid_seconds(np.array([0.01, 0.3]), v, a).shape == (2,)


def line(n: int, length: float) -> np.ndarray:
    return np.column_stack([np.linspace(0, length, n + 1), np.zeros(n + 1), np.zeros(n + 1)])


def test_unblended_run_is_a_sum_of_trapezoids() -> None:
    pts = np.array([[0, 0, 0], [0.1, 0, 0], [0.1, 0.004, 0], [0.3, 0.004, 0]], dtype=float)
    v, a = np.array([0.25, 0.1, 0.25]), np.array([1.2, 0.5, 1.2])
    t = run_segment_seconds(pts, np.zeros(3), v, a)
    lengths = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert t == pytest.approx(trapezoid_seconds(lengths, v, a))


def test_blended_straight_run_is_one_trapezoid() -> None:
    pts = line(40, 0.2)
    blend = np.full(40, 0.001)
    blend[-1] = 0
    t = run_segment_seconds(pts, blend, np.full(40, 0.25), np.full(40, 1.2))
    assert t.sum() == pytest.approx(trapezoid_seconds(0.2, 0.25, 1.2))
    short = run_segment_seconds(line(10, 0.02), np.r_[np.full(9, 0.0009), 0], np.full(10, 0.25), np.full(10, 1.2))
    assert short.sum() == pytest.approx(2 * math.sqrt(0.02 / 1.2))


def test_right_angle_corner_speed() -> None:
    v, a, r, L = 0.25, 1.2, 0.002, 0.2
    pts = np.array([[0, 0, 0], [L, 0, 0], [L, L, 0]], dtype=float)
    t = run_segment_seconds(pts, np.array([r, 0]), np.full(2, v), np.full(2, a))
    vc = math.sqrt(a * r / math.tan(math.pi / 4))  # centripetal limit of the blend arc
    one_leg = v / a + (v - vc) / a + (L - v * v / (2 * a) - (v * v - vc * vc) / (2 * a)) / v
    assert t == pytest.approx([one_leg, one_leg])
    assert t.sum() < 2 * trapezoid_seconds(L, v, a)  # a blend is faster than stopping


def test_transition_seconds_vectorised() -> None:
    model = MotionModel(calibration=1.5)
    px = 0.25 / 256
    a = np.array([[0.0, 0.0], [10.0, 10.0], [0.0, 0.0]])
    b = np.array([[100.0, 0.0], [11.0, 10.0], [0.0, 2.0]])
    t = transition_seconds(a, b, None, model, px)
    z = 2 * trapezoid_seconds(0.017, model.z_speed, model.z_accel)
    assert t[0] == pytest.approx(1.5 * (z + trapezoid_seconds(100 * px, model.travel_speed, model.travel_accel)))
    assert t[1] == pytest.approx(1.5 * trapezoid_seconds(px, model.draw_speed, model.draw_accel))  # within the lift threshold
    assert t[2] == pytest.approx(1.5 * trapezoid_seconds(2 * px, model.draw_speed, model.draw_accel))
    forced = transition_seconds(a, b, np.array([True, True, False]), model, px)
    assert forced[1] > t[1] and forced[0] == t[0]


def test_estimate_of_one_straight_stroke_matches_hand_calculation() -> None:
    config = default_board()
    m, pen = config.motion, config.pen
    plan = PlanStrokes(256, 256, [np.array([[28.0, 128.0], [228.0, 128.0]])], home=(0, 256))
    program = build_program(plan, config)
    est = estimate_time(program, m)
    home = image_to_board(np.array([0.0, 256.0]), 256, 256, config.board, config.layout)[0]
    p0, p1 = image_to_board(plan.strokes[0], 256, 256, config.board, config.layout)
    approach = math.dist([*home, pen.safe_height_m], [*p0, pen.lift_m])
    back = math.dist([*p1, pen.lift_m], [*home, pen.safe_height_m])
    z = trapezoid_seconds(pen.lift_m + pen.depth_m, m.z_speed, m.z_accel)
    assert est.drawing_s == pytest.approx(trapezoid_seconds(200 * 0.25 / 256, m.draw_speed, m.draw_accel))
    assert est.lifts_s == pytest.approx(2 * z)
    travel = trapezoid_seconds(approach, m.travel_speed, m.travel_accel) + trapezoid_seconds(back, m.travel_speed, m.travel_accel)
    assert est.travel_s == pytest.approx(travel)
    assert est.total_s == pytest.approx(est.drawing_s + est.travel_s + est.lifts_s)
    assert (est.n_strokes, est.n_lifts) == (1, 1)
    m.calibration = 2.0
    assert estimate_time(program, m).total_s == pytest.approx(2 * est.total_s)


@pytest.mark.parametrize("smooth", [True, False])
def test_transition_objective_agrees_with_the_program(smooth) -> None:
    """The lift, approach and lower between two strokes take what transition_seconds says."""
    config = default_board()
    config.pen = PenSettings(lift_m=0.015, smooth=smooth)
    pen = config.pen
    s1, s2 = np.array([[40.0, 100.0], [120.0, 100.0]]), np.array([[200.0, 50.0], [200.0, 150.0]])
    program = build_program(PlanStrokes(256, 256, [s1, s2]), config)
    seconds = segment_seconds(program, config.motion)
    _, _, _, _, index = program.waypoints()
    kinds = [(program.moves[i].kind, program.moves[i].stroke) for i in index]
    between = [(MoveKind.LIFT, 0), (MoveKind.APPROACH, 1), (MoveKind.LOWER, 1)]
    expected = sum(t for t, k in zip(seconds, kinds) if k in between)
    t = transition_seconds(s1[-1:], s2[:1], None, config.motion, program.px_to_m, pen.lift_m, pen.depth_m,
                           pen.lift_threshold_m, config.motion.blend_radius_m if smooth else 0.0)[0]
    assert t == pytest.approx(expected)
    stops = 2 * trapezoid_seconds(0.017, 0.25, 1.2) + trapezoid_seconds(math.hypot(80, 50) * 0.25 / 256, 0.25, 1.2)
    if smooth:  # blended corners save time even though the travel runs higher
        assert 0.7 * stops < t < stops - 0.03
    else:
        assert t == pytest.approx(stops)


def _curves() -> list[np.ndarray]:
    """Smooth strokes of a portrait's kinds: circles (eyes), arcs (brows, jaw), a spiral, a zig-zag and joins."""
    t = np.linspace(0, 2 * np.pi, 200)
    eye = np.column_stack([90 + 8 * np.cos(t), 100 + 5 * np.sin(t)])
    jaw = np.column_stack([128 + 70 * np.cos(t[:100] / 2), 120 + 90 * np.sin(t[:100] / 2)])
    spiral = np.column_stack([170 + t * 4 * np.cos(3 * t), 100 + t * 4 * np.sin(3 * t)])
    zigzag = np.column_stack([np.linspace(40, 200, 9), 40 + 12 * (np.arange(9) % 2)])
    tail = zigzag[-1] + np.array([[1.5, 0.0], [30.0, 10.0]])  # starts 1.5 px (1.5 mm) away: joined pen-down
    return [eye, jaw, spiral, zigzag, tail]


def test_smooth_motion_draws_within_the_tolerance_and_never_low_over_the_paper() -> None:
    from robocodraw.evaluation.motion import motion_fidelity
    from robocodraw.robot.program import check_program, stop_and_go_config

    plan = PlanStrokes(256, 256, _curves())
    config = default_board()
    smooth = build_program(plan, config)
    check_program(smooth)
    fidelity = motion_fidelity(smooth, plan, config)
    assert fidelity.hausdorff_m <= config.pen.curve_tolerance_m and fidelity.low_offset_m < 1e-9
    before = stop_and_go_config(config)
    old = build_program(plan, before)
    assert motion_fidelity(old, plan, before).hausdorff_m > config.pen.curve_tolerance_m  # 2 mm thinning cuts the eye
    assert estimate_time(smooth, config.motion).lifts_s < 0.75 * estimate_time(old, before.motion).lifts_s
    assert estimate_time(smooth, config.motion).total_s < 0.95 * estimate_time(old, before.motion).total_s
    # fewer waypoints than a point every 2 mm, and the travel clears the lift height by each blend's radius
    assert sum(len(m.targets) for m in smooth.moves) < sum(len(m.targets) for m in old.moves)
    for move in smooth.moves:
        if move.kind in (MoveKind.LIFT, MoveKind.APPROACH) and move.blend.max() > 0:
            assert move.targets[0, 2] == pytest.approx(config.pen.lift_m + move.blend[0])


def test_smooth_path_is_what_the_simulator_draws() -> None:
    from robocodraw.robot.backends import SimBackend

    plan = PlanStrokes(256, 256, _curves())
    config = default_board()
    program = build_program(plan, config)
    sim = SimBackend(config.motion, speed=0)
    done: list[int] = []
    sim.execute(program, done.append)
    assert done == list(range(len(plan.strokes)))
    trace = np.array(sim.trace.points)
    assert len(trace) > 2 * sum(len(m.targets) for m in program.moves)  # the blends are sampled
    assert np.all(np.diff(sim.trace.times) >= -1e-12)
    assert sim.trace.times[-1] == pytest.approx(segment_seconds(program, config.motion).sum())


@pytest.mark.parametrize("pen, message", [
    ({"curve_tolerance_m": 0.0}, "curve_tolerance_m"),
    ({"curve_tolerance_m": float("nan")}, "curve_tolerance_m"),
    ({"curve_tolerance_m": "fine"}, "curve_tolerance_m"),
    ({"smooth": "yes"}, "smooth"),
])
def test_bad_curve_settings_give_one_line(pen, message) -> None:
    from robocodraw.errors import RobocodrawError
    from robocodraw.robot.board import BoardConfig

    with pytest.raises(RobocodrawError, match=message) as error:
        BoardConfig.from_dict({"pen": pen})
    assert "\n" not in str(error.value)


def test_a_lift_below_the_measured_flatness_is_refused() -> None:
    from robocodraw.errors import RobocodrawError
    from robocodraw.robot.board import BoardConfig

    assert BoardConfig.from_dict({"board": {"flatness_m": 0.002}, "pen": {"lift_m": 0.005}}).board.flatness_m == 0.002
    with pytest.raises(RobocodrawError, match="flatness") as error:
        BoardConfig.from_dict({"board": {"flatness_m": 0.006}, "pen": {"lift_m": 0.005}})
    assert "lift_m" in str(error.value) and "\n" not in str(error.value)


def test_a_join_costs_what_it_adds_to_the_program_and_a_hairpin_more_than_a_straight_run() -> None:
    """time_cost_matrix prices a pen-down join as the program draws it: the joined run less the
    two strokes drawn alone; running straight on is cheaper than turning back."""
    from robocodraw.robot.program import board_waypoints
    from robocodraw.robot.time_prices import pen_down_seconds, time_cost_matrix

    config = default_board()
    first = np.column_stack([np.linspace(40, 120, 9), np.full(9, 100.0)])
    straight = np.column_stack([np.linspace(121.5, 200, 9), np.full(9, 100.0)])  # 1.5 px on, same direction
    hairpin = np.column_stack([np.linspace(121.5, 60, 9), np.full(9, 101.5)])  # 1.5 px off, back the way it came
    strokes = [first, straight, hairpin]
    cost = time_cost_matrix(strokes, 256, 256, (0.0, 256.0), config)
    assert np.allclose(cost, cost.T)
    end_first, start_straight, start_hairpin = 2, 3, 5  # points: home, start 0, end 0, start 1, ...
    assert cost[end_first, start_straight] < cost[end_first, start_hairpin] - 0.05
    for k, second in ((start_straight, straight), (start_hairpin, hairpin)):
        program = build_program(PlanStrokes(256, 256, [first, second]), config)
        drawing = estimate_time(program, config.motion).drawing_s
        alone = sum(pen_down_seconds(board_waypoints(s, 256, 256, config), config) for s in (first, second))
        assert program.n_lifts == 1 and drawing == pytest.approx(alone + cost[end_first, k], abs=1e-9)


def test_the_time_objective_joins_where_the_arm_runs_straight_on_and_is_no_slower() -> None:
    """Two strokes can continue a line pen-down, one straight on and one turning back: the time
    objective takes the straight join and its program is no slower than the length objective's."""
    from robocodraw.drawing import Drawing
    from robocodraw.planning import PlanConfig, plan_drawing
    from robocodraw.robot.time_plan import plan_for_time

    config = default_board()
    drawing = Drawing(256, 256)
    for stroke in (np.column_stack([np.linspace(40, 120, 9), np.full(9, 100.0)]),
                   np.column_stack([np.linspace(60, 121.5, 9), np.full(9, 101.5)]),
                   np.column_stack([np.linspace(121.5, 200, 9), np.full(9, 100.0)]),
                   np.column_stack([np.full(9, 150.0), np.linspace(140, 200, 9)])):
        drawing.strokes.append(stroke)
        drawing.layers.append(1)

    def seconds(plan) -> float:
        return estimate_time(build_program(PlanStrokes.from_plan(plan), config), config.motion).total_s

    by_time, by_length = plan_for_time(drawing), plan_drawing(drawing, config=PlanConfig())
    assert by_time.objective == "time" and seconds(by_time) <= seconds(by_length) + 1e-9
    position = {stroke: i for i, stroke in enumerate(by_time.order)}
    assert abs(position[0] - position[2]) == 1  # the first line runs straight on into the third


def test_the_time_objective_keeps_each_layer_together_and_in_order() -> None:
    from robocodraw.drawing import Drawing
    from robocodraw.robot.time_plan import plan_for_time

    rng = np.random.default_rng(4)
    drawing = Drawing(256, 256)
    for layer in (2, 1, 2, 1, 2, 1):
        start = rng.uniform(30, 220, 2)
        drawing.strokes.append(np.vstack([start, start + rng.uniform(-20, 20, 2)]))
        drawing.layers.append(layer)
    plan = plan_for_time(drawing, layer_order=[2, 1])
    assert [drawing.layers[s] for s in plan.order] == [2, 2, 2, 1, 1, 1] and sorted(plan.order) == list(range(6))


def test_the_time_objective_prices_the_board_it_is_given(tmp_path) -> None:
    """A slower, larger board makes every transition dearer: the plan's seconds follow the board,
    and ``plan --objective time --board`` reads it."""
    from dataclasses import replace

    from click.testing import CliRunner

    from robocodraw.cli.main import cli
    from robocodraw.drawing import Drawing
    from robocodraw.robot.board import save_board
    from robocodraw.robot.time_plan import plan_for_time

    rng = np.random.default_rng(7)
    drawing = Drawing(256, 256)
    for _ in range(12):
        start = rng.uniform(30, 220, 2)
        drawing.strokes.append(np.vstack([start, start + rng.uniform(-25, 25, 2)]))
        drawing.layers.append(1)
    board = default_board()
    slow = replace(board, motion=replace(board.motion, travel_speed=0.08, z_speed=0.08))
    fast_plan, slow_plan = plan_for_time(drawing, board=board), plan_for_time(drawing, board=slow)
    assert slow_plan.cost > 1.5 * fast_plan.cost
    strokes, board_file = tmp_path / "strokes.json", tmp_path / "board.toml"
    drawing.save(strokes)
    save_board(slow, board_file)
    costs = []
    for extra in ([], ["--board", str(board_file)]):
        out = tmp_path / f"plan{len(extra)}"
        result = CliRunner().invoke(cli, ["plan", str(strokes), "--objective", "time", *extra, "--out", str(out)])
        assert result.exit_code == 0, result.output
        costs.append(json.loads((out / "plan.json").read_text())["cost"])
    assert costs[1] > 1.5 * costs[0]
    refused = CliRunner().invoke(cli, ["plan", str(strokes), "--board", str(board_file), "--out", str(tmp_path / "p")])
    assert refused.exit_code == 2 and "--objective time" in refused.output
