"""``robocodraw draw``: every stage from a photo to a drawn (or simulated) avatar.

Each stage writes its output into the run folder before the next starts, and
``summary.json`` records what is finished, so an interrupted run resumes where it stopped
(``resume=True``) without redoing finished stages or redrawing finished strokes. Without a run
folder the stages up to the robot program run in memory.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from robocodraw.drawing import Drawing, Plan
from robocodraw.errors import RobocodrawError
from robocodraw.files import LOCK_FILE, folder_lock, read_json, write_json
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits

SUMMARY = "summary.json"
#: Stages in order; each name is also the key of its seconds in ``summary.json``.
STAGES = ("align", "avatar", "contours", "strokes", "plan", "program", "robot", "report")


@dataclass(frozen=True)
class DrawConfig:
    """Options of one ``robocodraw draw`` run.

    Attributes
    ----------
    robot : str
        Backend: ``sim``, ``urscript:FILE``, ``ur:IP`` or ``grbl:PORT`` (a GRBL pen plotter: an A4 page).
    solver : str
        Planning solver (a :class:`robocodraw.planning.Solver` value); None for the default.
    shading : bool
        Hatch dark regions (hair).
    align : bool
        Detect and align the face; False uses the whole photo (``--no-align``; then the
        drawing is the paper's line stage, with no face structure to draw parts from).
    parts : bool
        Draw the portrait part by part (face mesh, silhouette and the avatar's lines:
        :mod:`robocodraw.parts`); False: the paper's pipeline, the avatar's traced contours as they are.
    seed : int
        Planner seed.
    time_limit : float or None
        Planner time limit in seconds.
    board : Path or None
        Board TOML file (None: the built-in board).
    speed : float
        Simulator speed (1 real time, 0 as fast as possible).
    gif : bool
        The simulator also writes ``drawing.gif``, the animation of the pen (about a second);
        ``drawing.png`` is always written.
    yes : bool
        Do not ask before a real robot moves.
    model : Path or None
        AvatarGAN model folder (None: the shipped model).
    plotter : str or None
        A :class:`~robocodraw.robot.plotter.PlotterPreset` (``grbl``, ``axidraw``): ``summary.json``
        also holds the plotter's time estimate; ``grbl`` by default with ``robot="grbl:PORT"``.
    limits : SafetyLimits
        The UR's absolute limits (default the UR5's); raised ones are recorded in ``summary.json``
        and ``job.json``, and a resumed run must be given the same.
    """

    robot: str = "sim"
    solver: str | None = None
    shading: bool = False
    align: bool = True
    parts: bool = True
    seed: int = 0
    time_limit: float | None = None
    board: Path | None = None
    speed: float = 0.0
    gif: bool = False
    yes: bool = False
    model: Path | None = None
    plotter: str | None = None
    limits: SafetyLimits = UR5_LIMITS

    def plotter_preset(self) -> str | None:
        """The plotter whose estimate goes into ``summary.json`` (None: no plotter)."""
        from robocodraw.robot.backends import robot_kind

        return self.plotter or ("grbl" if robot_kind(self.robot)[0].is_plotter else None)


@dataclass
class DrawResult:
    """What a run produced.

    Attributes
    ----------
    out_dir : Path or None
        The run folder (None for a run in memory).
    summary : dict
        Seconds per stage, strokes, the plan's and greedy's costs and estimated drawing times
        (what ``summary.json`` holds).
    face, avatar : ndarray of uint8, shape (H, W)
        The aligned face and its avatar.
    drawing : Drawing
        The avatar's strokes.
    plan : Plan
        Their drawing order and directions.
    """

    out_dir: Path | None
    summary: dict[str, Any] = field(default_factory=dict)
    face: np.ndarray | None = field(default=None, repr=False)
    avatar: np.ndarray | None = field(default=None, repr=False)
    drawing: Drawing | None = None
    plan: Plan | None = None


def photo_digest(image: np.ndarray) -> str:
    """SHA-256 of the pixels, to tell on resume that the photo is still the same."""
    return hashlib.sha256(np.ascontiguousarray(image).tobytes()).hexdigest()[:16]


def _new_summary(digest: str) -> dict[str, Any]:
    return {"photo_sha256": digest, "finished": [], "seconds": {}}


def _load_summary(out_dir: Path, digest: str, resume: bool) -> dict[str, Any]:
    path = out_dir / SUMMARY
    if not resume or not path.exists():
        return _new_summary(digest)
    summary = read_json(path, "run summary")
    if not isinstance(summary, dict) or summary.get("photo_sha256") != digest:
        raise RobocodrawError(f"{out_dir} holds a run of another photo: choose another folder, or start again with `resume=False`")
    summary.setdefault("finished", [])
    summary.setdefault("seconds", {})
    return summary


def _quiet(_: str) -> None:
    pass


def _align(photo: np.ndarray, config: DrawConfig):
    """The aligned face (an AlignedFace) with ``config.align``, else the whole photo's gray frame (an array)."""
    from robocodraw.style import align_face, prepare_unaligned

    return align_face(photo) if config.align else prepare_unaligned(photo)


