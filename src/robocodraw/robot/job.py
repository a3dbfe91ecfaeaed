# Over 450 lines: the job file, its checks and execute_job, which every backend, resume and the booth share.
"""A drawing job: the plan, the board (a UR) or the plotter, and the progress, kept in ``DIR/job.json`` so a run can resume."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from robocodraw.errors import RobocodrawError
from robocodraw.files import folder_lock, read_json, write_json
from robocodraw.robot.backends import FaultSchedule, SimBackend, URScriptBackend
from robocodraw.robot.board import BoardConfig
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits, check_not_plotter, raised_from_record
from robocodraw.robot.plan import PlanStrokes
from robocodraw.robot.plotter import PlotterConfig, PlotterProgram, build_plotter_program, estimate_plotter
from robocodraw.robot.preview import Preview
from robocodraw.robot.program import Program, TimeEstimate, build_program, check_program, estimate_time, stop_and_go_config
from robocodraw.robot.spec import RobotFault, RobotKind, robot_kind
from robocodraw.validation import whole_number

JOB_FILE = "job.json"
JOB_VERSION = 1


@dataclass(frozen=True)
class GrblOptions:
    """How to talk to a GRBL plotter: baud rate, and whether to home (``$H``) or unlock (``$X``) on connect."""

    baud: int = 115200
    home: bool = False
    unlock: bool = False


@dataclass
class Job:
    """A job folder's state.

    Attributes
    ----------
    dir : Path
        The job folder (``job.json`` and previews live there).
    plan : PlanStrokes
        The strokes in drawing order.
    config : BoardConfig or PlotterConfig
        Board, layout, pen and motion (a UR job), or machine, page and pen commands (a plotter
        job), used for every run of the job.
    robot : str
        The ``--robot`` backend of the last run.
    strokes_done : int
        Strokes ``0 .. strokes_done - 1`` (drawing order) are finished.
    status : str
        ``new``, ``running``, ``interrupted``, ``written`` (URScript only) or ``done``.
    reason : str
        Why the last run stopped early.
    runs : list of dict
        One record per run: start, end, first stroke, strokes done, status.
    limits : SafetyLimits
        The absolute limits of a UR job (raised ones are recorded in ``job.json`` as
        ``raised_limits``, and :func:`load_job` refuses the job without the same limits).
    """

    dir: Path
    plan: PlanStrokes
    config: BoardConfig | PlotterConfig
    robot: str
    strokes_done: int = 0
    status: str = "new"
    reason: str = ""
    runs: list[dict[str, Any]] = field(default_factory=list)
    limits: SafetyLimits = UR5_LIMITS

    @property
    def path(self) -> Path:
        """The job file."""
        return self.dir / JOB_FILE

    def save(self, durable: bool = True) -> Path:
        """Write ``job.json`` atomically (a crash at any moment leaves a readable file; with
        ``durable``, a power cut too: see :func:`~robocodraw.files.write_atomic`)."""
        limits = {} if isinstance(self.config, PlotterConfig) else {"raised_limits": self.limits.raised()}
        return write_json(
            self.path,
            {
                **limits,
                "version": JOB_VERSION,
                "status": self.status,
                "reason": self.reason,
                "robot": self.robot,
                "strokes_done": self.strokes_done,
                "strokes_total": len(self.plan.strokes),
                "updated": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                "runs": self.runs,
                ("plotter" if isinstance(self.config, PlotterConfig) else "board"): self.config.to_dict(),
                "plan": self.plan.to_dict(),
            },
        )


def new_job(job_dir: str | os.PathLike, plan: PlanStrokes, config: BoardConfig | PlotterConfig, robot: str,
            limits: SafetyLimits = UR5_LIMITS) -> Job:
    """Create a job folder for a plan (an existing unfinished job there is refused); ``limits``: a UR job's absolute limits."""
    job_dir = Path(job_dir)
    if job_dir.exists() and not job_dir.is_dir():
        raise RobocodrawError(f"{job_dir} is a file, expected a folder for the job")
    with folder_lock(job_dir, "job folder"):
        if (job_dir / JOB_FILE).exists():
            old = read_json(job_dir / JOB_FILE, "job file")
            if isinstance(old, dict) and old.get("status") in ("running", "interrupted"):
                raise RobocodrawError(f"{job_dir} holds an unfinished job: continue it (robocodraw resume {job_dir}) or choose another folder")
        job = Job(job_dir, plan, config, robot, limits=limits)
        job.save()
    return job


