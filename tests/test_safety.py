"""Safety and robustness: crafted files and options end in one ``error:`` line, never a traceback,
a NaN in a written file, or a pose off the board or beyond the absolute UR5 limits.

The command line runs in-process (click's runner) so that the table stays fast; every input is
generated here.
"""

from __future__ import annotations

import errno
import fcntl
import json
import math
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from robot_fixtures import parse_urscript, random_strokes, write_plan

from robocodraw.cli.main import cli
from robocodraw.errors import RobocodrawError
from robocodraw.files import LOCK_FILE, folder_lock, read_json, write_json
from robocodraw.robot import limits
from robocodraw.robot.board import BoardConfig, default_board, save_board
from robocodraw.robot.plan import PlanStrokes
from robocodraw.robot.program import build_program, check_program
from robocodraw.robot.urscript import program_to_urscript

GOOD_POINTS = ("0.1,-0.6,0.01", "0.4,-0.6,0.01", "0.1,-0.3,0.01")


def invoke(*args) -> tuple[int, str, str]:
    """Run ``robocodraw ARGS`` in this process; return exit code, stdout and stderr."""
    result = CliRunner().invoke(cli, [str(a) for a in args], prog_name="robocodraw")
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception  # a traceback: fail with it
    return result.exit_code, result.stdout, result.stderr


def one_error(*args) -> str:
    code, _, err = invoke(*args)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: "), (code, err)
    return lines[0]


def _png_claiming(width: int, height: int) -> bytes:
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)) + chunk(b"IEND", b"")


def _board_toml(tmp: Path, section: str, line: str) -> Path:
    path = tmp / "board.toml"
    save_board(default_board(), path)
    text = path.read_text()
    key = line.split("=")[0].strip()
    lines = [raw for raw in text.splitlines() if not raw.startswith(f"{key} =")]
    at = lines.index(f"[{section}]") + 1
    path.write_text("\n".join(lines[:at] + [line] + lines[at:]) + "\n")
    return path


def _strokes_file(tmp: Path, text: str) -> Path:
    path = tmp / "strokes.json"
    path.write_text(text)
    return path


@pytest.fixture
def plan_dir(tmp_path) -> Path:
    write_plan(tmp_path / "plan", random_strokes(12, seed=3))
    return tmp_path / "plan"


BOARD_CASES = [
    ("layout", "center_m = [nan, nan]", "center_m"),
    ("layout", "rotation_deg = nan", "rotation_deg"),
    ("layout", "size_m = inf", "size_m"),
    ("pen", "depth_m = nan", "depth_m"),
    ("pen", "depth_m = 1.0", "depth_m"),
    ("pen", "lift_m = nan", "lift_m"),
    ("pen", "safe_height_m = nan", "safe_height_m"),
    ("motion", "blend_radius_m = nan", "blend_radius_m"),
    ("motion", "travel_speed = 1e9", "travel_speed"),
    ("motion", "draw_speed = true", "draw_speed"),
    ("board", "width_m = inf", "width_m"),
    ("board", "width_m = 300.0", "width_m"),
    ("board", 'height_m = "0.3"', "height_m"),
    ("board", "z_min_m = -inf", "z_min_m"),
    ("board", "max_speed = inf", "max_speed"),
    ("board", "max_accel = 1e9", "max_accel"),
    ("board", "origin = [nan, 0.0, 0.0]", "origin"),
    ("board", "y_axis = [0.0, -1.0, 0.0]", "points down"),
    ("board", "flatness_m = 0.006", "flatness"),  # above the 5 mm lift: the pen would touch between strokes
    ("board", "flatness_m = nan", "flatness_m"),
    ("pen", "curve_tolerance_m = 0.0", "curve_tolerance_m"),
    ("pen", "curve_tolerance_m = nan", "curve_tolerance_m"),
    ("pen", "curve_tolerance_m = -0.001", "curve_tolerance_m"),
    ("pen", 'smooth = "yes"', "smooth"),
]


@pytest.mark.parametrize("section, line, expected", BOARD_CASES, ids=[c[1] for c in BOARD_CASES])
def test_crafted_board_file_is_refused(tmp_path, plan_dir, section, line, expected) -> None:
    board = _board_toml(tmp_path, section, line)
    message = one_error("run", plan_dir, "--board", board, "--dry-run", "--out", tmp_path / "job")
    assert expected in message


