"""Pen plotters: layers through the chain, the plotter time model, GRBL streaming on a simulated
controller (a pseudo-terminal), resume after a pulled cable, and the vpype plug-in."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from click.testing import CliRunner
from robot_fixtures import random_strokes

from robocodraw.cli.main import cli
from robocodraw.drawing import Drawing, Layer, Plan
from robocodraw.errors import RobocodrawError
from robocodraw.layers import plan_layers
from robocodraw.planning import Solver
from robocodraw.robot.export import ExportFormat, PageLayout, export_plan, page_transform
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
