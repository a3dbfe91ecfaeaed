"""Pen plotters: layers through the chain, the plotter time model, GRBL streaming on a simulated
controller (a pseudo-terminal), resume after a pulled cable, and the vpype plug-in."""

from __future__ import annotations

import json
import re
import time

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import REPO
from robot_fixtures import random_strokes

from robocodraw.cli.main import cli
from robocodraw.drawing import Drawing, Layer, Plan
from robocodraw.errors import RobocodrawError
from robocodraw.planning import Solver
from robocodraw.planning.layers import plan_layers
from robocodraw.robot.export import ExportFormat, PageLayout, export_plan
from robocodraw.robot.plan import PlanStrokes, load_plan_strokes


def layered_drawing(n: int = 24, shading: int = 10, seed: int = 3) -> Drawing:
    strokes = [np.array(s) for s in random_strokes(n, seed=seed)]
    return Drawing(256, 256, strokes, [1] * (n - shading) + [2] * shading)


def invoke(*args: str):
    """Run the command line in this process; returns (exit code, stdout, stderr)."""
    result = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)
    return result.exit_code, result.stdout, result.stderr


def one_line_error(args) -> str:
    code, _, err = invoke(*args)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


# --- layers -----------------------------------------------------------------------------------


def test_strokes_json_without_layers_is_layer_one(tmp_path) -> None:
    path = tmp_path / "strokes.json"
    path.write_text(json.dumps({"width": 64, "height": 64, "strokes": [[[1, 1], [5, 5]], [[9, 9], [3, 3]]]}))
    drawing = Drawing.load(path)
    assert drawing.layers == [1, 1] and drawing.layer_ids() == [Layer.CONTOURS]
    layered = layered_drawing()
    layered.save(path)
    again = Drawing.load(path)
    assert again.layers == layered.layers and again.layer_ids() == [1, 2]
    for bad, message in (([1, 2], "one layer number per stroke"), ([0] * 24, "layers\\[0\\] must be a whole number from 1"),
                         ([True] * 24, "whole number")):
        path.write_text(json.dumps({**layered.to_dict(), "layers": bad}))
        with pytest.raises(RobocodrawError, match=message):
            Drawing.load(path)


def test_layers_are_planned_apart_in_the_chosen_order(tmp_path) -> None:
    drawing = layered_drawing()
    plan = plan_layers(drawing, Solver.GREEDY_2OPT, layer_order=[2, 1])
    assert plan.ordered_layers() == [2] * 10 + [1] * 14 and plan.layer_order == [2, 1]
    assert sorted(plan.order) == list(range(24))
    contours_alone = plan_layers(drawing.layer(1)[0], Solver.GREEDY_2OPT)
    assert [drawing.layer(1)[1][i] for i in contours_alone.order] == plan.order[10:]
    again = Plan.from_dict(json.loads(json.dumps(plan.to_dict())))
    assert again.order == plan.order and again.layer_order == [2, 1] and again.drawing.layers == drawing.layers
    strokes = PlanStrokes.from_plan(again)
    assert strokes.layer_runs() == [(2, 0, 10), (1, 10, 24)]
    with pytest.raises(RobocodrawError, match="must list each of the drawing's layers"):
        plan_layers(drawing, Solver.GREEDY, layer_order=[1])
    with pytest.raises(RobocodrawError, match="layer_order"):
        Plan.from_dict({**plan.to_dict(), "layer_order": [1, 3]})
    old = {k: v for k, v in plan.to_dict().items() if k not in ("layers", "layer_order")}
    assert Plan.from_dict(old).layer_order == [1]  # a plan.json from before layers


def test_sketch_puts_hatching_on_its_own_layer() -> None:
    from robocodraw.pipeline.sketch import sketch_image

    gray = np.full((120, 120), 230, np.uint8)
    gray[20:100, 20:60] = 10  # a dark block: hatched
    gray[30:90, 80:82] = 0  # a thin dark line: a contour
    lines, drawing = sketch_image(gray, shading=True)
    assert drawing.layer_ids() == [Layer.CONTOURS, Layer.SHADING]
    hatch, _ = drawing.layer(Layer.SHADING)
    inside = np.vstack(hatch.strokes)
    assert (inside[:, 0] > 18).all() and (inside[:, 0] < 62).all()  # hatch lines stay inside the dark block
    _, plain = sketch_image(gray, shading=False)
    assert plain.layer_ids() == [Layer.CONTOURS]