def load_job(job_dir: str | os.PathLike, limits: SafetyLimits = UR5_LIMITS) -> Job:
    """Read ``DIR/job.json``; a UR job is read and checked with ``limits`` (default the UR5's).

    Raises
    ------
    RobocodrawError
        If the folder holds no job file or it is malformed, or a UR job was made with other
        raised limits than ``limits`` (a job's raised limits must be given again, never dropped).
    """
    job_dir = Path(job_dir)
    data = read_json(job_dir / JOB_FILE, "job file")
    source = str(job_dir / JOB_FILE)
    if not isinstance(data, dict) or data.get("version") != JOB_VERSION:
        raise RobocodrawError(f"{source} is not a robocodraw job file (version {JOB_VERSION})")
    for key in ("plan", "plotter" if "plotter" in data else "board", "robot", "strokes_done"):
        if key not in data:
            raise RobocodrawError(f"{source}: missing field '{key}'")
    plan = PlanStrokes.from_dict(data["plan"], source=f"{source} plan")
    if "plotter" in data:
        check_not_plotter(limits, True)
        config: BoardConfig | PlotterConfig = PlotterConfig.from_dict(data["plotter"], source=f"{source} plotter")
    else:
        made_with = raised_from_record(data.get("raised_limits", {}), source)
        if made_with.raised() != limits.raised():
            given = f"(given: {limits.describe()})"
            if made_with.raised():
                raise RobocodrawError(f"{source} was made with raised safety limits: raise {made_with.describe()} again {given}")
            raise RobocodrawError(f"{source} was made with the UR5 safety limits: raise none {given}")
        config = BoardConfig.from_dict(data["board"], source=f"{source} board", limits=limits)
    done = whole_number(data["strokes_done"], f"{source}: strokes_done", 0, len(plan.strokes))
    if not isinstance(data["robot"], str):
        raise RobocodrawError(f"{source}: robot must be a text like sim, urscript:FILE or ur:IP")
    runs = data.get("runs", [])
    if not isinstance(runs, list):
        raise RobocodrawError(f"{source}: runs must be a list")
    return Job(job_dir, plan, config, data["robot"], done, str(data.get("status", "")), str(data.get("reason", "")), runs, limits)


def resume_spec(job: Job, spec: str | None) -> str:
    """The backend to resume a job on: ``spec`` when given, else the job's own.

    A job file cannot choose where files are written: a job last written as URScript needs
    ``spec="urscript:FILE"`` again.

    Raises
    ------
    RobocodrawError
        If ``spec`` is None and the job's backend writes a file.
    """
    if spec is not None:
        return spec
    if robot_kind(job.robot)[0] is RobotKind.URSCRIPT:
        raise RobocodrawError(
            f"{job.path} was written as URScript ({job.robot}); a job file does not choose where files are written: "
            "give the robot again (`robot=urscript:FILE`, or sim, ur:IP)"
        )
    return job.robot


def checked_program(plan: PlanStrokes, config: BoardConfig | PlotterConfig, first_stroke: int = 0,
                    limits: SafetyLimits = UR5_LIMITS) -> Program | PlotterProgram:
    """The program that draws ``plan.strokes[first_stroke:]``, checked before anything moves.

    A UR program has every pose checked against the board and the absolute limits ``limits``
    (:func:`~robocodraw.robot.program.check_program`); a plotter program every point against the
    page and the machine's travel (:func:`~robocodraw.robot.plotter.build_plotter_program`).

    Raises
    ------
    RobocodrawError
        A refused plan.
    """
    if isinstance(config, PlotterConfig):
        return build_plotter_program(plan, config, first_stroke)
    program = build_program(plan, config, first_stroke=first_stroke, limits=limits)
    check_program(program)
    return program


