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
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robocodraw.drawing import Drawing, Plan
from robocodraw.errors import RobocodrawError
from robocodraw.files import LOCK_FILE, folder_lock, read_json
from robocodraw.pipeline.stages import PIPELINE, SUMMARY, ExecuteJob, Work, run_stages
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits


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
        Hatch dark clothes as a layer of their own (the paper's line stage: the avatar's dark
        regions); the hair is always drawn along its own flow.
    align : bool
        Detect and align the face; False uses the whole photo (``--no-align``; then the
        drawing is the paper's line stage, with no face structure to draw parts from).
    parts : bool
        Draw the portrait part by part, with the photo's own lines for the hair, a beard, glasses,
        clothes and expression (:mod:`robocodraw.parts`); False: the paper's pipeline, the
        avatar's traced contours as they are.
    avatar : bool
        With ``parts``: make the AvatarGAN avatar too and let it shape the parts (they snap onto
        its lines; its dark hair gives a hairline and strands). False (the default): the photo's
        lines alone; no avatar is made.
    compare : bool
        Also plan the strokes with greedy and price the stop-and-go motion of earlier versions, for
        comparison (the benchmarks, ``draw --compare``); ``summary.json``'s ``compared`` lists what
        was made. Off by default: neither is drawn, and greedy alone would load the numba kernels.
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
    avatar: bool = False
    compare: bool = False
    seed: int = 0
    time_limit: float | None = None
    board: Path | None = None
    speed: float = 0.0
    gif: bool = False
    yes: bool = False
    model: Path | None = None
    plotter: str | None = None
    limits: SafetyLimits = UR5_LIMITS

    def needs_avatar(self) -> bool:
        """Whether the run makes an avatar: the paper's line stage, or the parts shaped by it."""
        return not (self.parts and self.align) or self.avatar

    def plotter_preset(self) -> str | None:
        """The plotter whose estimate goes into ``summary.json`` (None: no plotter)."""
        from robocodraw.robot.spec import robot_kind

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


def _config_record(config: DrawConfig) -> dict[str, Any]:
    """The run's options as ``summary.json`` records them (paths as text, the raised safety limits by name)."""
    record: dict[str, Any] = {k: (str(v) if isinstance(v, Path) else v) for k, v in config.__dict__.items() if k != "limits"}
    record["raised_limits"] = config.limits.raised()
    return record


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
    report: bool = True,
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
        ``on_stage(stage)`` after each stage is finished and its files are written (the booth
        shows them): a name of :data:`robocodraw.pipeline.stages.PIPELINE`, or ``contours``
        (timed within ``strokes``).
    stop_before_robot : bool
        Return after the robot program: nothing is drawn and no report is made (a later call
        with ``resume=True`` draws; the booth computes while the robot draws someone else).
    report : bool
        Make ``report.png`` at the end (False: the run ends with the robot stage; the booth shows no report).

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
        work = Work(photo, config, board, {**_new_summary(photo_digest(photo)), "config": _config_record(config)})
        return _result(run_stages(work, say, None, "program"))
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise RobocodrawError(f"{out} is a file, expected a folder for the run")
    made = not out.exists()
    try:
        with folder_lock(out, "run folder"):
            work = Work(photo, config, board, {}, out, execute, resume)
            last = "program" if stop_before_robot else PIPELINE[-1 if report else -2].name
            return _draw_locked(work, resume, say, options, on_stage, last)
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
    from robocodraw.robot.limits import check_not_plotter
    from robocodraw.robot.spec import check_robot

    kind, _ = check_robot(config.robot)  # a bad address or a missing extra refused before the first stage
    board = load_board(config.board, config.limits)
    if config.model is not None and not Path(config.model).exists():
        raise RobocodrawError(f"model not found: {config.model}")
    config.plotter_preset()  # refuses a bad `robot`
    check_not_plotter(config.limits, kind.is_plotter)
    solver = Solver(config.solver) if config.solver else DEFAULT_SOLVER
    PlanConfig(seed=config.seed, time_limit=config.time_limit)
    board_text = json.dumps(board.to_dict(), sort_keys=True)
    return board, {
        "align": config.align,
        "parts": config.parts and config.align,
        "avatar": config.needs_avatar(),
        "compare": config.compare,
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


def _draw_locked(work: Work, resume: bool, say, options: dict[str, Any], on_stage, last: str) -> DrawResult:
    out = work.out
    created = not out.exists() or not any(p.name != LOCK_FILE for p in out.iterdir())
    work.summary = _load_summary(out, photo_digest(work.photo), resume)
    if resume:
        _check_same_options(out, work.summary.get("options"), options)
    work.summary["options"] = options
    work.summary["config"] = _config_record(work.config)
    try:
        return _result(run_stages(work, say, on_stage, last))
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


def _result(work: Work) -> DrawResult:
    return DrawResult(work.out, work.summary, work.face, work.avatar, work.drawing, work.plan)