def test_board_out_of_reach_is_refused_on_every_run(tmp_path, plan_dir) -> None:
    far = _board_toml(tmp_path, "board", "origin = [-0.15, -1.2, 0.0]")
    assert "outside the UR5 workspace" in one_error("run", plan_dir, "--board", far, "--dry-run", "--out", tmp_path / "j")
    near = _board_toml(tmp_path, "board", "origin = [-0.15, -0.1, 0.0]")  # over the base
    assert "outside the UR5 workspace" in one_error("estimate", plan_dir, "--board", near)


def _job(tmp_path: Path, plan_dir: Path, robot: str = "sim") -> Path:
    code, _, err = invoke("run", plan_dir, "--robot", robot, "--speed", "0", "--no-preview", "--out", tmp_path / "job")
    assert code == 0, err
    return tmp_path / "job" / "job.json"


@pytest.mark.parametrize("edit, expected", [
    (lambda d: d["plan"].__setitem__("home", "NaN"), "not a number JSON allows"),
    (lambda d: d["plan"].__setitem__("home", [1e300, 0]), "home"),
    (lambda d: d["board"]["layout"].__setitem__("center_m", [1e9, 0.1]), "center_m"),
    (lambda d: d["board"]["pen"].__setitem__("depth_m", 0.5), "depth_m"),
    (lambda d: d.__setitem__("strokes_done", True), "strokes_done"),
    (lambda d: d.__setitem__("strokes_done", 1.0), "strokes_done"),
    (lambda d: d.__setitem__("robot", "urscript:../elsewhere/x.script"), "does not choose where files are written"),
], ids=["nan-home", "far-home", "far-centre", "deep-pen", "bool-done", "float-done", "urscript-path"])
def test_crafted_job_file_is_refused(tmp_path, plan_dir, edit, expected) -> None:
    path = _job(tmp_path, plan_dir)
    data = json.loads(path.read_text())
    data["strokes_done"], data["status"] = 0, "interrupted"
    edit(data)
    path.write_text(json.dumps(data).replace('"NaN"', "NaN"))
    assert expected in one_error("resume", path.parent, "--speed", "0", "--no-preview")
    assert not (tmp_path / "elsewhere").exists()


STROKES_CASES = {
    "infinite-width": ('{"width": Infinity, "height": 10, "strokes": [[[1, 1], [2, 2]]]}', "Infinity"),
    "fractional-width": ('{"width": 0.5, "height": 10, "strokes": [[[1, 1], [2, 2]]]}', "width"),
    "boolean-width": ('{"width": true, "height": 10, "strokes": [[[1, 1], [2, 2]]]}', "width"),
    "huge-coordinate": ('{"width": 10, "height": 10, "strokes": [[[1e300, 1], [2, 2]]]}', "beyond"),
    "boolean-point": ('{"width": 10, "height": 10, "strokes": [[[true, false], [2, 2]]]}', "stroke 0"),
    "empty-drawing": ('{"width": 10, "height": 10, "strokes": []}', "no strokes"),
    "deep-nesting": ("[" * 100000 + "]" * 100000, "nested too deeply"),
}


@pytest.mark.parametrize("case", list(STROKES_CASES))
@pytest.mark.parametrize("command", ["plan", "run", "estimate", "export"])
def test_crafted_strokes_file_is_refused(tmp_path, case, command) -> None:
    text, expected = STROKES_CASES[case]
    src = _strokes_file(tmp_path, text)
    args = {
        "plan": ("plan", src, "--out", tmp_path / "o"),
        "run": ("run", src, "--out", tmp_path / "o"),
        "estimate": ("estimate", src),
        "export": ("export", src, "--format", "gcode", "--out", tmp_path / "o.gcode"),
    }[command]
    assert expected in one_error(*args)
    assert not (tmp_path / "o").exists() and not (tmp_path / "o.gcode").exists()


def _strokes(tmp_path: Path) -> Path:
    return _strokes_file(tmp_path, json.dumps({"width": 64, "height": 64, "strokes": [[[5, 5], [30, 40]], [[50, 10], [10, 50]]]}))


