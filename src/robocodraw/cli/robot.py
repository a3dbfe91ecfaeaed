"""Commands that drive a robot or plotter: run, resume, estimate, calibrate, export."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from robocodraw.cli.limits import raise_limit_option, raise_limit_options, safety_limits
from robocodraw.cli.options import SIM_SPEED, FiniteFloat, WholeNumber
from robocodraw.cli.output import debug, info, progress_bar
from robocodraw.errors import RobocodrawError

TOOL_LENGTH = FiniteFloat(0.0, 0.5)
ROBOT_HELP = ("Backend: sim (simulator), urscript:FILE (write a URScript program), ur:IP (a real UR robot), "
              "grbl:PORT (a GRBL pen plotter on a serial port, e.g. grbl:/dev/ttyUSB0).")
PLOTTERS = ("grbl", "axidraw")  # the values of robocodraw.robot.plotter.PlotterPreset


def execute_job(job, spec: str, speed: float = 1.0, yes: bool = False, preview=None, grbl=None) -> None:
    """:func:`robocodraw.robot.job.execute_job` with this command line's messages, question and progress bar."""
    from robocodraw.robot.job import execute_job as execute
    from robocodraw.robot.preview import Preview

    preview = Preview.ANIMATED if preview is None else preview
    confirm = (lambda message: click.confirm(message, default=False)) if sys.stdin.isatty() else None
    execute(job, spec, speed, yes, preview, say=info, detail=debug, confirm=confirm, progress=progress_bar, grbl=grbl)


def _preview(no_preview: bool):
    from robocodraw.robot.preview import Preview

    return Preview.NONE if no_preview else Preview.ANIMATED


def page_options(command):
    """The page options of ``export``, ``run`` and ``estimate`` (plotters)."""
    for option in reversed((
        click.option("--page", default="a4", show_default=True, help="Page: a6..a0, letter, legal, tabloid, or WIDTHxHEIGHT in mm."),
        click.option("--landscape", is_flag=True, help="Landscape page."),
        click.option("--size-mm", type=FiniteFloat(), default=None, help="Longer side of the drawing (default: fit the page)."),
        click.option("--margin-mm", type=FiniteFloat(), default=15.0, show_default=True, help="Page margin."),
    )):
        command = option(command)
    return command


def plotter_options(command):
    """The plotter options of ``run`` and ``estimate``."""
    for option in reversed((
        click.option("--plotter", type=click.Choice(PLOTTERS), default=None,
                     help="Plotter motion model: grbl (GRBL servo-pen plotter) or axidraw; default grbl with --robot grbl:PORT."),
        click.option("--bed", default=None, help="Plotter travel WIDTHxHEIGHT in mm (default: the plotter model's)."),
        click.option("--pen-up", default="M5", show_default=True, help="GRBL: pen up command (\\n separates lines)."),
        click.option("--pen-down", default="M3 S1000", show_default=True, help="GRBL: pen down command."),
    )):
        command = option(command)
    return page_options(command)


def _plotter_config(plotter: str | None, page: str, landscape: bool, size_mm: float | None, margin_mm: float, bed: str | None,
                    pen_up: str, pen_down: str):
    from robocodraw.robot.export import GcodeSettings, PageLayout
    from robocodraw.robot.plotter import plotter_config

    return plotter_config(plotter or "grbl", PageLayout(page, landscape, size_mm, margin_mm), GcodeSettings(pen_up, pen_down), bed)


@click.command("run")
@click.argument("plan_dir", type=click.Path(path_type=Path))
@click.option("--robot", "spec", default="sim", show_default=True, help=ROBOT_HELP)
@click.option("--board", "board_file", type=click.Path(path_type=Path), help="Board TOML file (default: the built-in board).")
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=Path), help="Job folder: job.json, previews.")
@click.option("--dry-run", is_flag=True, help="Check the plan and print what would happen; move nothing, write nothing.")
@click.option("--yes", is_flag=True, help="Do not ask before a real robot moves.")
@click.option("--speed", default=1.0, show_default=True, type=SIM_SPEED,
              help="Simulator speed: 1 real time, 10 ten times faster, 0 as fast as possible.")