def test_exports_keep_layers_with_a_pen_change_between(tmp_path) -> None:
    plan = PlanStrokes.from_plan(plan_layers(layered_drawing(), Solver.GREEDY, layer_order=[2, 1]))
    svg = export_plan(plan, ExportFormat.SVG, tmp_path / "d.svg").read_text()
    groups = re.findall(r'<g[^>]*inkscape:groupmode="layer"[^>]*>', svg)
    assert len(groups) == 2 and 'inkscape:label="shading"' in groups[0] and 'inkscape:label="contours"' in groups[1]
    gcode = export_plan(plan, ExportFormat.GCODE, tmp_path / "d.gcode").read_text().splitlines()
    pause = [i for i, line in enumerate(gcode) if line.startswith("M0")]
    strokes = [i for i, line in enumerate(gcode) if line.startswith("; stroke")]
    assert len(pause) == 1 and len(strokes) == 24 and strokes[9] < pause[0] < strokes[10]
    assert gcode[pause[0] + 1] == "; layer 2: contours"
    hpgl = export_plan(plan, ExportFormat.HPGL, tmp_path / "d.hpgl").read_text()
    assert hpgl.index("SP1;") < hpgl.index("SP2;") and hpgl.count("PD") == 24


def test_plan_command_layer_order_and_layer_colours(tmp_path) -> None:
    layered_drawing().save(tmp_path / "strokes.json")
    code, out, err = invoke("plan", tmp_path / "strokes.json", "--solver", "greedy", "--layer-order", "2,1", "--out", tmp_path / "p")
    assert code == 0, err
    plan = load_plan_strokes(tmp_path / "p")
    assert plan.layers == [2] * 10 + [1] * 14
    svg = (tmp_path / "p" / "plan.svg").read_text()
    assert svg.count('stroke="#1f5fbf"') == 10 and svg.count('stroke="#141414"') == 14
    assert "--layer-order 3 must list" in one_line_error(["plan", tmp_path / "strokes.json", "--layer-order", "3", "--out", tmp_path / "q"])
    assert "--layer-order must be layer numbers" in one_line_error(["plan", tmp_path / "strokes.json", "--layer-order", "a", "--out", tmp_path / "q"])


def test_simulator_preview_in_layer_colours(tmp_path) -> None:
    from robocodraw.robot.board import default_board
    from robocodraw.robot.job import execute_job, new_job

    plan = PlanStrokes.from_plan(plan_layers(layered_drawing(), Solver.GREEDY))
    job = new_job(tmp_path / "job", plan, default_board(), "sim")
    execute_job(job, "sim", speed=0)
    pixels = np.asarray(__import__("PIL.Image", fromlist=["Image"]).open(tmp_path / "job" / "drawing.png").convert("RGB")).reshape(-1, 3)
    colours = {tuple(p) for p in pixels}
    assert (31, 95, 191) in colours and (20, 20, 20) in colours


# --- the plotter time model ---------------------------------------------------------------------