def test_bad_options_are_refused_in_one_line(tmp_path, plan_dir) -> None:
    src = _strokes(tmp_path)
    gcode = tmp_path / "d.gcode"
    assert "--seed" in one_error("plan", src, "--seed", "-1", "--out", tmp_path / "o")
    assert "--seed" in one_error("plan", src, "--seed", "1.5", "--out", tmp_path / "o")
    assert "--time-limit" in one_error("plan", src, "--time-limit", "inf", "--out", tmp_path / "o")
    assert "--lift-cost" in one_error("plan", src, "--lift-cost", "1e308", "--out", tmp_path / "o")
    assert "--simplify" in one_error("sketch", tmp_path / "none.png", "--simplify", "nan", "--out", tmp_path / "s")
    assert "--draw-feed" in one_error("export", plan_dir, "--format", "gcode", "--draw-feed", "nan", "--out", gcode)
    assert "--margin-mm" in one_error("export", plan_dir, "--format", "svg", "--margin-mm", "-inf", "--out", gcode)
    assert "page 'nanxnan'" in one_error("export", plan_dir, "--format", "gcode", "--page", "nanxnan", "--out", gcode)
    assert "page '0x10'" in one_error("export", plan_dir, "--format", "gcode", "--page", "0x10", "--out", gcode)
    assert "--speed" in one_error("run", plan_dir, "--speed", "nan", "--out", tmp_path / "j")
    assert "--tool-length" in one_error("estimate", plan_dir, "--check-reach", "--tool-length", "inf")
    assert "--rows" in one_error("eval-gan", "--faces", tmp_path, "--avatars", tmp_path, "--rows", "0")
    assert "--n" in one_error("make-avatars", "--n", "0", "--out", tmp_path / "a")
    assert "--seed" in one_error("gtsp", tmp_path / "x.gtsp", "--seed", "-1")
    assert "--speed" in one_error("draw", tmp_path / "p.png", "--speed", "nan", "--out", tmp_path / "d")
    assert not gcode.exists() and not (tmp_path / "o").exists()


def test_unwritable_out_is_one_line(tmp_path, plan_dir) -> None:
    (tmp_path / "file").write_text("x")
    under_file = tmp_path / "file" / "sub"
    src = _strokes(tmp_path)
    assert "cannot write" in one_error("plan", src, "--out", under_file)
    assert "cannot write" in one_error("export", plan_dir, "--format", "svg", "--out", under_file)
    assert "cannot write" in one_error("export", plan_dir, "--format", "gcode", "--out", tmp_path)  # a folder
    assert "cannot write" in one_error("calibrate", "--from-poses", *GOOD_POINTS, "--out", under_file)
    assert "cannot write" in one_error("run", plan_dir, "--speed", "0", "--out", under_file)
    assert "cannot" in one_error("run", plan_dir, "--robot", f"urscript:{under_file}", "--out", tmp_path / "j")
    assert "cannot" in one_error("make-avatars", "--n", "1", "--size", "64", "--out", under_file)
    from PIL import Image

    Image.fromarray(np.full((64, 64, 3), 128, np.uint8)).save(tmp_path / "face.png")
    assert "cannot" in one_error("draw", tmp_path / "face.png", "--out", under_file)
    assert "cannot" in one_error("avatar", tmp_path / "face.png", "--no-align", "--out", under_file / "a.png")


def test_lkh_gets_a_default_time_limit(monkeypatch) -> None:
    import robocodraw.planning.lkh as lkh
    from robocodraw.drawing import Drawing
    from robocodraw.planning import Solver, plan_drawing
    from robocodraw.planning.solvers import default_time_limit

    seen = []
    real = lkh.solve_lkh

    def spy(problem, upper, seed=0, time_limit=None, runs=1):
        seen.append(time_limit)
        return real(problem, upper, seed=seed, time_limit=time_limit, runs=runs)

    monkeypatch.setattr(lkh, "solve_lkh", spy)
    plan_drawing(Drawing(256, 256, [np.array(s) for s in random_strokes(20, seed=4)]), Solver.LKH)
    assert len(seen) == 1 and 0 < seen[0] <= default_time_limit(21, dense=True)


def test_disk_full_is_one_line(tmp_path, plan_dir, monkeypatch) -> None:
    import robocodraw.files

    def full(fd: int) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(robocodraw.files.os, "fsync", full)
    assert "No space left on device" in one_error("plan", _strokes(tmp_path), "--solver", "greedy", "--out", tmp_path / "o")
    assert "No space left on device" in one_error("calibrate", "--from-poses", *GOOD_POINTS, "--out", tmp_path / "b.toml")
    assert not list(tmp_path.glob("o/.*.tmp"))


def test_huge_image_header_fails_fast(tmp_path) -> None:
    import time

    (tmp_path / "huge.png").write_bytes(_png_claiming(10000, 10000))
    start = time.perf_counter()
    assert "10000x10000" in one_error("sketch", tmp_path / "huge.png", "--out", tmp_path / "o")
    assert time.perf_counter() - start < 2.0