@click.option("--no-preview", is_flag=True, help="Skip the simulator's GIF/PNG preview.")
@click.option("--check-reach", is_flag=True, help="Also solve every pose on a UR5 model (reach, joint limits, singularities).")
@click.option("--tool-length", default=0.12, show_default=True, type=TOOL_LENGTH, help="With --check-reach: pen tip distance from the flange, m.")
@plotter_options
@click.option("--baud", type=WholeNumber(300, 4_000_000), default=115200, show_default=True, help="GRBL: serial baud rate.")
@click.option("--home", "home", is_flag=True, help="GRBL: home the machine ($H) before drawing.")
@click.option("--unlock", is_flag=True, help="GRBL: clear an alarm ($X) before drawing; check the head is at the page origin first.")
@raise_limit_option
def run(plan_dir: Path, spec: str, board_file: Path | None, out_dir: Path, dry_run: bool, yes: bool, speed: float, no_preview: bool,
        check_reach: bool, tool_length: float, plotter: str | None, bed: str | None, pen_up: str, pen_down: str, page: str,
        landscape: bool, size_mm: float | None, margin_mm: float, baud: int, home: bool, unlock: bool,
        raise_limit: tuple[tuple[str, float], ...]) -> None:
    """Draw a plan (plan.json or strokes.json, or a folder holding one) on a backend.

    With --robot grbl:PORT the plan is streamed live to a GRBL pen plotter, placed on --page
    (origin: the page's bottom-left corner at the machine's zero); job.json records every
    finished stroke, and 'robocodraw resume DIR' continues after a stop, a pulled cable or Ctrl-C.
    """
    from robocodraw.robot.board import load_board
    from robocodraw.robot.job import GrblOptions, checked_program, new_job, program_estimate
    from robocodraw.robot.plan import load_plan_strokes
    from robocodraw.robot.spec import robot_kind

    kind, _ = robot_kind(spec)  # refuse a bad --robot before anything else
    limits = safety_limits(raise_limit, kind.is_plotter)
    plan = load_plan_strokes(plan_dir)
    if kind.is_plotter:
        config = _plotter_config(plotter, page, landscape, size_mm, margin_mm, bed, pen_up, pen_down)
    else:
        config = load_board(board_file, limits)
    program = checked_program(plan, config, limits=limits)
    if check_reach and not kind.is_plotter:
        _check_reach(program, tool_length)
    if dry_run:
        estimate = program_estimate(program, config)
        info(f"plan: {plan.source}, {len(plan.strokes)} strokes, {plan.width}×{plan.height} px, {len(plan.layer_runs())} layer run(s)")
        if kind.is_plotter:
            m, (w, h) = config.machine, config.layout.page_mm()
            info(f"plotter: {w:g} × {h:g} mm page inside the {m.width_mm:g} × {m.height_mm:g} mm travel; every point on the page")
        else:
            b = config.board
            info(f"board: {b.width_m:.3f} × {b.height_m:.3f} m at {tuple(round(v, 4) for v in b.origin)} m, {program.px_to_m * 1000:.3f} mm per px; "
                 "all poses inside the board and z limits" + (" (raised safety limits)" if limits.raised() else ""))
        info(f"would run on {spec}; estimated {estimate.summary()}")
        return
    job = new_job(out_dir, plan, config, spec, limits)
    execute_job(job, spec, speed, yes, _preview(no_preview), GrblOptions(baud, home, unlock))


def _check_reach(program, tool_length: float) -> None:
    from robocodraw.robot.kinematics import ArmModel, check_reachability

    joints = check_reachability(program, ArmModel(tool_length_m=tool_length))
    info(f"UR5 reach check: all {len(joints)} poses solved within joint limits, away from singularities")