def _align_line(aligned) -> str:
    if not hasattr(aligned, "mesh"):
        return " (whole photo, no alignment)"
    faces = aligned.landmarks.faces
    return " (468 landmarks" + (f"; {faces} faces, the largest drawn)" if faces > 1 else ")")


def _avatar(face: np.ndarray, config: DrawConfig) -> np.ndarray:
    from robocodraw.style import load_default_model, load_generator, photo_to_avatar

    model = load_generator(config.model) if config.model else load_default_model()
    return photo_to_avatar(face, model)


def _plans(drawing: Drawing, config: DrawConfig, summary: dict[str, Any]) -> tuple[Plan, Plan]:
    """The plan with the configured solver and greedy's, for comparison, recorded in ``summary``."""
    from robocodraw.planning import DEFAULT_SOLVER, PlanConfig, Solver
    from robocodraw.planning.layers import plan_layers

    solver = Solver(config.solver) if config.solver else DEFAULT_SOLVER
    plan_config = PlanConfig(seed=config.seed, time_limit=config.time_limit)
    plan = plan_layers(drawing, solver, plan_config)
    greedy = plan_layers(drawing, Solver.GREEDY, plan_config)
    summary["plan"] = {"solver": plan.solver, "cost": plan.cost, "lifts": plan.lifts, "travel_px": plan.travel_px}
    summary["greedy"] = {"cost": greedy.cost, "lifts": greedy.lifts, "travel_px": greedy.travel_px}
    return plan, greedy


def _estimates(plan, greedy, board, summary: dict[str, Any], plotter=None, limits: SafetyLimits = UR5_LIMITS):
    """The robot program of ``plan`` (PlanStrokes), checked with ``limits``, its time estimate and greedy's (also in
    ``summary``); with a plotter (a PlotterConfig) its estimates too, as ``summary["estimated_plotter_s"]``."""
    from robocodraw.robot import build_program, check_program, estimate_time
    from robocodraw.robot.plotter import estimate_plotter, plotter_strokes_mm
    from robocodraw.robot.program import stop_and_go_config

    program = build_program(plan, board, limits=limits)
    check_program(program)
    estimate = estimate_time(program, board.motion)
    greedy_estimate = estimate_time(build_program(greedy, board, limits=limits), board.motion)
    before = stop_and_go_config(board)
    summary["estimated_drawing_s"] = {"chosen": round(estimate.total_s, 2), "greedy": round(greedy_estimate.total_s, 2),
                                      **{k: v for k, v in estimate.breakdown().items() if k != "total"},
                                      "stop_and_go": estimate_time(build_program(plan, before, limits=limits), before.motion).breakdown()}
    if plotter is not None:
        chosen, other = (estimate_plotter(plotter_strokes_mm(p, plotter), plotter.machine).total_s for p in (plan, greedy))
        summary["estimated_plotter_s"] = {"page": plotter.layout.page, "chosen": round(chosen, 2), "greedy": round(other, 2),
                                          "machine": plotter.machine.to_dict()}
    return program, estimate, greedy_estimate


