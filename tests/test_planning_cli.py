"""``robocodraw plan``: outputs, options and bad input (one-line errors, never a traceback)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
from conftest import run_cli

from robocodraw.planning import load_plan


def write_strokes(path, strokes, width=100, height=80):
    path.write_text(json.dumps({"width": width, "height": height, "strokes": strokes}))
    return path


STROKES = [[[10, 10], [20, 10]], [[22, 10], [30, 12]], [[50, 60], [55, 70], [60, 60]], [[90, 5]]]


def test_plan_command_writes_self_contained_plan_and_svg(tmp_path):
    src = write_strokes(tmp_path / "strokes.json", STROKES)
    out = tmp_path / "out"
    proc = run_cli("plan", src, "--solver", "exact", "--seed", "3", "--home", "0,0", "--lift-cost", "20",
                   "--out", out)
    assert proc.returncode == 0, proc.stderr
    data = json.loads((out / "plan.json").read_text())
    assert data["solver"] == "exact" and data["seed"] == 3 and data["home"] == [0.0, 0.0]
    assert data["width"] == 100 and data["height"] == 80 and len(data["strokes"]) == 4
    assert sorted(data["order"]) == [0, 1, 2, 3] and len(data["reversed"]) == 4
    plan = load_plan(out)
    a, b = plan.transitions()
    d = np.hypot(*(b - a).T)
    assert abs(data["cost"] - (d.sum() + 20 * (d > 3).sum())) < 1e-6
    assert data["lifts"] == int((d > 3).sum())
    svg = (out / "plan.svg").read_text()
    assert "stroke-dasharray" in svg
    # the plan itself is a valid input (it holds width, height and strokes)
    proc = run_cli("plan", out / "plan.json", "--solver", "greedy", "--out", tmp_path / "again")
    assert proc.returncode == 0, proc.stderr


def test_time_objective_and_time_limit(tmp_path):
    src = write_strokes(tmp_path / "strokes.json", STROKES)
    proc = run_cli("plan", src, "--objective", "time", "--time-limit", "5", "--out", tmp_path / "t")
    assert proc.returncode == 0, proc.stderr
    data = json.loads((tmp_path / "t" / "plan.json").read_text())
    assert data["objective"] == "time" and 0 < data["cost"] < 60


def one_line_error(proc):
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert proc.stderr.startswith("error:") and proc.stderr.count("\n") == 1, proc.stderr
    assert "Traceback" not in proc.stderr


def test_bad_inputs_give_one_line_errors(tmp_path):
    one_line_error(run_cli("plan", tmp_path / "missing.json", "--out", tmp_path / "o"))
    bad = tmp_path / "bad.json"
    bad.write_text("{ nope")
    one_line_error(run_cli("plan", bad, "--out", tmp_path / "o"))
    bad.write_text(json.dumps({"width": 10, "height": 10, "strokes": [[[1, "NaN"], [2, 2]]]}))
    one_line_error(run_cli("plan", bad, "--out", tmp_path / "o"))
    bad.write_text('{"width": 10, "height": 10, "strokes": [[[1, NaN], [2, 2]]]}')
    one_line_error(run_cli("plan", bad, "--out", tmp_path / "o"))
    bad.write_text('{"width": 10, "height": 10, "strokes": [[[1, Infinity], [2, 2]]]}')
    one_line_error(run_cli("plan", bad, "--out", tmp_path / "o"))
    src = write_strokes(tmp_path / "s.json", STROKES)
    one_line_error(run_cli("plan", src, "--home", "1;2", "--out", tmp_path / "o"))
    one_line_error(run_cli("plan", src, "--time-limit", "-3", "--out", tmp_path / "o"))
    one_line_error(run_cli("plan", src, "--lift-cost", "nan", "--out", tmp_path / "o"))
    (tmp_path / "afile").write_text("x")
    one_line_error(run_cli("plan", src, "--out", tmp_path / "afile"))


def test_single_and_duplicate_drawings_plan_and_an_empty_one_is_refused(tmp_path):
    empty = write_strokes(tmp_path / "empty.json", [])
    proc = run_cli("plan", empty, "--out", tmp_path / "empty")
    one_line_error(proc)
    assert "no strokes" in proc.stderr
    for name, strokes in {"one": [[[5, 5], [9, 9]]], "points": [[[3, 3]], [[3, 3]], [[7, 1]]],
                          "dups": [[[1, 1], [4, 4]]] * 4}.items():
        src = write_strokes(tmp_path / f"{name}.json", strokes)
        proc = run_cli("plan", src, "--out", tmp_path / name)
        assert proc.returncode == 0, (name, proc.stderr)
        plan = load_plan(tmp_path / name)
        assert sorted(plan.order) == list(range(len(strokes)))


def test_command_choices_match_the_solver_enum():
    from robocodraw.cli.gtsp import GTSP_SOLVER_NAMES
    from robocodraw.cli.plan import DEFAULT_SOLVER_NAME, SOLVER_NAMES
    from robocodraw.planning import DEFAULT_SOLVER, Solver
    from robocodraw.planning.gtsp import GTSP_SOLVERS

    assert SOLVER_NAMES == tuple(s.value for s in Solver)
    assert DEFAULT_SOLVER_NAME == DEFAULT_SOLVER.value
    assert GTSP_SOLVER_NAMES == tuple(s.value for s in GTSP_SOLVERS)


def test_lazy_command_table_names_every_command_by_its_own_name():
    from robocodraw.cli.main import LAZY_COMMANDS

    for name, load in LAZY_COMMANDS.items():
        assert name in [command.name for command in load()], name
    assert {command.name for load in set(LAZY_COMMANDS.values()) for command in load()} == set(LAZY_COMMANDS)


def test_plan_command_loads_neither_other_commands_nor_the_matrix_solvers(tmp_path):
    src = write_strokes(tmp_path / "strokes.json", STROKES)
    code = ("import sys, robocodraw.planning; print('numba' in sys.modules); from robocodraw.cli.main import cli; "
            f"cli.main(['-q', 'plan', {str(src)!r}, '--out', {str(tmp_path / 'o')!r}], standalone_mode=False); "
            "print(' '.join(m for m in ('robocodraw.cli.sketch', 'robocodraw.cli.style', 'robocodraw.cli.robot', "
            "'robocodraw.cli.serve', 'robocodraw.planning._kernels', 'robocodraw.planning._rkga_kernels') "
            "if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.split("\n")[:2] == ["False", ""]
    assert load_plan(tmp_path / "o").solver == "sparse"


def test_default_solver_reports_progress_and_help_states_the_lkh_licence(tmp_path):
    rng = np.random.default_rng(0)
    strokes = [[[float(x), float(y)], [float(x) + 3, float(y) + 2]] for x, y in rng.uniform(0, 500, (3000, 2))]
    src = write_strokes(tmp_path / "strokes.json", strokes, 510, 510)
    proc = run_cli("-v", "plan", src, "--time-limit", "1.5", "--out", tmp_path / "o")
    assert proc.returncode == 0, proc.stderr
    assert "planning (% of the time limit): " in proc.stderr
    assert json.loads((tmp_path / "o" / "plan.json").read_text())["solver"] == "sparse"
    help_text = " ".join(run_cli("plan", "--help").stdout.split())
    assert "non-commercial" in help_text and "robocodraw[lkh]" in help_text and "[default: auto]" in help_text