def test_plotter_motion_model() -> None:
    from robocodraw.robot.motion import trapezoid_seconds
    from robocodraw.robot.plotter import PlotterModel, PlotterPreset, estimate_plotter, stroke_seconds

    grbl = PlotterModel.preset(PlotterPreset.GRBL)
    straight = np.column_stack([np.linspace(0, 100, 51), np.zeros(51)])
    # collinear waypoints do not slow the pen: the same as one 100 mm move
    assert stroke_seconds(straight, grbl) == pytest.approx(float(trapezoid_seconds(100, grbl.draw_speed, grbl.accel)), rel=1e-6)
    zigzag = np.column_stack([np.linspace(0, 100, 51), np.tile([0.0, 2.0], 26)[:51]])
    assert stroke_seconds(zigzag, grbl) > 2 * stroke_seconds(straight, grbl)  # sharp corners nearly stop
    estimate = estimate_plotter([straight + [10, 10], straight + [10, 20]], grbl)
    assert estimate.n_lifts == 2 and estimate.lifts_s == pytest.approx(2 * (grbl.pen_lift_s + grbl.pen_drop_s))
    assert estimate.total_s == pytest.approx(estimate.drawing_s + estimate.travel_s + estimate.lifts_s)
    assert estimate.drawing_m == pytest.approx(0.2)
    axidraw = PlotterModel.preset("axidraw")
    assert estimate_plotter([straight], axidraw).drawing_s < estimate_plotter([straight], grbl).drawing_s
    with pytest.raises(RobocodrawError, match="draw_speed .* must be a finite number"):
        PlotterModel(draw_speed=float("nan"))
    with pytest.raises(RobocodrawError, match="draw_speed .* must be above 0 and at most 1000"):
        PlotterModel(draw_speed=5000)
    with pytest.raises(RobocodrawError, match="accel"):
        PlotterModel(accel=-1)


def test_estimate_command_with_a_plotter(tmp_path) -> None:
    layered_drawing().save(tmp_path / "strokes.json")
    code, out, err = invoke("estimate", tmp_path / "strokes.json", "--plotter", "axidraw", "--page", "a5")
    assert code == 0 and "on the axidraw plotter" in out and "24 strokes, 24 pen lifts" in out, err
    code, out, _ = invoke("estimate", tmp_path / "strokes.json")
    assert code == 0 and "plotter" not in out  # the UR model without --plotter
    message = one_line_error(["estimate", tmp_path / "strokes.json", "--plotter", "axidraw", "--page", "a3"])
    assert "larger than the plotter's 300 × 218 mm travel" in message
    assert "--bed must be WIDTHxHEIGHT" in one_line_error(["estimate", tmp_path / "strokes.json", "--plotter", "grbl", "--bed", "big"])
    assert "--bed width" in one_line_error(["estimate", tmp_path / "strokes.json", "--plotter", "grbl", "--bed", "nanx100"])


# --- live GRBL streaming on a simulated controller ------------------------------------------------


@pytest.fixture()
def sims():
    made = []

    def make(**kwargs):
        from grbl_sim import GrblSimulator

        made.append(GrblSimulator(**kwargs))
        return made[-1]

    yield make
    for sim in made:
        sim.close()


def servo_config(page: str = "a4"):
    from robocodraw.robot.export import GcodeSettings
    from robocodraw.robot.plotter import plotter_config

    return plotter_config("grbl", PageLayout(page), GcodeSettings("M5", "M3 S1000"))


def plotter_plan() -> PlanStrokes:
    return PlanStrokes.from_plan(plan_layers(layered_drawing(), Solver.GREEDY))


def drawn_exactly(polylines, strokes_mm) -> bool:
    return len(polylines) == len(strokes_mm) and all(
        np.allclose(np.array(p), s, atol=2e-3) for p, s in zip(polylines, strokes_mm))


def test_grbl_stream_draws_the_plan_without_overflowing(tmp_path, sims) -> None:
    from robocodraw.robot.job import execute_job, new_job
    from robocodraw.robot.plotter import build_plotter_program

    sim = sims()
    plan, config = plotter_plan(), servo_config()
    job = new_job(tmp_path / "job", plan, config, f"grbl:{sim.path}")
    changes, seen = [], []

    def confirm(question: str) -> bool:
        changes.append(question)
        return True

    def check_progress(done: int, total: int) -> None:
        seen.append(json.loads((tmp_path / "job" / "job.json").read_text())["strokes_done"])

    from contextlib import contextmanager

    @contextmanager
    def progress(description, total):
        yield check_progress

    execute_job(job, f"grbl:{sim.path}", yes=False, confirm=confirm, progress=progress)
    program = build_plotter_program(plan, config)
    assert drawn_exactly(sim.polylines, program.strokes_mm)  # the drawn path is the plan, stroke by stroke
    assert not sim.overflowed and sim.max_rx <= 127
    assert seen[1:] == list(range(1, 25))  # job.json after every stroke
    assert len(changes) == 2 and "Next layer: shading" in changes[1]  # the start, then one pen change
    assert sim.position[:2] == [0.0, 0.0] and not sim.pen_down
    saved = json.loads((tmp_path / "job" / "job.json").read_text())
    assert saved["status"] == "done" and saved["plotter"]["layout"]["page"] == "a4" and "board" not in saved