def _plotter(config: DrawConfig):
    """The run's PlotterConfig (an A4 page, a servo pen: M5 up, M3 S1000 down), or None without a plotter."""
    from robocodraw.robot.export import GcodeSettings
    from robocodraw.robot.plotter import plotter_config

    preset = config.plotter_preset()
    return None if preset is None else plotter_config(preset, gcode=GcodeSettings("M5", "M3 S1000"))


def _config_record(config: DrawConfig) -> dict[str, Any]:
    """The run's options as ``summary.json`` records them (paths as text, the raised safety limits by name)."""
    record: dict[str, Any] = {k: (str(v) if isinstance(v, Path) else v) for k, v in config.__dict__.items() if k != "limits"}
    record["raised_limits"] = config.limits.raised()
    return record


def _compute_s(seconds: dict[str, float]) -> float:
    return round(sum(v for k, v in seconds.items() if k not in ("robot", "report")), 3)


def draw_photo(
    photo: np.ndarray,
    out_dir: str | Path | None = None,
    *,
    config: DrawConfig = DrawConfig(),
    resume: bool = False,
    say: Callable[[str], None] = _quiet,
    execute: ExecuteJob | None = None,
    on_stage: Callable[[str], None] | None = None,
    stop_before_robot: bool = False,
) -> DrawResult:
    """Photo to drawing: align, avatar, contours, strokes, plan, robot program, drawing, report.

    Parameters
    ----------
    photo : ndarray of uint8, (H, W, 3) RGB or (H, W) gray, or path-like
        The photo, or its image file.
    out_dir : path-like, optional
        Run folder; every intermediate is written there. Without it the stages up to the robot
        program run in memory (nothing is written) and the robot and report stages, which keep
        their state and pictures in the folder, are left out.
    config : DrawConfig
    resume : bool
        Reuse the finished stages recorded in ``out_dir/summary.json`` and continue an
        interrupted drawing from its first unfinished stroke.
    say : callable
        Receives one line per finished stage.
    execute : callable, optional
        ``execute(job, spec, speed, yes, preview)`` (``preview`` a :class:`~robocodraw.robot.preview.Preview`) runs the robot job (default:
        :func:`robocodraw.robot.job.execute_job`, which prints nothing and asks nobody, so a
        real robot moves only with ``config.yes``; the command passes its progress bar and
        confirmation).
    on_stage : callable, optional
        ``on_stage(stage)`` after each stage (a name in :data:`STAGES`) is finished and its
        files are written (the booth shows them).
    stop_before_robot : bool
        Return after the robot program: nothing is drawn and no report is made (a later call
        with ``resume=True`` draws; the booth computes while the robot draws someone else).

    Returns
    -------
    DrawResult

    Raises
    ------
    RobocodrawError
        A bad board file, solver, seed or time limit (checked before the first stage); another
        process using ``out_dir`` (the folder is locked while the run writes it); a resumed run
        folder made with other options (:func:`checked_options`); whatever a stage refuses (no
        face, no strokes, a plan off the board, ...).
    """
    if isinstance(photo, (str, os.PathLike)):
        from robocodraw.images import load_rgb

        photo = load_rgb(photo)
    board, options = checked_options(config)  # every option is checked before the first stage runs
    if out_dir is None:
        if resume or config.robot != "sim":
            raise RobocodrawError(f"{'resuming' if resume else f'drawing on {config.robot}'} needs a run folder (out_dir)")
        work = _Work(photo, config, board, {**_new_summary(photo_digest(photo)), "config": _config_record(config)})
        return _run_stages(work, say, None, "program")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise RobocodrawError(f"{out} is a file, expected a folder for the run")
    made = not out.exists()
    try:
        with folder_lock(out, "run folder"):
            work = _Work(photo, config, board, {}, out, execute, resume)
            return _draw_locked(work, resume, say, options, on_stage, stop_before_robot)
    finally:
        if made and out.is_dir() and [p.name for p in out.iterdir()] == [LOCK_FILE]:
            (out / LOCK_FILE).unlink(missing_ok=True)
            out.rmdir()