def program_estimate(program: Program | PlotterProgram, config: BoardConfig | PlotterConfig) -> TimeEstimate:
    """The time estimate of a program: the UR motion model, or the plotter's."""
    if isinstance(program, PlotterProgram):
        return estimate_plotter(program.strokes_mm, config.machine, program.first_stroke)
    return estimate_time(program, config.motion)


def stop_and_go_estimate(plan: PlanStrokes, config: BoardConfig, first_stroke: int = 0,
                         limits: SafetyLimits = UR5_LIMITS) -> TimeEstimate:
    """The time estimate of the same strokes with the stop-and-go motion of earlier versions
    (:func:`~robocodraw.robot.program.stop_and_go_config`), for comparison."""
    before = stop_and_go_config(config)
    return estimate_time(build_program(plan, before, first_stroke=first_stroke, limits=limits), before.motion)


def check_target(config: BoardConfig | PlotterConfig, spec: str) -> RobotKind:
    """The kind of ``spec``, refused when it does not draw this kind of job (a plotter job on a UR, ...)."""
    kind, _ = robot_kind(spec)
    if kind.is_plotter != isinstance(config, PlotterConfig):
        have = "a plotter (page, G-code)" if isinstance(config, PlotterConfig) else "a UR board"
        use = "grbl:PORT" if isinstance(config, PlotterConfig) else "sim, urscript:FILE or ur:IP"
        raise RobocodrawError(f"the robot {spec} cannot draw a job made for {have}; use {use}, or start a new job (robocodraw run)")
    return kind


def job_program(job: Job) -> Program | PlotterProgram:
    """The checked program for the job's unfinished strokes (raises on a refused plan)."""
    return checked_program(job.plan, job.config, job.strokes_done, job.limits)


def run_job(job: Job, backend, robot: str | None = None, on_progress: Callable[[int, int], None] | None = None) -> Job:
    """Run the job's unfinished strokes on a backend, recording progress after every stroke.

    Parameters
    ----------
    job : Job
        From :func:`new_job` or :func:`load_job`.
    backend
        A backend from :mod:`robocodraw.robot.backends` (connected here).
    robot : str, optional
        The backend spec to record (default: keep the job's).
    on_progress : callable, optional
        ``on_progress(strokes_done, strokes_total)`` after every finished stroke.

    Returns
    -------
    Job
        The job, ``status`` ``done`` (or ``written`` for a URScript file).

    Raises
    ------
    RobocodrawError
        On a refused plan, a failed connection, or an interruption (Ctrl-C, lost
        connection, protective stop); the arm is stopped, the pen lifted where possible and
        ``job.json`` says where to resume.
    """
    with folder_lock(job.dir, "job folder"):
        return _run_locked(job, backend, robot, on_progress)


def _run_locked(job: Job, backend, robot: str | None, on_progress: Callable[[int, int], None] | None) -> Job:
    program = job_program(job)
    estimate = program_estimate(program, job.config)
    if robot is not None:
        job.robot = robot
    total = len(job.plan.strokes)
    backend.connect()
    record = {"started": _now(), "first_stroke": job.strokes_done, "robot": job.robot, "estimate_s": round(estimate.total_s, 2)}
    job.runs.append(record)

    # Every stroke is recorded as it is drawn; a real robot's or plotter's record also survives a
    # power cut (a stroke drawn twice is ink on the paper), the simulator's need not.
    durable = not isinstance(backend, SimBackend)

    def stroke_done(stroke: int) -> None:
        job.strokes_done = max(job.strokes_done, stroke + 1)
        job.save(durable)
        if on_progress is not None:
            on_progress(job.strokes_done, total)

    job.status, job.reason = "running", ""
    job.save()
    try:
        backend.execute(program, stroke_done)
    except (KeyboardInterrupt, RobotFault) as exc:
        backend.stop()
        reason = "interrupted (Ctrl-C)" if isinstance(exc, KeyboardInterrupt) else str(exc)
        _finish(job, record, "interrupted", reason)
        raise RobocodrawError(
            f"{reason} after {job.strokes_done} of {total} strokes; the pen was lifted where possible; "
            f"continue with: robocodraw resume {job.dir}"
        ) from None
    except BaseException as exc:
        backend.stop()
        _finish(job, record, "interrupted", f"{type(exc).__name__}: {exc}")
        raise
    finally:
        backend.close()
    if isinstance(backend, URScriptBackend):
        _finish(job, record, "written", "")
    else:
        job.strokes_done = total
        _finish(job, record, "done", "")
    return job