def test_unplugged_mid_drawing_then_resume_draws_every_stroke_once(tmp_path, sims) -> None:
    from robocodraw.robot.job import execute_job, load_job, new_job
    from robocodraw.robot.plotter import build_plotter_program

    plan, config = plotter_plan(), servo_config()
    first = sims(unplug_in_stroke=9)
    job = new_job(tmp_path / "job", plan, config, f"grbl:{first.path}")
    with pytest.raises(RobocodrawError, match=r"lost connection to the plotter .* after 9 of 24 strokes.*robocodraw resume"):
        execute_job(job, f"grbl:{first.path}", yes=True)
    saved = load_job(tmp_path / "job")
    assert saved.status == "interrupted" and saved.strokes_done == 9
    second = sims()  # plugged in again (a new device path)
    code, out, err = invoke("resume", tmp_path / "job", "--robot", f"grbl:{second.path}", "--yes")
    assert code == 0, err
    strokes = build_plotter_program(plan, config).strokes_mm
    assert drawn_exactly(first.polylines[:9], strokes[:9])  # finished before the cable came out
    assert len(first.polylines) == 10 and len(first.polylines[9]) < len(strokes[9])  # stroke 9 was cut short
    assert drawn_exactly(second.polylines, strokes[9:])  # redrawn from its start, nothing finished drawn again
    final = load_job(tmp_path / "job")
    assert final.status == "done" and final.strokes_done == 24 and [r["first_stroke"] for r in final.runs] == [0, 9]


def test_grbl_alarm_errors_and_bounds_in_one_line(tmp_path, sims) -> None:
    from robocodraw.robot.grbl import GrblBackend
    from robocodraw.robot.plotter import build_plotter_program

    plan = plotter_plan()
    alarmed = sims(alarm=True)
    strokes = tmp_path / "plan"
    plan_layers_file = strokes / "plan.json"
    strokes.mkdir()
    plan_layers_file.write_text(json.dumps(plan_layers(layered_drawing(), Solver.GREEDY).to_dict()))
    base = ["run", plan_layers_file, "--robot", f"grbl:{alarmed.path}", "--yes"]
    assert "is in an alarm" in one_line_error(base + ["--out", tmp_path / "j1"]) and alarmed.lines == []
    code, _, err = invoke(*base, "--out", tmp_path / "j2", "--unlock")
    assert code == 0, err
    assert len(alarmed.polylines) == 24
    # bounds are checked before anything moves: a page larger than the machine
    small = sims(travel_mm=(200.0, 200.0))
    assert "larger than the plotter's 200 × 200 mm travel" in one_line_error(
        ["run", plan_layers_file, "--robot", f"grbl:{small.path}", "--bed", "200x200", "--yes", "--out", tmp_path / "j3"])
    assert small.lines == []
    # a machine smaller than it says: GRBL's soft limit stops it, reported in one line
    assert "ALARM:2 (soft limit" in one_line_error(["run", plan_layers_file, "--robot", f"grbl:{small.path}", "--yes", "--out", tmp_path / "j4"])
    assert "cannot open the plotter on /dev/nonexistent" in one_line_error(
        ["run", plan_layers_file, "--robot", "grbl:/dev/nonexistent", "--yes", "--out", tmp_path / "j5"])
    # an error:N names the line
    sim = sims()
    program = build_plotter_program(plan, servo_config())
    program.blocks[3].insert(1, "G91.1")
    backend = GrblBackend(sim.path)
    backend.connect()
    with pytest.raises(Exception, match=r"GRBL error:20 \(unsupported or invalid G-code command\) on line 'G91.1'"):
        backend.execute(program, lambda k: None)
    backend.stop()
    backend.close()
    assert not sim.pen_down and sim.resets >= 2