@pytest.mark.parametrize("config, expected", [
    ({"size": 60000, "ngf": 32, "n_blocks": 4}, "config size"),
    ({"size": 128, "ngf": 10**6, "n_blocks": 4}, "config ngf"),
    ({"size": 128, "ngf": 32, "n_blocks": 10**4}, "config n_blocks"),
    ({"size": 127.5, "ngf": 32, "n_blocks": 4}, "config size"),
    ({"size": 130, "ngf": 32, "n_blocks": 4}, "multiple of 4"),
])
def test_absurd_model_sizes_are_refused_before_building(tmp_path, config, expected) -> None:
    from robocodraw.style.inference import load_generator
    from robocodraw.style.model_files import MODEL_FORMAT

    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "model.json").write_text(json.dumps({"format": MODEL_FORMAT, "config": config}))
    with pytest.raises(RobocodrawError, match=expected):
        load_generator(tmp_path / "m")


def test_gtsp_bad_weights_are_refused(tmp_path) -> None:
    head = "NAME: t\nTYPE: GTSP\nDIMENSION: 3\nGTSP_SETS: 3\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: UPPER_ROW\nEDGE_WEIGHT_SECTION\n"
    sets = "GTSP_SET_SECTION\n1 1 -1\n2 2 -1\n3 3 -1\nEOF\n"
    for weights, expected in (("4 -2 5", "negative"), ("4 inf 5", "finite"), ("4 nan 5", "finite")):
        (tmp_path / "t.gtsp").write_text(head + weights + "\n" + sets)
        assert expected in one_error("gtsp", tmp_path / "t.gtsp", "--solver", "greedy")


def test_calibration_refuses_mirrored_points_and_millimetres(tmp_path) -> None:
    out = tmp_path / "board.toml"
    mirrored = ("0.1,-0.3,0.01", "0.4,-0.3,0.01", "0.1,-0.6,0.01")  # +y taught on the wrong side
    assert "points down" in one_error("calibrate", "--from-poses", *mirrored, "--out", out)
    millimetres = ("100,-600,10", "400,-600,10", "100,-300,10")
    assert "millimetres" in one_error("calibrate", "--from-poses", *millimetres, "--out", out)
    too_big = ("-0.6,-0.1,0", "0.6,-0.1,0", "-0.6,0.9,0")
    assert "width_m" in one_error("calibrate", "--from-poses", *too_big, "--out", out)
    far = ("0.3,-0.8,0.0", "0.6,-0.8,0.0", "0.3,-0.5,0.0")
    assert "outside the UR5 workspace" in one_error("calibrate", "--from-poses", *far, "--out", out)
    assert not out.exists()