def _finish(job: Job, record: dict[str, Any], status: str, reason: str) -> None:
    job.status, job.reason = status, reason
    record.update(ended=_now(), strokes_done=job.strokes_done, status=status, reason=reason)
    job.save()


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


#: ``progress(description, total)``: a context manager that yields ``update(done, total)``.
Progress = Callable[[str, int], AbstractContextManager[Callable[[int, int], None]]]


def _quiet(_: str) -> None:
    pass


@contextmanager
def no_progress(description: str, total: int) -> Iterator[Callable[[int, int], None]]:
    """The default :data:`Progress`: shows nothing."""
    yield lambda done, total_=0: None


def confirm_motion(spec: str, yes: bool, estimate_s: float, confirm: Callable[[str], bool] | None = None) -> None:
    """A real robot moves only after the operator says so (or ``yes``).

    Parameters
    ----------
    spec : str
        The backend; ``ur:IP`` and ``grbl:PORT`` ask.
    yes : bool
        Move without asking.
    estimate_s : float
        Estimated seconds, shown in the question.
    confirm : callable, optional
        ``confirm(question) -> bool`` asks the operator; None when nobody can be asked (the
        robot then does not move).

    Raises
    ------
    RobocodrawError
        Nobody to ask, or the operator said no.
    """
    kind, where = robot_kind(spec)
    if not kind.moves or yes:
        return
    if confirm is None:
        what = "plotter on" if kind.is_plotter else "robot at"
        raise RobocodrawError(f"the {what} {where} would move: run interactively to confirm, or pass `yes=True`")
    if kind.is_plotter:
        message = f"The plotter on {where} will move now (about {estimate_s:.0f} s). Is the page in place and the pen in its holder?"
    else:
        message = f"The UR robot at {where} will move now (about {estimate_s:.0f} s). Is the workspace clear and the e-stop at hand?"
    if not confirm(message):
        raise RobocodrawError("cancelled by the operator; nothing moved")


