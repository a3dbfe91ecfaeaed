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
from typing import Any

import numpy as np

from robocodraw.drawing import Drawing, Plan
from robocodraw.errors import RobocodrawError
from robocodraw.files import folder_lock, read_json, write_json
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
    execute: Callable[..., None] | None = None,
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
        return _draw_in_memory(photo, config, say, board)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise RobocodrawError(f"{out} is a file, expected a folder for the run")
    with folder_lock(out, "run folder"):
        return _draw_locked(photo, out, config, resume, say, execute, board, options, on_stage, stop_before_robot)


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


def _draw_locked(photo, out: Path, config: DrawConfig, resume: bool, say, execute, board, options: dict[str, Any],
                 on_stage: Callable[[str], None] | None, stop_before_robot: bool) -> DrawResult:
    summary = _load_summary(out, photo_digest(photo), resume)
    if resume:
        _check_same_options(out, summary.get("options"), options)
    summary["options"] = options
    summary["config"] = _config_record(config)
    seconds: dict[str, float] = summary["seconds"]
    finished: list[str] = summary["finished"]

    def done(stage: str, elapsed: float, line: str) -> None:
        seconds[stage] = round(elapsed, 4)
        if stage not in finished:
            finished.append(stage)
        write_json(out / SUMMARY, summary)
        say(f"{stage:9s} {seconds[stage]:6.2f} s  {line}")
        if on_stage is not None:
            on_stage(stage)

    from robocodraw.images import load_gray, save_gray
    from robocodraw.style.align import AlignedFace

    # 1. aligned face (and its landmarks and silhouette)
    if "align" in finished and (out / "face.png").exists() and (not config.align or (out / "face.json").exists()):
        aligned = AlignedFace.load(out) if config.align else None
        face = aligned.image if aligned is not None else load_gray(out / "face.png")
    else:
        start = time.perf_counter()
        from PIL import Image

        Image.fromarray(photo).save(out / "photo.png")
        result = _align(photo, config)
        aligned = result if config.align else None
        if aligned is not None:
            aligned.save(out)
        face = aligned.image if aligned is not None else result
        if aligned is None:
            save_gray(out / "face.png", face)
        done("align", time.perf_counter() - start, ("face.png, face.json, person.png" if aligned is not None else "face.png")
             + _align_line(result))

    # 2. avatar
    if "avatar" in finished and (out / "avatar.png").exists():
        avatar = load_gray(out / "avatar.png")
    else:
        start = time.perf_counter()
        avatar = _avatar(face, config)
        save_gray(out / "avatar.png", avatar)
        done("avatar", time.perf_counter() - start, "avatar.png")

    # 3-4. contours and strokes
    if "strokes" in finished and (out / "strokes.json").exists():
        drawing = Drawing.load(out / "strokes.json")
    else:
        from robocodraw.pipeline.sketch import sketch_portrait, write_sketch_outputs

        start = time.perf_counter()
        timings: dict[str, float] = {}
        lines, drawing = sketch_portrait(avatar, aligned if config.parts else None, shading=config.shading, timings=timings)
        write_sketch_outputs(out, avatar, lines, drawing)
        summary["strokes"] = len(drawing)
        done("contours", timings["contours"], f"{int(lines.sum())} line pixels -> contours.png")
        done("strokes", time.perf_counter() - start - timings["contours"],
             f"{len(drawing)} strokes -> strokes.json, sketch.svg, preview.png")

    # 5. plan (and greedy, for comparison)
    from robocodraw.planning import load_plan, save_plan

    if "plan" in finished and (out / "plan.json").exists():
        plan = load_plan(out / "plan.json")
    else:
        start = time.perf_counter()
        plan, greedy = _plans(drawing, config, summary)
        save_plan(plan, out)
        save_plan(greedy, out / "greedy")
        done("plan", time.perf_counter() - start,
             f"{plan.solver}: cost {plan.cost:.0f} px, {plan.lifts} lifts (greedy {greedy.cost:.0f}) -> plan.json, plan.svg")

    # 6. robot program and time estimates
    from robocodraw.robot.plan import load_plan_strokes
    from robocodraw.robot.urscript import write_urscript

    if "program" not in finished:
        start = time.perf_counter()
        program, estimate, greedy_estimate = _estimates(load_plan_strokes(out / "plan.json"),
                                                        load_plan_strokes(out / "greedy" / "plan.json"), board, summary, _plotter(config),
                                                        config.limits)
        write_urscript(program, out / "program.urscript", estimate.total_s)
        done("program", time.perf_counter() - start,
             f"program.urscript; estimated drawing {estimate.total_s:.1f} s (greedy {greedy_estimate.total_s:.1f} s)")
    if stop_before_robot:
        return DrawResult(out, summary, face, avatar, drawing, plan)

    # 7. drawing on the robot (simulated by default)
    if "robot" not in finished:
        from robocodraw.robot.backends import robot_kind
        from robocodraw.robot.job import load_job, new_job

        if execute is None:
            from robocodraw.robot.job import execute_job as execute
        start = time.perf_counter()
        job_file = out / "job.json"
        target = _plotter(config) if robot_kind(config.robot)[0].is_plotter else board
        if resume and job_file.exists():
            job = load_job(out, config.limits)
        else:
            job = new_job(out, load_plan_strokes(out / "plan.json"), target, config.robot, config.limits)
        from robocodraw.robot.preview import Preview

        execute(job, config.robot, config.speed, config.yes, Preview.ANIMATED if config.gif else Preview.STILL)
        previews = (", drawing.png, drawing.gif" if config.gif else ", drawing.png") if config.robot == "sim" else ""
        done("robot", time.perf_counter() - start, f"{config.robot}: job.json{previews}")

    # 8. report picture
    start = time.perf_counter()
    write_report(out, summary)
    done("report", time.perf_counter() - start, "report.png")
    summary["compute_s"] = _compute_s(seconds)
    write_json(out / SUMMARY, summary)
    return DrawResult(out, summary, face, avatar, drawing, plan)