def test_second_process_on_a_locked_folder_is_refused(tmp_path, plan_dir) -> None:
    folder = tmp_path / "job"
    folder.mkdir()
    with open(folder / LOCK_FILE, "a+") as other:  # another open file description: as another process
        fcntl.flock(other.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert "in use by another robocodraw process" in one_error("run", plan_dir, "--speed", "0", "--out", folder)
        from robocodraw.pipeline.draw import draw_photo

        with pytest.raises(RobocodrawError, match="in use by another"):
            draw_photo(np.zeros((8, 8, 3), np.uint8), folder)
    with folder_lock(folder), folder_lock(folder):  # nested use in one process
        pass
    assert not (folder / "job.json").exists()


def test_draw_checks_options_before_any_stage(tmp_path) -> None:
    from robocodraw.pipeline.draw import DrawConfig, draw_photo

    bad = _board_toml(tmp_path, "pen", "lift_m = nan")
    with pytest.raises(RobocodrawError, match="lift_m"):
        draw_photo(np.zeros((64, 64, 3), np.uint8), tmp_path / "run", config=DrawConfig(board=bad))
    with pytest.raises(RobocodrawError, match="time limit"):
        draw_photo(np.zeros((64, 64, 3), np.uint8), tmp_path / "run", config=DrawConfig(time_limit=math.nan))
    with pytest.raises(ValueError):
        draw_photo(np.zeros((64, 64, 3), np.uint8), tmp_path / "run", config=DrawConfig(solver="fastest"))
    assert not (tmp_path / "run").exists()


def test_resume_with_changed_options_is_refused(tmp_path) -> None:
    from robocodraw.pipeline.draw import DrawConfig, _check_same_options, checked_options

    _, before = checked_options(DrawConfig(solver="lkh"))
    _check_same_options(tmp_path, before, checked_options(DrawConfig(solver="lkh", speed=5.0, yes=True))[1])
    with pytest.raises(RobocodrawError, match="another `solver`"):
        _check_same_options(tmp_path, before, checked_options(DrawConfig(solver="greedy"))[1])
    moved = tmp_path / "moved.toml"
    save_board(BoardConfig.from_dict({"layout": {"size_m": 0.2}}), moved)
    with pytest.raises(RobocodrawError, match="another board file"):
        _check_same_options(tmp_path, before, checked_options(DrawConfig(solver="lkh", board=moved))[1])


def test_gcode_check_and_export_confinement(tmp_path) -> None:
    from robocodraw.robot.export import ExportFormat, check_gcode, export_plan

    check_gcode("G21\nG1 X10.000 Y20.000 F2000\nM3 S1000 ; banana\n", 100, 100)
    for text in ("G1 X10 Y20 Fnan", "G1 X500.0 Y2", "G1 X1 Y-3.5", "G1 Xinf Y0"):
        with pytest.raises(RobocodrawError, match="G-code line 1"):
            check_gcode(text, 100, 100)
    far = PlanStrokes(64, 64, [np.array([[5.0, 5.0], [30000.0, 40.0]])])
    with pytest.raises(RobocodrawError, match="leave the"):
        export_plan(far, ExportFormat.GCODE, tmp_path / "x.gcode")
    assert not (tmp_path / "x.gcode").exists()


def test_json_never_holds_nan_or_infinity(tmp_path) -> None:
    with pytest.raises(RobocodrawError, match="NaN or infinite"):
        write_json(tmp_path / "x.json", {"cost": math.inf})
    assert not (tmp_path / "x.json").exists()
    (tmp_path / "y.json").write_text('{"cost": -Infinity}')
    with pytest.raises(RobocodrawError, match="Infinity"):
        read_json(tmp_path / "y.json")


def _check_urscript_inside_limits(text: str, config: BoardConfig) -> None:
    moves = parse_urscript(text)
    assert moves
    pose = np.array([m["pose"] for m in moves])
    assert np.isfinite(pose).all() and "nan" not in text.lower() and "inf" not in text.lower()
    uvz = config.board.from_base(pose[:, :3])
    tol = 1e-5
    assert (uvz[:, 0] >= -tol).all() and (uvz[:, 0] <= config.board.width_m + tol).all()
    assert (uvz[:, 1] >= -tol).all() and (uvz[:, 1] <= config.board.height_m + tol).all()
    assert (uvz[:, 2] >= -limits.MAX_PEN_DEPTH_M - tol).all() and (uvz[:, 2] <= limits.MAX_LIFT_M + tol).all()
    assert np.linalg.norm(pose[:, :3] - limits.SHOULDER, axis=1).max() <= limits.MAX_REACH_M + tol
    linear = [m for m in moves if m["cmd"] == "movel"]
    assert max(m["v"] for m in linear) <= limits.MAX_TCP_SPEED and max(m["a"] for m in linear) <= limits.MAX_TCP_ACCEL


SPECIALS = [math.nan, math.inf, -math.inf, 1e9, -1e9, 0.0, -0.001, True, "0.1", None, [0.1]]


def test_fuzzed_board_values_never_reach_urscript() -> None:
    """Seeded random board files: each is refused in one line, or gives URScript inside every limit."""
    rng = np.random.default_rng(10)
    base = default_board().to_dict()
    plan = PlanStrokes(256, 256, [np.array(s) for s in random_strokes(6, seed=1)])
    counts = {"refused": 0, "written": 0}
    for trial in range(400):
        data = json.loads(json.dumps(base))
        for _ in range(int(rng.integers(1, 4))):
            section = str(rng.choice(sorted(data)))
            key = str(rng.choice(sorted(data[section])))
            old = data[section][key]
            pick = rng.random()
            if pick < 0.5:
                value = SPECIALS[int(rng.integers(len(SPECIALS)))]
            elif isinstance(old, list):
                value = [float(v) * float(rng.uniform(0.5, 1.5)) for v in old]
            else:
                value = float(old) * float(rng.choice([0.5, 0.9, 1.1, 2.0, 10.0]))
            if isinstance(old, list) and not isinstance(value, list) and pick < 0.75:
                value = [value] * len(old)
            data[section][key] = value
        try:
            config = BoardConfig.from_dict(data, source=f"trial {trial}")
            program = build_program(plan, config)
            check_program(program)
        except RobocodrawError as exc:
            assert "\n" not in str(exc)
            counts["refused"] += 1
            continue
        _check_urscript_inside_limits(program_to_urscript(program), config)
        counts["written"] += 1
    assert counts["refused"] > 100 and counts["written"] > 20, counts


def test_non_finite_program_is_never_written() -> None:
    plan = PlanStrokes(256, 256, [np.array(s) for s in random_strokes(4, seed=2)])
    config = default_board()
    for mutate in (lambda p: p.moves[1].targets.__setitem__((0, 0), math.nan),
                   lambda p: setattr(p.moves[2], "speed", math.inf),
                   lambda p: p.moves[2].blend.__setitem__(0, math.nan),
                   lambda p: p.start.__setitem__(2, 5.0)):
        program = build_program(plan, config)
        mutate(program)
        with pytest.raises(RobocodrawError, match="refused"):
            program_to_urscript(program)
    config.motion.draw_speed = 50.0  # a dataclass changed after its checks
    with pytest.raises(RobocodrawError, match="exceed"):
        program_to_urscript(build_program(plan, config))
    with pytest.raises(RobocodrawError, match="draw_speed"):
        BoardConfig.from_dict({"motion": {"draw_speed": limits.MAX_TCP_SPEED * 1.01}})


def test_absolute_limits_bound_every_board() -> None:
    top = {"board": {"max_speed": limits.MAX_TCP_SPEED, "max_accel": limits.MAX_TCP_ACCEL,
                     "z_min_m": -limits.MAX_PEN_DEPTH_M, "z_max_m": limits.MAX_LIFT_M}}
    BoardConfig.from_dict(top)  # the limits themselves are allowed
    for key, over in (("max_speed", 1.01), ("max_accel", 1.01), ("z_max_m", 1.01), ("z_min_m", 1.01)):
        data = json.loads(json.dumps(top))
        data["board"][key] *= over
        with pytest.raises(RobocodrawError, match=key):
            BoardConfig.from_dict(data)


def _mutate(data, rng) -> None:
    """Replace one random leaf or list of a nested JSON value by a special value (in place)."""
    node = data
    while True:
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))
        if not keys:
            return
        key = keys[int(rng.integers(len(keys)))]
        child = node[key]
        if isinstance(child, (dict, list)) and child and rng.random() < 0.7:
            node = child
            continue
        specials = SPECIALS + [-1, 10**12, 2**63, 0.5, "", {}, [], [[0, 0]]]
        node[key] = specials[int(rng.integers(len(specials)))]
        return