def execute_job(job: Job, spec: str, speed: float = 1.0, yes: bool = False, preview: Preview = Preview.ANIMATED, *,
                say: Callable[[str], None] = _quiet, detail: Callable[[str], None] = _quiet,
                confirm: Callable[[str], bool] | None = None, progress: Progress = no_progress,
                grbl: GrblOptions | None = None, halt: threading.Event | None = None,
                faults: FaultSchedule | None = None) -> None:
    """Run a job's unfinished strokes on the backend ``spec``: estimate, confirm, draw, preview.

    ``robocodraw run``, ``robocodraw resume`` and ``robocodraw draw`` call this with their
    messages, question and progress bar; the defaults print nothing and ask nobody (so a real
    robot moves only with ``yes``).

    Parameters
    ----------
    job : Job
        From :func:`new_job` or :func:`load_job`.
    spec : str
        Backend: ``sim``, ``urscript:FILE`` or ``ur:IP`` for a board job, ``grbl:PORT`` for a plotter job.
    speed : float
        Simulator speed (1 real time, 0 as fast as possible).
    yes : bool
        Do not ask before a real robot moves.
    preview : Preview or bool
        What the simulator writes into the job folder (``drawing.png``, ``drawing.gif``); True
        is :attr:`Preview.ANIMATED`, False :attr:`Preview.NONE`.
    say, detail : callable, optional
        Receive the estimate and result lines, and the preview's file names.
    confirm : callable, optional
        ``confirm(question) -> bool`` asks the operator before a real robot moves.
    progress : callable, optional
        ``progress(description, total)``, a context manager yielding ``update(done, total)``;
        an ``update`` that raises :class:`~robocodraw.robot.backends.RobotFault` ends the run
        after that stroke, as an interruption (the booth's pause).
    grbl : GrblOptions, optional
        Baud rate, homing and unlock of a GRBL plotter. Before each new layer the operator is
        asked to change the pen (not with ``yes``: every layer is drawn with the pen in place);
        Ctrl-C holds the feed and asks whether to continue.
    halt : threading.Event, optional
        Set from another thread to stop the arm (or plotter) now and lift the pen (the booth's stop button).
    faults : FaultSchedule, optional
        Faults the simulator raises at wall-clock times (the booth's exhibition-day benchmark).

    Raises
    ------
    RobocodrawError
        Refused plan, bad backend, declined confirmation, failed connection, interruption.
    """
    if isinstance(preview, bool):  # True / False: the animation / nothing, as before the Preview kinds
        preview = Preview.ANIMATED if preview else Preview.NONE
    preview = Preview(preview)
    first = job.strokes_done
    kind = check_target(job.config, spec)
    estimate = program_estimate(job_program(job), job.config)
    say(f"{len(job.plan.strokes) - first} strokes to draw on {spec}: estimated {estimate.summary()}")
    backend = _backend(job, spec, speed, yes, kind.is_plotter, grbl or GrblOptions(), confirm, halt, faults)
    if isinstance(backend, URScriptBackend):
        backend.estimate_s = estimate.total_s
    confirm_motion(spec, yes, estimate.total_s, confirm)
    total = len(job.plan.strokes)
    with folder_lock(job.dir, "job folder"):
        try:
            with progress("drawing", total) as update:
                update(first, total)
                run_job(job, backend, robot=spec, on_progress=update)
        finally:
            if isinstance(backend, SimBackend) and preview is not Preview.NONE:
                files = _write_preview(job, backend, first, animated=preview is Preview.ANIMATED)
                detail("preview: " + ", ".join(str(f) for f in files))
    if isinstance(backend, URScriptBackend):
        say(f"wrote {backend.path} (URScript, {total - first} strokes); job state in {job.path}")
    else:
        say(f"done: {total} of {total} strokes drawn; job state in {job.path}")


def _backend(job: Job, spec: str, speed: float, yes: bool, is_plotter: bool, options: GrblOptions,
             confirm: Callable[[str], bool] | None, halt: threading.Event | None, faults: FaultSchedule | None = None):
    """The backend that ``spec`` names, set up for ``job`` (a plotter asks for each pen change unless ``yes``)."""
    from robocodraw.robot.backends import parse_robot
    from robocodraw.robot.motion import MotionModel

    if not is_plotter:
        return parse_robot(spec, job.config.motion, speed, job.config.pen.lift_m, halt, schedule=faults)
    backend = parse_robot(spec, MotionModel(), halt=halt, baud=options.baud, home=options.home, unlock=options.unlock)
    if not yes and confirm is not None:
        backend.pen_change = lambda layer: confirm(f"Next layer: {layer}. Put its pen in the holder; continue?")
    backend.ask = confirm
    return backend


def _write_preview(job: Job, backend: SimBackend, first: int, animated: bool) -> list[Path]:
    """The simulator's picture of the job: the strokes drawn before this run, then what it traced."""
    from robocodraw.drawing import layer_colour
    from robocodraw.robot.board import image_to_board
    from robocodraw.robot.preview import write_drawing_preview

    plan, config = job.plan, job.config
    done_before = [image_to_board(s, plan.width, plan.height, config.board, config.layout) for s in plan.strokes[:first]]
    inks = [layer_colour(layer) for layer in plan.layers]
    return write_drawing_preview(backend.trace, config.board, job.dir, already_drawn=done_before, inks=inks, animated=animated)
