"""``robocodraw twin``: load a run or a plan, simulate its program on the twin, report and write the results."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json, write_json
from robocodraw.pipeline.stages import SUMMARY
from robocodraw.robot.board import BoardConfig, load_board
from robocodraw.robot.job import JOB_FILE, load_job
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits
from robocodraw.robot.plan import PlanStrokes, load_plan_strokes
from robocodraw.robot.program import Program, build_program, check_program, estimate_time
from robocodraw.twin.config import TwinConfig
from robocodraw.twin.follow import Trace, follow
from robocodraw.twin.model import Scene, build_scene
from robocodraw.twin.picture import contact_image
from robocodraw.twin.report import TwinReport, make_report
from robocodraw.twin.trajectory import TimedPath, timed_path
from robocodraw.twin.workspace import GRID_STEP_M, WorkspaceMap, workspace_map

#: The picture of the pen's contact, in the run folder.
CONTACT_FILE = "twin_contact.png"
#: The map of ``twin --workspace``, in the run folder (beside the board file when given one).
WORKSPACE_FILE = "twin_workspace.png"


@dataclass(frozen=True)
class TwinOptions:
    """What ``robocodraw twin`` does besides simulating.

    Attributes
    ----------
    config : TwinConfig
        The twin's settings (tool length, table).
    board_file : Path or None
        Board file for a plan (a run folder has its own board).
    video : Path or None
        Write the arm drawing to this MP4 or GIF.
    limits : SafetyLimits
        The absolute limits the program is built and checked under.
    """

    config: TwinConfig = field(default_factory=TwinConfig)
    board_file: Path | None = None
    video: Path | None = None
    limits: SafetyLimits = UR5_LIMITS


@dataclass
class Simulation:
    """One twin run: the program, its timed path, the scene, the trace and the report."""

    program: Program
    path: TimedPath
    scene: Scene
    trace: Trace
    report: TwinReport


@dataclass
class TwinResult:
    """What ``run_twin`` did: the report, the files it wrote, what the program check said before the twin ran."""

    report: TwinReport
    files: list[Path]
    preflight: str


def load_source(source: str | os.PathLike, board_file: Path | None = None,
                limits: SafetyLimits = UR5_LIMITS) -> tuple[PlanStrokes, BoardConfig, Path]:
    """The plan, board and output folder of a run folder (its ``job.json``) or of a plan (``plan.json``, ``strokes.json``).

    Raises
    ------
    RobocodrawError
        A missing or unreadable source.
    """
    path = Path(source)
    if not path.exists():
        raise RobocodrawError(f"{path} does not exist: give a run folder (made by robocodraw draw) or a plan.json")
    if path.suffix.lower() == ".toml":
        raise RobocodrawError(f"{path} is a board file, not a run or plan: map where its board can go (the workspace), "
                              "or give a run or plan with it as the board")
    if path.is_dir() and (path / JOB_FILE).is_file():
        job = load_job(path, limits)
        if not isinstance(job.config, BoardConfig):
            raise RobocodrawError(f"{path / JOB_FILE} is a plotter job: the twin is a UR5; give a UR run or a plan")
        if board_file is not None:
            return job.plan, load_board(board_file, limits), path
        return job.plan, job.config, path
    plan = load_plan_strokes(path)
    return plan, load_board(board_file, limits), path if path.is_dir() else path.parent


def simulate(program: Program, board: BoardConfig, config: TwinConfig) -> Simulation:
    """Follow ``program`` on a twin built for its board and report (see :mod:`robocodraw.twin`)."""
    path = timed_path(program, config.path_step_m)
    scene = build_scene(program.board, config)
    trace = follow(program, path, scene, config)
    estimate_s = estimate_time(program, board.motion).total_s
    report = make_report(program, path, trace, scene, config, board.pen.lift_m, estimate_s)
    return Simulation(program, path, scene, trace, report)


def run_twin(source: str | os.PathLike, options: TwinOptions = TwinOptions()) -> TwinResult:
    """Simulate the program of a run or plan on the twin; write ``twin`` into its ``summary.json``, the contact picture,
    and the video when asked.

    The program is built as ``draw`` builds it; where :func:`~robocodraw.robot.program.check_program` would refuse
    it, the twin still runs it (and says so) so that the report shows what the arm would do.

    Raises
    ------
    RobocodrawError
        Bad source, MuJoCo missing, a drawing that does not fit the board.
    """
    plan, board, out = load_source(source, options.board_file, options.limits)
    program = build_program(plan, board, limits=options.limits)
    try:
        check_program(program)
        preflight = ""
    except RobocodrawError as exc:
        preflight = str(exc)
    sim = simulate(program, board, options.config)
    files = [_write_contact(sim, out)]
    if options.video is not None:
        from robocodraw.twin.video import write_video

        files.append(write_video(sim, options.video))
    files.append(_write_summary(out, sim.report, preflight))
    return TwinResult(sim.report, files, preflight)


def _write_contact(sim: Simulation, out: Path) -> Path:
    tip = sim.program.board.from_base(sim.trace.tip)
    path = out / CONTACT_FILE
    contact_image(sim.program.board, tip, sim.trace.pen_contact).save(path)
    return path


def _write_summary(out: Path, report: TwinReport, preflight: str) -> Path:
    """``twin`` (and the program check's refusal, if any) into ``out/summary.json``, the rest of the file kept."""
    path = out / SUMMARY
    summary = read_json(path, "run summary") if path.exists() else {}
    if not isinstance(summary, dict):
        raise RobocodrawError(f"{path} is not a run summary (a JSON object)")
    summary["twin"] = {**report.to_dict(), "program_check": preflight or "passed"}
    return write_json(path, summary)


def tip_on_board(sim: Simulation) -> np.ndarray:
    """The pen tip's board ``(u, v, z)`` at each control step."""
    return sim.program.board.from_base(sim.trace.tip)


def run_workspace(source: str | os.PathLike, options: TwinOptions = TwinOptions(),
                  step_m: float = GRID_STEP_M) -> tuple[WorkspaceMap, Path]:
    """Map where on the table the board of a run, plan or board file (``.toml``) keeps every margin
    (:func:`~robocodraw.twin.workspace.workspace_map`) and write the picture into its folder.

    Raises
    ------
    RobocodrawError
        Bad source, MuJoCo missing, a bad grid step.
    """
    from robocodraw.twin.workspace_picture import workspace_image

    path = Path(source)
    if path.suffix.lower() == ".toml":
        board, out = load_board(path, options.limits), path.parent
    else:
        _, board, out = load_source(source, options.board_file, options.limits)
    result = workspace_map(board, options.config, step_m, options.limits)
    picture = out / WORKSPACE_FILE
    workspace_image(result).save(picture)
    return result, picture