@pytest.mark.parametrize("kind", ["plan", "job"])
def test_fuzzed_plan_and_job_files_never_reach_urscript(tmp_path, kind) -> None:
    """Seeded mutations of a valid plan.json or job.json: refused in one line, or URScript inside every limit."""
    from robocodraw.robot.job import JOB_FILE, Job, load_job
    from robocodraw.robot.plan import load_plan_strokes as load_plan

    rng = np.random.default_rng(20 if kind == "plan" else 21)
    path = write_plan(tmp_path / "base", random_strokes(5, seed=6, size=64, step=2.0), width=64, height=64, home=(0, 64))
    if kind == "job":
        Job(tmp_path / "base", load_plan(path), default_board(), "sim").save()
        path = tmp_path / "base" / JOB_FILE
    original = json.loads(path.read_text())
    counts = {"refused": 0, "written": 0}
    for trial in range(150):
        data = json.loads(json.dumps(original))
        for _ in range(int(rng.integers(1, 3))):
            _mutate(data, rng)
        folder = tmp_path / f"t{trial}"
        folder.mkdir()
        (folder / path.name).write_text(json.dumps(data))
        try:
            if kind == "plan":
                plan, config = load_plan(folder / path.name), default_board()
            else:
                job = load_job(folder)
                plan, config = job.plan, job.config
            program = build_program(plan, config)
            text = program_to_urscript(program)
        except RobocodrawError as exc:
            assert "\n" not in str(exc)
            counts["refused"] += 1
            continue
        _check_urscript_inside_limits(text, config)
        counts["written"] += 1
    assert counts["refused"] > 30 and counts["written"] > 5, counts


@pytest.mark.parametrize(
    "args, words",
    [
        (["plan", "--bogus", "x"], "No such option '--bogus'"),
        (["plan"], "Missing argument 'STROKES_FILE'"),
        (["frob"], "No such command 'frob'"),
        (["sketch", "x.png", "--out", "o", "--edges", "pencil"], "'pencil' is not one of"),
    ],
)
def test_usage_errors_are_one_line_with_status_2(args, words):
    from conftest import run_cli

    proc = run_cli(*args)
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], proc.stderr
    assert "--help" in lines[0] and "Traceback" not in proc.stderr


# --raise-limit: the explicit, loud way past the UR5 limits (a UR10 reaches 1.3 m)

FAR_ORIGIN = "origin = [-0.15, -1.15, 0.0]"  # a 0.30 m board whose centre is 1.0 m from the base
RAISED_REACH = ("--raise-limit", "max_reach_m=1.3")
REACH_WARNING = "WARNING: safety limit max_reach_m raised from 0.85 to 1.3 m"


def _warnings(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("WARNING:")]