def checked_options(config: DrawConfig):
    """The run's board and the options that decide what its finished stages hold (compared on resume).

    Returns
    -------
    (BoardConfig, dict)

    Raises
    ------
    RobocodrawError
        A bad board file, seed or time limit, raised safety limits for a plotter (``ValueError`` for an unknown solver).
    """
    from robocodraw.planning import DEFAULT_SOLVER, PlanConfig, Solver
    from robocodraw.robot import load_board
    from robocodraw.robot.backends import robot_kind
    from robocodraw.robot.limits import check_not_plotter

    board = load_board(config.board, config.limits)
    config.plotter_preset()  # refuses a bad --robot
    check_not_plotter(config.limits, robot_kind(config.robot)[0].is_plotter)
    solver = Solver(config.solver) if config.solver else DEFAULT_SOLVER
    PlanConfig(seed=config.seed, time_limit=config.time_limit)
    board_text = json.dumps(board.to_dict(), sort_keys=True)
    return board, {
        "align": config.align,
        "parts": config.parts and config.align,
        "model": str(config.model) if config.model else None,
        "shading": config.shading,
        "solver": solver.value,
        "seed": config.seed,
        "time_limit": config.time_limit,
        "board_sha256": hashlib.sha256(board_text.encode()).hexdigest()[:16],
        "plotter": config.plotter_preset(),
        "raised_limits": config.limits.raised(),
    }


#: How a resume refusal names an option recorded under another key.
OPTION_NAMES = {"board_sha256": "board file", "raised_limits": "set of safety limits"}


def _check_same_options(out: Path, before: Any, now: dict[str, Any]) -> None:
    """Refuse to resume a run folder whose finished stages were made with other options."""
    if not isinstance(before, dict):
        return  # a run folder from before the options were recorded
    changed = [key for key in now if key in before and before[key] != now[key]]
    if changed:
        names = ", ".join(OPTION_NAMES.get(key, f"`{key}`") for key in changed)
        raise RobocodrawError(f"{out} was run with another {names}; resume with the same options, or start again with `resume=False`")


class ExecuteJob(Protocol):
    """The robot stage's callback: draw ``job`` on ``robot`` (see :func:`robocodraw.robot.job.execute_job`)."""

    def __call__(self, job: Any, robot: str, speed: float, yes: bool, preview: Any) -> None: ...


@dataclass
class _Work:
    """What the stages of one run share: its inputs, and each stage's output once it has run."""

    photo: np.ndarray
    config: DrawConfig
    board: Any
    summary: dict[str, Any]
    out: Path | None = None
    execute: ExecuteJob | None = None
    resume: bool = False
    aligned: Any = None
    face: np.ndarray | None = None
    avatar: np.ndarray | None = None
    lines: np.ndarray | None = None
    drawing: Drawing | None = None
    plan: Plan | None = None
    greedy: Plan | None = None
    program: Any = None
    estimate: Any = None
    timings: dict[str, float] = field(default_factory=dict)

    def plan_strokes(self, plan: Plan, name: str = "plan.json"):
        """``plan`` as the robot stages take it (a :class:`~robocodraw.robot.PlanStrokes`), named after its file."""
        from robocodraw.robot.plan import PlanStrokes

        return PlanStrokes.from_plan(plan, str(self.out / name) if self.out is not None else "")