def test_ctrl_c_holds_then_stops_with_the_pen_up(tmp_path, sims) -> None:
    from robocodraw.robot.grbl import GrblBackend
    from robocodraw.robot.plotter import build_plotter_program

    sim = sims(time_scale=200.0)
    program = build_plotter_program(plotter_plan(), servo_config())
    backend = GrblBackend(sim.path, poll_s=0.02)
    backend.connect()
    questions, done = [], []

    def stroke_done(k: int) -> None:
        done.append(k)
        if k in (2, 5):
            backend._interrupted = True  # what Ctrl-C does while streaming

    backend.ask = lambda question: questions.append(question) or len(questions) == 1  # continue once, then stop
    with pytest.raises(KeyboardInterrupt):
        backend.execute(program, stroke_done)
    assert len(questions) == 2 and "Feed hold" in questions[0]
    deadline = time.monotonic() + 2
    while not sim.held and time.monotonic() < deadline:  # the simulator reads the '!' in its own thread
        time.sleep(0.005)
    assert sim.held
    backend.stop()
    backend.close()
    assert not sim.held and not sim.pen_down and sim.state == "Idle"  # held before the reset: no alarm, position kept
    assert done == list(range(len(done))) and 6 <= len(done) < 24


def test_grbl_specs_and_job_kinds(tmp_path) -> None:
    from robocodraw.robot.board import default_board
    from robocodraw.robot.job import check_target, new_job
    from robocodraw.robot.spec import RobotKind, robot_kind

    assert robot_kind("grbl:/dev/ttyUSB0") == (RobotKind.GRBL, "/dev/ttyUSB0")
    for bad in ("grbl", "grbl:", "sim:x", "kuka:1"):
        with pytest.raises(RobocodrawError, match="unknown robot"):
            robot_kind(bad)
    with pytest.raises(RobocodrawError, match="cannot draw a job made for a UR board"):
        check_target(default_board(), "grbl:/dev/ttyUSB0")
    job = new_job(tmp_path / "job", plotter_plan(), servo_config(), "grbl:/dev/x")
    with pytest.raises(RobocodrawError, match="made for a plotter"):
        check_target(job.config, "sim")
    assert "cannot draw a job made for a plotter" in one_line_error(["resume", tmp_path / "job", "--robot", "sim"])
    plotter_plan_file = tmp_path / "plan.json"
    plotter_plan_file.write_text(json.dumps(plan_layers(layered_drawing(), Solver.GREEDY).to_dict()))
    code, out, err = invoke("run", plotter_plan_file, "--robot", "grbl:/dev/x", "--dry-run", "--page", "a5", "--out", tmp_path / "j")
    assert code == 0 and "148 × 210 mm page inside the 300 × 300 mm travel" in out and "would run on grbl:/dev/x" in out, err


def test_draw_on_a_grbl_plotter_with_the_estimate_in_the_summary(tmp_path, sims) -> None:
    from robocodraw.images import load_rgb
    from robocodraw.pipeline.draw import DrawConfig, draw_photo
    from robocodraw.robot.job import load_job

    photo = load_rgb(REPO / "src" / "robocodraw" / "data" / "examples" / "photo.jpg")
    sim = sims()
    result = draw_photo(photo, tmp_path / "run", config=DrawConfig(robot=f"grbl:{sim.path}", solver="greedy", shading=True, yes=True,
                                                                      compare=True))
    plotter = result.summary["estimated_plotter_s"]
    assert plotter["page"] == "a4" and 0 < plotter["chosen"] <= plotter["greedy"] * 1.5 and plotter["machine"]["accel"] == 500.0
    saved = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert saved["estimated_plotter_s"] == plotter and saved["options"]["plotter"] == "grbl"
    job = load_job(tmp_path / "run")
    assert job.status == "done" and len(sim.polylines) == len(job.plan.strokes) and not sim.overflowed
    assert set(job.plan.layers) <= {1, 2} and job.plan.layers == sorted(job.plan.layers)  # contours, then shading