def _draw_in_memory(photo: np.ndarray, config: DrawConfig, say: Callable[[str], None], board) -> DrawResult:
    """:func:`draw_photo` without a run folder: align, avatar, contours, strokes, plan, program."""
    from robocodraw.pipeline.sketch import sketch_portrait
    from robocodraw.robot import PlanStrokes

    summary = _new_summary(photo_digest(photo))
    summary["config"] = _config_record(config)
    seconds: dict[str, float] = summary["seconds"]
    clock = [time.perf_counter()]

    def done(stage: str, line: str, elapsed: float | None = None) -> None:
        now = time.perf_counter()
        seconds[stage] = round(now - clock[0] if elapsed is None else elapsed, 4)
        clock[0] = now
        summary["finished"].append(stage)
        say(f"{stage:9s} {seconds[stage]:6.2f} s  {line}")

    result = _align(photo, config)
    aligned = result if config.align else None
    face = aligned.image if aligned is not None else result
    done("align", "aligned face" + _align_line(result))
    avatar = _avatar(face, config)
    done("avatar", "avatar")
    timings: dict[str, float] = {}
    lines, drawing = sketch_portrait(avatar, aligned if config.parts else None, shading=config.shading, timings=timings)
    summary["strokes"] = len(drawing)
    done("contours", f"{int(lines.sum())} line pixels", timings["contours"])
    done("strokes", f"{len(drawing)} strokes", timings["strokes"])
    plan, greedy = _plans(drawing, config, summary)
    done("plan", f"{plan.solver}: cost {plan.cost:.0f} px, {plan.lifts} lifts (greedy {greedy.cost:.0f})")
    _, estimate, greedy_estimate = _estimates(PlanStrokes.from_plan(plan), PlanStrokes.from_plan(greedy), board, summary, _plotter(config),
                                              config.limits)
    done("program", f"estimated drawing {estimate.total_s:.1f} s (greedy {greedy_estimate.total_s:.1f} s)")
    summary["compute_s"] = _compute_s(seconds)
    return DrawResult(None, summary, face, avatar, drawing, plan)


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