def error_after_warnings(*args) -> str:
    """The one ``error:`` line of a command given ``--raise-limit``, after its ``WARNING:`` lines."""
    code, _, err = invoke(*args)
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith("WARNING: safety limit")]
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: ") and _warnings(err), (code, err)
    return lines[0]


def test_far_board_needs_a_raised_reach_and_every_pose_stays_inside_it(tmp_path, plan_dir) -> None:
    from conftest import run_cli

    far = _board_toml(tmp_path, "board", FAR_ORIGIN)
    refused = run_cli("run", plan_dir, "--board", far, "--dry-run", "--out", tmp_path / "j")
    assert refused.returncode == 2 and "outside the UR5 workspace" in refused.stderr and not _warnings(refused.stderr)
    script = tmp_path / "far.script"
    done = run_cli("run", plan_dir, "--board", far, "--robot", f"urscript:{script}", "--out", tmp_path / "job", *RAISED_REACH)
    assert done.returncode == 0, done.stderr
    assert [w.startswith(REACH_WARNING) for w in _warnings(done.stderr)] == [True]
    assert json.loads((tmp_path / "job" / "job.json").read_text())["raised_limits"] == {"max_reach_m": 1.3}
    pose = np.array([m["pose"] for m in parse_urscript(script.read_text())])
    reach = np.linalg.norm(pose[:, :3] - limits.SHOULDER, axis=1)
    assert reach.max() <= 1.3 and reach.max() > limits.MAX_REACH_M  # beyond the UR5, inside the raised limit
    assert np.hypot(pose[:, 0], pose[:, 1]).min() >= limits.MIN_RADIUS_M


def test_raised_limits_still_bound_urscript_and_stop_at_the_ceiling() -> None:
    from robocodraw.robot.board import load_board
    from robocodraw.robot.limits import CEILINGS, SafetyLimits, raise_limits

    raised = raise_limits({"max_tcp_speed": 1.5, "max_reach_m": 1.3})
    config = BoardConfig.from_dict({"board": {"origin": [-0.15, -1.15, 0.0], "max_speed": 1.5},
                                    "motion": {"travel_speed": 1.5}}, limits=raised)
    plan = PlanStrokes(256, 256, [np.array(s) for s in random_strokes(8, seed=4)])
    moves = parse_urscript(program_to_urscript(build_program(plan, config, limits=raised)))
    pose = np.array([m["pose"] for m in moves])
    assert np.linalg.norm(pose[:, :3] - limits.SHOULDER, axis=1).max() <= 1.3
    assert max(m["v"] for m in moves if m["cmd"] == "movel") == 1.5
    with pytest.raises(RobocodrawError, match="UR5 workspace"):  # the same board under the UR5 limits
        check_program(build_program(plan, config))
    with pytest.raises(RobocodrawError, match="travel_speed"):  # a board file cannot raise a limit by itself
        BoardConfig.from_dict({"motion": {"travel_speed": 1.5}})
    with pytest.raises(RobocodrawError, match="max_reach_m"):
        raise_limits({"max_reach_m": CEILINGS["max_reach_m"] * 1.01})
    with pytest.raises(RobocodrawError, match="max_reach_m"):  # nothing exceeds a ceiling, not even the dataclass
        SafetyLimits(max_reach_m=2.0)
    with pytest.raises(RobocodrawError, match="min_radius_m"):  # a lower limit can only be made stricter
        SafetyLimits(min_radius_m=0.1)
    assert raised.raised() == {"max_tcp_speed": 1.5, "max_reach_m": 1.3} and SafetyLimits().raised() == {}
    assert load_board(None, raised) == load_board(None)


@pytest.mark.parametrize("value, words", [
    ("max_reach_m=1.8", "at most 1.75"),
    ("max_reach_m=nan", "finite"),
    ("max_reach_m=inf", "finite"),
    ("max_reach_m=0.8", "above 0.85"),
    ("max_reach_m=0.85", "above 0.85"),
    ("max_reach_m=far", "must be a number"),
    ("max_reech_m=1.3", "unknown safety limit 'max_reech_m'"),
    ("min_radius_m=0.1", "unknown safety limit 'min_radius_m'"),
    ("max_reach_m", "NAME=VALUE"),
], ids=["ceiling", "nan", "inf", "below", "default", "text", "typo", "lower-limit", "no-value"])
def test_bad_raise_limit_is_one_line(tmp_path, plan_dir, value, words) -> None:
    message = one_error("run", plan_dir, "--raise-limit", value, "--dry-run", "--out", tmp_path / "j")
    assert words in message and "--raise-limit" in message
    assert not (tmp_path / "j").exists()