@dataclass(frozen=True)
class Done:
    """One line of a finished stage: its name in ``summary.json``, what it made and, when the stage
    reports a part of its time under another name (``contours`` within ``strokes``), that part's seconds."""

    stage: str
    line: str
    seconds: float | None = None


def _align_stage(work: _Work) -> list[Done]:
    work.aligned = _align(work.photo, work.config)
    work.face = work.aligned.image if work.config.align else work.aligned
    return [Done("align", _align_line(work.aligned).strip(" ()") or "aligned")]


def _save_align(work: _Work, out: Path) -> str:
    from PIL import Image

    from robocodraw.images import save_gray

    Image.fromarray(work.photo).save(out / "photo.png")
    if work.config.align:
        work.aligned.save(out)
        return "face.png, face.json, person.png"
    save_gray(out / "face.png", work.face)
    return "face.png"


def _load_align(work: _Work, out: Path) -> bool:
    from robocodraw.images import load_gray
    from robocodraw.style.align import AlignedFace

    if not (out / "face.png").exists() or (work.config.align and not (out / "face.json").exists()):
        return False
    work.aligned = AlignedFace.load(out) if work.config.align else load_gray(out / "face.png")
    work.face = work.aligned.image if work.config.align else work.aligned
    return True


def _avatar_stage(work: _Work) -> list[Done]:
    work.avatar = _avatar(work.face, work.config)
    return [Done("avatar", "avatar")]


def _save_avatar(work: _Work, out: Path) -> str:
    from robocodraw.images import save_gray

    save_gray(out / "avatar.png", work.avatar)
    return "avatar.png"


def _load_avatar(work: _Work, out: Path) -> bool:
    from robocodraw.images import load_gray

    if not (out / "avatar.png").exists():
        return False
    work.avatar = load_gray(out / "avatar.png")
    return True


def _strokes_stage(work: _Work) -> list[Done]:
    from robocodraw.pipeline.sketch import sketch_portrait

    face = work.aligned if work.config.parts and work.config.align else None
    work.lines, work.drawing = sketch_portrait(work.avatar, face, shading=work.config.shading, timings=work.timings)
    work.summary["strokes"] = len(work.drawing)
    return [Done("contours", f"{int(work.lines.sum())} line pixels", work.timings["contours"]), Done("strokes", f"{len(work.drawing)} strokes")]


def _save_strokes(work: _Work, out: Path) -> str:
    from robocodraw.pipeline.sketch import write_sketch_outputs

    write_sketch_outputs(out, work.avatar, work.lines, work.drawing)
    return "contours.png, strokes.json, sketch.svg, preview.png"


def _load_strokes(work: _Work, out: Path) -> bool:
    if not (out / "strokes.json").exists():
        return False
    work.drawing = Drawing.load(out / "strokes.json")
    return True


def _plan_stage(work: _Work) -> list[Done]:
    work.plan, work.greedy = _plans(work.drawing, work.config, work.summary)
    return [Done("plan", f"{work.plan.solver}: cost {work.plan.cost:.0f} px, {work.plan.lifts} lifts (greedy {work.greedy.cost:.0f})")]


def _save_plan(work: _Work, out: Path) -> str:
    from robocodraw.planning import save_plan

    save_plan(work.plan, out)
    save_plan(work.greedy, out / "greedy")
    return "plan.json, plan.svg"


def _load_plan(work: _Work, out: Path) -> bool:
    from robocodraw.planning import load_plan

    if not ((out / "plan.json").exists() and (out / "greedy" / "plan.json").exists()):
        return False
    work.plan, work.greedy = load_plan(out / "plan.json"), load_plan(out / "greedy" / "plan.json")
    return True