def test_time_objective_on_a_plotter(tmp_path) -> None:
    from robocodraw.planning import PlanConfig
    from robocodraw.robot.plotter import PlotterModel, plotter_transition_cost

    model = PlotterModel.preset("axidraw")
    cost = plotter_transition_cost(model, 0.5)
    assert cost(np.array([[0.0, 0.0]]), np.array([[0.0, 0.0]]))[0] == pytest.approx(model.pen_lift_s + model.pen_drop_s)
    drawing = layered_drawing()
    plan = plan_layers(drawing, Solver.GREEDY_2OPT, config=PlanConfig(objective="time"), transition_cost=cost)
    assert plan.objective == "time" and plan.ordered_layers() == sorted(plan.ordered_layers())
    drawing.save(tmp_path / "strokes.json")
    code, out, err = invoke("plan", tmp_path / "strokes.json", "--solver", "greedy", "--objective", "time", "--plotter", "axidraw",
                            "--out", tmp_path / "p")
    assert code == 0 and " s, " in out, err


# --- the vpype plug-in ----------------------------------------------------------------------------


def test_vpype_entry_points_name_importable_commands() -> None:
    import importlib
    import tomllib

    import click as click_

    entry = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["entry-points"]["vpype.plugins"]
    assert set(entry) == {"robocodraw", "robocodraw-sketch"}
    for name, target in entry.items():
        module, attr = target.split(":")
        command = getattr(importlib.import_module(module), attr)
        assert isinstance(command, click_.Command) and command.name == name


@pytest.fixture(scope="module")
def vpype_with_plugin():
    import vpype_cli

    from robocodraw.vpype_plugin import robocodraw_command, sketch_command

    for command in (robocodraw_command, sketch_command):
        vpype_cli.cli.add_command(command)
    return vpype_cli


def test_vpype_sketch_command_gives_layers_for_any_vpype_pipeline(tmp_path, vpype_with_plugin) -> None:
    from PIL import Image

    gray = np.full((120, 160), 230, np.uint8)
    gray[20:100, 20:60] = 10
    gray[30:90, 100:102] = 0
    Image.fromarray(gray).save(tmp_path / "image.png")
    out = tmp_path / "out.gcode"
    document = vpype_with_plugin.execute(
        f"robocodraw-sketch --shading --size 10cm --solver greedy {tmp_path / 'image.png'} linemerge layout a4 gwrite --profile gcode {out}")
    assert sorted(document.layers) == [1, 2]
    assert [document.layers[i].property("vp_name") for i in (1, 2)] == ["contours", "shading"]
    width, height = document.bounds()[2] - document.bounds()[0], document.bounds()[3] - document.bounds()[1]
    assert max(width, height) <= 10 * 96 / 2.54 + 1e-6 and document.page_size == pytest.approx((793.7, 1122.5), abs=0.1)
    assert out.exists() and out.read_text().count("G") > 20
    with pytest.raises(Exception, match="unknown solver"):
        vpype_with_plugin.execute(f"robocodraw-sketch --solver best {tmp_path / 'image.png'}")


def test_vpype_robocodraw_command_from_a_photo(tmp_path, vpype_with_plugin) -> None:
    photo = REPO / "src" / "robocodraw" / "data" / "examples" / "photo.jpg"
    document = vpype_with_plugin.execute(f"robocodraw --solver greedy {photo} linemerge layout a4 write {tmp_path / 'out.svg'}")
    assert document.layers[1].property("vp_name") == "contours" and len(document.layers[1]) > 10
    assert 'inkscape:label="contours"' in (tmp_path / "out.svg").read_text()


def test_halt_event_stops_the_plotter(sims) -> None:
    import threading

    from robocodraw.robot.grbl import GrblBackend
    from robocodraw.robot.plotter import build_plotter_program
    from robocodraw.robot.spec import HALTED, RobotFault

    sim = sims()
    halt = threading.Event()
    backend = GrblBackend(sim.path, halt=halt)
    backend.connect()
    done = []
    with pytest.raises(RobotFault, match=HALTED):
        backend.execute(build_plotter_program(plotter_plan(), servo_config()), lambda k: (done.append(k), k == 3 and halt.set()))
    backend.stop()
    backend.close()
    assert done[:4] == [0, 1, 2, 3] and len(done) < 24 and not sim.pen_down