@pytest.mark.parametrize("command", ["resume", "estimate", "calibrate", "draw", "serve"])
def test_every_ur_command_takes_raise_limit(tmp_path, plan_dir, command) -> None:
    args = {
        "resume": ["resume", tmp_path / "job"],
        "estimate": ["estimate", plan_dir],
        "calibrate": ["calibrate", "--from-poses", *GOOD_POINTS, "--out", tmp_path / "b.toml"],
        "draw": ["draw", "--camera", "0", "--out", tmp_path / "run"],
        "serve": ["serve"],
    }[command]
    assert "unknown safety limit 'max_speed'" in one_error(*args, "--raise-limit", "max_speed=2")
    assert "given twice" in one_error(*args, *RAISED_REACH, *RAISED_REACH)
    assert not any(p.exists() for p in (tmp_path / "b.toml", tmp_path / "run"))


def test_raise_limit_is_refused_for_a_plotter(tmp_path, plan_dir) -> None:
    assert "plotter" in one_error("estimate", plan_dir, "--plotter", "grbl", *RAISED_REACH)  # before any warning
    assert "plotter" in one_error("run", plan_dir, "--robot", "grbl:/dev/null", "--out", tmp_path / "j", *RAISED_REACH)


def test_resume_needs_the_same_raised_limits(tmp_path, plan_dir) -> None:
    from conftest import run_cli

    far = _board_toml(tmp_path, "board", FAR_ORIGIN)
    job = tmp_path / "job"
    assert run_cli("run", plan_dir, "--board", far, "--speed", "0", "--no-preview", "--out", job, *RAISED_REACH).returncode == 0
    data = json.loads((job / "job.json").read_text())
    data["strokes_done"], data["status"] = 3, "interrupted"
    (job / "job.json").write_text(json.dumps(data))
    refused = run_cli("resume", job, "--speed", "0", "--no-preview")
    assert refused.returncode == 2 and refused.stderr.splitlines() == [
        f"error: {job / 'job.json'} was made with raised safety limits: raise max_reach_m=1.3 again "
        "(given: none raised)"]
    other = error_after_warnings("resume", job, "--raise-limit", "max_reach_m=1.2")
    assert "raise max_reach_m=1.3 again (given: max_reach_m=1.2)" in other
    assert json.loads((job / "job.json").read_text())["strokes_done"] == 3  # nothing ran
    done = run_cli("resume", job, "--speed", "0", "--no-preview", *RAISED_REACH)
    assert done.returncode == 0, done.stderr
    assert [w.startswith(REACH_WARNING) for w in _warnings(done.stderr)] == [True]
    assert json.loads((job / "job.json").read_text())["strokes_done"] == 12


@pytest.mark.parametrize("record, words", [
    ({"max_reach_m": 1.3}, "raise max_reach_m=1.3 again"),
    ({"max_reach_m": 5.0}, "at most 1.75"),
    ({"max_reach_m": "1.3"}, "max_reach_m"),
    ({"shoulder": 1.0}, "unknown safety limit"),
    ([1.3], "raised_limits"),
], ids=["raised", "over-ceiling", "text", "unknown", "list"])
def test_a_job_file_cannot_raise_a_limit(tmp_path, plan_dir, record, words) -> None:
    path = _job(tmp_path, plan_dir)
    data = json.loads(path.read_text())
    assert data["raised_limits"] == {}
    data["strokes_done"], data["status"], data["raised_limits"] = 0, "interrupted", record
    path.write_text(json.dumps(data))
    assert words in one_error("resume", path.parent, "--speed", "0", "--no-preview")
    assert "made with the UR5 safety limits" in error_after_warnings("resume", _job(tmp_path / "b", plan_dir).parent, *RAISED_REACH)


def test_draw_and_booth_carry_the_raised_limits(tmp_path) -> None:
    from robocodraw.booth import BoothConfig
    from robocodraw.pipeline.draw import DrawConfig, _check_same_options, checked_options
    from robocodraw.robot.limits import raise_limits

    raised = raise_limits({"max_reach_m": 1.3})
    _, before = checked_options(DrawConfig(limits=raised))
    assert before["raised_limits"] == {"max_reach_m": 1.3}
    with pytest.raises(RobocodrawError, match="another set of safety limits"):
        _check_same_options(tmp_path, before, checked_options(DrawConfig())[1])
    assert BoothConfig(limits=raised).draw_config().limits == raised
    with pytest.raises(RobocodrawError, match="pen plotter has none"):
        checked_options(DrawConfig(robot="grbl:/dev/ttyUSB0", limits=raised))