def _program_stage(work: _Work) -> list[Done]:
    work.program, work.estimate, greedy_estimate = _estimates(work.plan_strokes(work.plan), work.plan_strokes(work.greedy, "greedy/plan.json"),
                                                              work.board, work.summary, _plotter(work.config), work.config.limits)
    ur = f"{work.estimate.total_s:.1f} s (greedy {greedy_estimate.total_s:.1f} s)"
    plotter = work.summary.get("estimated_plotter_s")
    if plotter is None:
        line = f"estimated drawing {ur}"
    else:
        line = (f"estimated drawing on the {work.config.plotter_preset()} plotter {plotter['chosen']:.1f} s "
                f"(greedy {plotter['greedy']:.1f} s), on the UR arm {ur}")
    return [Done("program", line)]


def _save_program(work: _Work, out: Path) -> str:
    from robocodraw.robot.urscript import write_urscript

    write_urscript(work.program, out / "program.urscript", work.estimate.total_s)
    return "program.urscript"


def _robot_stage(work: _Work) -> list[Done]:
    from robocodraw.robot.backends import robot_kind
    from robocodraw.robot.job import execute_job, load_job, new_job
    from robocodraw.robot.preview import Preview

    config, out = work.config, work.out
    target = _plotter(config) if robot_kind(config.robot)[0].is_plotter else work.board
    if work.resume and (out / "job.json").exists():
        job = load_job(out, config.limits)
    else:
        job = new_job(out, work.plan_strokes(work.plan), target, config.robot, config.limits)
    execute = work.execute or execute_job
    execute(job, config.robot, config.speed, config.yes, Preview.ANIMATED if config.gif else Preview.STILL)
    previews = (", drawing.png, drawing.gif" if config.gif else ", drawing.png") if config.robot == "sim" else ""
    return [Done("robot", f"{config.robot}: job.json{previews}")]


def _report_stage(work: _Work) -> list[Done]:
    write_report(work.out, work.summary)
    return [Done("report", "report.png")]


@dataclass(frozen=True)
class Stage:
    """One row of :data:`PIPELINE`.

    Attributes
    ----------
    name : str
        The stage's name in ``summary.json`` (its ``finished`` list).
    inputs, outputs : tuple of str
        The :class:`_Work` fields it reads and sets.
    compute : callable
        ``compute(work) -> [Done, ...]``: runs the stage, sets its outputs.
    save : callable, optional
        ``save(work, folder) -> str``: writes the outputs into a run folder, returns the files' names.
    load : callable, optional
        ``load(work, folder) -> bool``: reads a finished stage's outputs back (False: its files are
        missing, run it again). A stage without one runs again on resume until it is finished.
    needs_folder : bool
        Runs only with a run folder (the robot and the report keep their state and pictures there).
    always : bool
        Runs again on resume even when finished (the report shows the run as it is now).
    """

    name: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    compute: Callable[[_Work], list[Done]]
    save: Callable[[_Work, Path], str] | None = None
    load: Callable[[_Work, Path], bool] | None = None
    needs_folder: bool = False
    always: bool = False


#: The stages of ``draw``, in order.
PIPELINE = (
    Stage("align", ("photo",), ("aligned", "face"), _align_stage, _save_align, _load_align),
    Stage("avatar", ("face",), ("avatar",), _avatar_stage, _save_avatar, _load_avatar),
    Stage("strokes", ("avatar", "aligned"), ("lines", "drawing"), _strokes_stage, _save_strokes, _load_strokes),
    Stage("plan", ("drawing",), ("plan", "greedy"), _plan_stage, _save_plan, _load_plan),
    Stage("program", ("plan", "greedy"), (), _program_stage, _save_program),
    Stage("robot", ("plan",), (), _robot_stage, needs_folder=True),
    Stage("report", (), (), _report_stage, needs_folder=True, always=True),
)