@click.command("resume")
@click.argument("job_dir", type=click.Path(path_type=Path))
@click.option("--robot", "spec", default=None, help=ROBOT_HELP + " Default: the job's.")
@click.option("--yes", is_flag=True, help="Do not ask before a real robot moves.")
@click.option("--speed", default=1.0, show_default=True, type=SIM_SPEED, help="Simulator speed (0: as fast as possible).")
@click.option("--no-preview", is_flag=True, help="Skip the simulator's GIF/PNG preview.")
@click.option("--baud", type=WholeNumber(300, 4_000_000), default=115200, show_default=True, help="GRBL: serial baud rate.")
@click.option("--home", "home", is_flag=True, help="GRBL: home the machine ($H) first (after a pulled cable or a reset the position is lost).")
@click.option("--unlock", is_flag=True, help="GRBL: clear an alarm ($X); check the head is where GRBL thinks it is first.")
@raise_limit_option
def resume(job_dir: Path, spec: str | None, yes: bool, speed: float, no_preview: bool, baud: int, home: bool, unlock: bool,
           raise_limit: tuple[tuple[str, float], ...]) -> None:
    """Continue an interrupted run from its first unfinished stroke.

    A job made with --raise-limit needs the same --raise-limit options again.
    """
    from robocodraw.robot.job import GrblOptions, load_job, resume_spec

    job = load_job(job_dir, safety_limits(raise_limit))
    if job.strokes_done >= len(job.plan.strokes):
        info(f"{job_dir}: all {len(job.plan.strokes)} strokes are already drawn")
        return
    spec = resume_spec(job, spec)
    info(f"resuming at stroke {job.strokes_done} of {len(job.plan.strokes)} (last run: {job.status}{', ' + job.reason if job.reason else ''})")
    execute_job(job, spec, speed, yes, _preview(no_preview), GrblOptions(baud, home, unlock))


@click.command("estimate")
@click.argument("plan_dir", type=click.Path(path_type=Path))
@click.option("--board", "board_file", type=click.Path(path_type=Path), help="Board TOML file (default: the built-in board).")
@click.option("--check-reach", is_flag=True, help="Also solve every pose on a UR5 model (reach, joint limits, singularities).")
@click.option("--tool-length", default=0.12, show_default=True, type=TOOL_LENGTH, help="With --check-reach: pen tip distance from the flange, m.")
@plotter_options
@raise_limit_option
def estimate(plan_dir: Path, board_file: Path | None, check_reach: bool, tool_length: float, plotter: str | None, bed: str | None,
             pen_up: str, pen_down: str, page: str, landscape: bool, size_mm: float | None, margin_mm: float,
             raise_limit: tuple[tuple[str, float], ...]) -> None:
    """Print the estimated drawing time of a plan and its breakdown (a UR arm, or --plotter grbl|axidraw on --page)."""
    from robocodraw.robot.board import load_board
    from robocodraw.robot.job import checked_program, program_estimate, stop_and_go_estimate
    from robocodraw.robot.plan import load_plan_strokes

    limits = safety_limits(raise_limit, plotter is not None)
    plan = load_plan_strokes(plan_dir)
    if plotter is not None:
        config = _plotter_config(plotter, page, landscape, size_mm, margin_mm, bed, pen_up, pen_down)
    else:
        config = load_board(board_file, limits)
    program = checked_program(plan, config, limits=limits)
    if check_reach and plotter is None:
        _check_reach(program, tool_length)
    info(f"estimated{' on the ' + plotter + ' plotter' if plotter else ''} {program_estimate(program, config).summary()}")
    if plotter is None:
        info(f"with the stop-and-go motion of earlier versions: {stop_and_go_estimate(plan, config, limits=limits).summary()}")


@click.command("calibrate")
@click.option("--robot", "spec", default=None, help="ur:IP: teach the board's four corners with the arm in teach mode.")
@click.option("--from-poses", "poses", nargs=3, default=None, help="Three points x,y,z (metres, base frame): origin, +x point, +y point.")
@click.option("--fourth-corner", default=None, help="With --from-poses: the fourth corner x,y,z; measures the board's flatness.")
@click.option("--board", "base_file", type=click.Path(path_type=Path), help="Board file whose layout, pen and motion settings to keep.")
@click.option("--out", "out_file", default="board.toml", show_default=True, type=click.Path(path_type=Path), help="Board TOML file to write.")
@click.option("--yes", is_flag=True, help="Do not ask before putting the arm in teach mode or saving.")
@raise_limit_option
def calibrate(spec: str | None, poses: tuple[str, str, str] | None, fourth_corner: str | None, base_file: Path | None,
              out_file: Path, yes: bool, raise_limit: tuple[tuple[str, float], ...]) -> None:
    """Make a board file from three points: the origin corner, a point along +x, a point on the +y side.

    A fourth corner (taught, or --fourth-corner) measures how flat the board is: the pen then
    lifts at least 3 mm above that.

    A board made with --raise-limit is read back only with the same --raise-limit options.
    """
    from robocodraw.robot.board import load_board, save_board
    from robocodraw.robot.calibrate import calibrated_config, parse_point, teach_points

    if (spec is None) == (poses is None):
        raise RobocodrawError("give either --robot ur:IP (teach the points) or --from-poses P0 P1 P2")
    limits = safety_limits(raise_limit)
    base = load_board(base_file, limits)
    if poses is not None:
        points = [parse_point(p) for p in poses] + ([parse_point(fourth_corner)] if fourth_corner else [])
        source = "points given with --from-poses"
    else:
        from robocodraw.robot.backends import connect_ur

        if not spec.startswith("ur:") or len(spec) <= 3:
            raise RobocodrawError(f"calibrate needs --robot ur:IP, got '{spec}'")
        host = spec[3:]
        question = f"Put the UR robot at {host} in teach (freedrive) mode? Hold the arm: it can sag when released"
        if not yes and not click.confirm(question, default=False):
            raise RobocodrawError("cancelled by the operator; nothing moved")
        ctrl, recv = connect_ur(host)
        try:
            points = teach_points(ctrl, recv, lambda text: click.prompt(text, default="", show_default=False, prompt_suffix=" "))
        finally:
            ctrl.disconnect()
            recv.disconnect()
        source = f"points taught on {host}"
    config = calibrated_config(points, base, limits)
    b = config.board
    origin, normal = tuple(round(float(v), 4) for v in b.origin), tuple(round(float(v), 3) for v in b.rotation[:, 2])
    info(f"board {b.width_m * 1000:.1f} × {b.height_m * 1000:.1f} mm, origin {origin} m, normal {normal}")
    if len(points) > 3:
        info(f"flatness {b.flatness_m * 1000:.2f} mm: pen lift {config.pen.lift_m * 1000:.1f} mm")
    if spec is not None and not yes and not click.confirm(f"Save {out_file}?", default=True):
        raise RobocodrawError("not saved")
    if limits.raised():
        source += f"; made with raised safety limits: use it with {raise_limit_options(limits)}"
    save_board(config, out_file, comment=source)
    info(f"wrote {out_file}")


@click.command("export")
@click.argument("plan_file", type=click.Path(path_type=Path))
@click.option("--format", "fmt", required=True, type=click.Choice(["svg", "gcode", "hpgl"]), help="Plotter file format.")
@click.option("--out", "out_file", required=True, type=click.Path(path_type=Path), help="File to write.")
@page_options
@click.option("--pen-up", default="G0 Z5", show_default=True, help="G-code: pen up command (\\n separates lines).")
@click.option("--pen-down", default="G1 Z0 F1000", show_default=True, help="G-code: pen down command.")
@click.option("--draw-feed", type=FiniteFloat(), default=2000.0, show_default=True, help="G-code: drawing feed, mm/min.")
@click.option("--travel-feed", type=FiniteFloat(), default=5000.0, show_default=True, help="G-code: pen-up feed, mm/min.")
@click.option("--dwell", type=FiniteFloat(), default=0.1, show_default=True, help="G-code: pause after pen up/down, seconds.")
@click.option("--pen-change", default="M0", show_default=True,
              help="G-code: command between layers, pen up (M0 pauses for a pen change; '' for none).")
@click.option("--device", default="hp7475a", show_default=True, help="HPGL: vpype plotter device.")
def export(plan_file: Path, fmt: str, out_file: Path, page: str, landscape: bool, size_mm: float | None, margin_mm: float,
           pen_up: str, pen_down: str, draw_feed: float, travel_feed: float, dwell: float, pen_change: str, device: str) -> None:
    """Export a plan (plan.json or strokes.json) for a pen plotter, in its drawing order."""
    from robocodraw.robot.export import ExportFormat, GcodeSettings, PageLayout, export_plan
    from robocodraw.robot.plan import load_plan_strokes

    layout = PageLayout(page, landscape, size_mm, margin_mm)
    gcode = GcodeSettings(pen_up, pen_down, draw_feed, travel_feed, dwell, pen_change)
    layout.page_mm()  # refuse a bad --page before reading the plan
    plan = load_plan_strokes(plan_file)
    path = export_plan(plan, ExportFormat(fmt), out_file, layout, gcode, device)
    info(f"wrote {path} ({fmt}, {len(plan.strokes)} strokes)")


COMMANDS = (run, resume, estimate, calibrate, export)