def _run_stages(work: _Work, say: Callable[[str], None], on_stage: Callable[[str], None] | None, last: str) -> DrawResult:
    """Run (or, on resume, read back) every stage of :data:`PIPELINE` up to and including ``last``."""
    summary, out = work.summary, work.out
    seconds: dict[str, float] = summary["seconds"]
    finished: list[str] = summary["finished"]
    for stage in PIPELINE:
        if stage.needs_folder and out is None:
            break
        reusable = stage.name in finished and not stage.always
        if reusable and (stage.load is None or (out is not None and stage.load(work, out))):
            if stage.name == last:
                break
            continue
        start = time.perf_counter()
        reports = stage.compute(work)
        files = stage.save(work, out) if stage.save is not None and out is not None else ""
        rest = time.perf_counter() - start - sum(r.seconds for r in reports if r.seconds is not None)
        for report in reports:
            seconds[report.stage] = round(report.seconds if report.seconds is not None else rest, 4)
            if report.stage not in finished:
                finished.append(report.stage)
            if out is not None:
                write_json(out / SUMMARY, summary)
            say(f"{report.stage:9s} {seconds[report.stage]:6.2f} s  {report.line}" + (f" -> {files}" if files and report is reports[-1] else ""))
            if on_stage is not None:
                on_stage(report.stage)
        if stage.name == last:
            break
    summary["compute_s"] = _compute_s(seconds)
    if out is not None and last == PIPELINE[-1].name:
        write_json(out / SUMMARY, summary)
    return DrawResult(out, summary, work.face, work.avatar, work.drawing, work.plan)


def _draw_locked(work: _Work, resume: bool, say, options: dict[str, Any], on_stage, stop_before_robot: bool) -> DrawResult:
    out = work.out
    created = not out.exists() or not any(p.name != LOCK_FILE for p in out.iterdir())
    work.summary = _load_summary(out, photo_digest(work.photo), resume)
    if resume:
        _check_same_options(out, work.summary.get("options"), options)
    work.summary["options"] = options
    work.summary["config"] = _config_record(work.config)
    try:
        return _run_stages(work, say, on_stage, "program" if stop_before_robot else PIPELINE[-1].name)
    except BaseException as exc:
        finished = work.summary["finished"]
        if created and not finished:
            _remove_run_files(out)
        elif finished and isinstance(exc, RobocodrawError):
            exc.args = (f"{exc}; the finished stages ({', '.join(finished)}) are kept in {out}: resume with `resume=True`",)
        raise


def _remove_run_files(out: Path) -> None:
    """Take back what a run that finished no stage wrote into the folder it made (the lock file stays until released)."""
    import shutil

    for path in out.iterdir():
        if path.name == LOCK_FILE:
            continue
        shutil.rmtree(path) if path.is_dir() else path.unlink(missing_ok=True)


def write_report(out: Path, summary: dict[str, Any]) -> Path:
    """Compose ``report.png`` from the images that the stages wrote into ``out``."""
    from robocodraw.images import load_gray, load_rgb
    from robocodraw.pipeline.report import compose_report
    from robocodraw.strokes.render import PREVIEW_GAP_PX

    def strokes_panel(path: Path):
        """The left panel of ``preview.png``: the strokes in their colours over the faded avatar."""
        preview = load_rgb(path)
        return preview[:, : (preview.shape[1] - PREVIEW_GAP_PX) // 2]

    panels = []
    for label, name, loader in (
        ("photo", "photo.png", load_rgb),
        ("aligned face", "face.png", load_gray),
        ("avatar (AvatarGAN)", "avatar.png", load_gray),
        ("contours (FDoG)", "contours.png", load_gray),
        ("strokes", "preview.png", strokes_panel),
        ("drawing", "drawing.png", load_rgb),
    ):
        if (out / name).exists():
            panels.append((label, loader(out / name)))
    estimate = summary.get("estimated_drawing_s", {})
    footer = (
        f"{summary.get('strokes', '?')} strokes, {summary.get('plan', {}).get('lifts', '?')} pen lifts; "
        f"estimated drawing {estimate.get('chosen', '?')} s ({summary.get('plan', {}).get('solver', '?')}) "
        f"vs {estimate.get('greedy', '?')} s (greedy)"
    )
    return compose_report(panels, out / "report.png", footer)
