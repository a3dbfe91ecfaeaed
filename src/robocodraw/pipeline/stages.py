"""The stages of ``draw`` as a table: :data:`PIPELINE`, run in order by :func:`run_stages`.

Each :class:`Stage` computes some of the :class:`Work`'s fields and, with a run folder, writes them
there and reads them back when a resumed run finds the stage finished.
:func:`robocodraw.pipeline.draw.draw_photo` builds the :class:`Work` and calls :func:`run_stages`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from robocodraw.drawing import Drawing, Plan
from robocodraw.files import write_json
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits

if TYPE_CHECKING:  # hints only: draw.py imports this module (DrawConfig), and the stages load the rest when they run
    from robocodraw.face.align import AlignedFace
    from robocodraw.pipeline.draw import DrawConfig
    from robocodraw.robot.board import BoardConfig
    from robocodraw.robot.program import Program, TimeEstimate

SUMMARY = "summary.json"


def _align_line(aligned: AlignedFace | None) -> str:
    if aligned is None:
        return " (whole photo, no alignment)"
    faces = aligned.landmarks.faces
    return " (468 landmarks" + (f"; {faces} faces, the largest drawn)" if faces > 1 else ")")


def _avatar(face: np.ndarray, config: DrawConfig) -> np.ndarray:
    from robocodraw.style import load_default_model, load_generator, photo_to_avatar

    model = load_generator(config.model) if config.model else load_default_model()
    return photo_to_avatar(face, model)


def _plans(drawing: Drawing, config: DrawConfig, summary: dict[str, Any]) -> tuple[Plan, Plan | None]:
    """The plan with the configured solver and, with ``config.compare``, greedy's, recorded in ``summary``."""
    from robocodraw.planning import DEFAULT_SOLVER, PlanConfig, Solver
    from robocodraw.planning.layers import plan_layers

    solver = Solver(config.solver) if config.solver else DEFAULT_SOLVER
    plan_config = PlanConfig(seed=config.seed, time_limit=config.time_limit)
    plan = plan_layers(drawing, solver, config=plan_config)
    summary["plan"] = {"solver": plan.solver, "cost": plan.cost, "lifts": plan.lifts, "travel_px": plan.travel_px}
    summary["compared"] = ["greedy", "stop_and_go"] if config.compare else []
    if not config.compare:
        return plan, None
    greedy = plan_layers(drawing, Solver.GREEDY, config=plan_config)
    summary["greedy"] = {"cost": greedy.cost, "lifts": greedy.lifts, "travel_px": greedy.travel_px}
    return plan, greedy


def _estimates(plan, greedy, board, summary: dict[str, Any], plotter=None, limits: SafetyLimits = UR5_LIMITS):
    """The robot program of ``plan`` (PlanStrokes), checked with ``limits``, and its time estimate, in ``summary``.

    With ``greedy`` (a PlanStrokes, or None), greedy's estimate and the stop-and-go motion's too;
    with a plotter (a PlotterConfig) its estimates, as ``summary["estimated_plotter_s"]``.
    Returns ``(program, estimate, greedy_estimate or None)``.
    """
    from robocodraw.robot import build_program, check_program, estimate_time
    from robocodraw.robot.plotter import estimate_plotter, plotter_strokes_mm
    from robocodraw.robot.program import stop_and_go_config

    program = build_program(plan, board, limits=limits)
    check_program(program)
    estimate = estimate_time(program, board.motion)
    summary["estimated_drawing_s"] = {"chosen": round(estimate.total_s, 2),
                                      **{k: v for k, v in estimate.breakdown().items() if k != "total"}}
    greedy_estimate = None
    if greedy is not None:
        greedy_estimate = estimate_time(build_program(greedy, board, limits=limits), board.motion)
        before = stop_and_go_config(board)
        summary["estimated_drawing_s"].update(
            greedy=round(greedy_estimate.total_s, 2),
            stop_and_go=estimate_time(build_program(plan, before, limits=limits), before.motion).breakdown())
    if plotter is not None:
        seconds = {name: round(estimate_plotter(plotter_strokes_mm(p, plotter), plotter.machine).total_s, 2)
                   for name, p in (("chosen", plan), ("greedy", greedy)) if p is not None}
        summary["estimated_plotter_s"] = {"page": plotter.layout.page, **seconds, "machine": plotter.machine.to_dict()}
    return program, estimate, greedy_estimate


def _plotter(config: DrawConfig):
    """The run's PlotterConfig (an A4 page, a servo pen: M5 up, M3 S1000 down), or None without a plotter."""
    from robocodraw.robot.export import GcodeSettings
    from robocodraw.robot.plotter import plotter_config

    preset = config.plotter_preset()
    return None if preset is None else plotter_config(preset, gcode=GcodeSettings("M5", "M3 S1000"))


def _compute_s(seconds: dict[str, float]) -> float:
    return round(sum(v for k, v in seconds.items() if k not in ("robot", "report")), 3)


class ExecuteJob(Protocol):
    """The robot stage's callback: draw ``job`` on ``robot`` (see :func:`robocodraw.robot.job.execute_job`)."""

    def __call__(self, job: Any, robot: str, speed: float, yes: bool, preview: Any) -> None: ...


@dataclass
class Work:
    """What the stages of one run share: its inputs, and each stage's output once it has run."""

    photo: np.ndarray
    config: DrawConfig
    board: BoardConfig
    summary: dict[str, Any]
    out: Path | None = None
    execute: ExecuteJob | None = None
    resume: bool = False
    aligned: AlignedFace | None = None  # None when the whole photo is drawn (``config.align`` off)
    face: np.ndarray | None = None  # the gray frame every later stage works on
    avatar: np.ndarray | None = None
    lines: np.ndarray | None = None
    drawing: Drawing | None = None
    plan: Plan | None = None
    greedy: Plan | None = None
    program: Program | None = None
    estimate: TimeEstimate | None = None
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


def _align_stage(work: Work) -> list[Done]:
    from robocodraw.face import align_face, prepare_unaligned

    if work.config.align:
        work.aligned = align_face(work.photo)
        work.face = work.aligned.image
    else:
        work.aligned, work.face = None, prepare_unaligned(work.photo)
    return [Done("align", _align_line(work.aligned).strip(" ()") or "aligned")]


def _save_align(work: Work, out: Path) -> str:
    from PIL import Image

    from robocodraw.images import save_gray

    Image.fromarray(work.photo).save(out / "photo.png")
    if work.config.align:
        work.aligned.save(out)
        return "face.png, face.json, person.png"
    save_gray(out / "face.png", work.face)
    return "face.png"


def _load_align(work: Work, out: Path) -> bool:
    from robocodraw.face.align import AlignedFace
    from robocodraw.images import load_gray

    if not (out / "face.png").exists() or (work.config.align and not (out / "face.json").exists()):
        return False
    if work.config.align:
        work.aligned = AlignedFace.load(out)
        work.face = work.aligned.image
    else:
        work.aligned, work.face = None, load_gray(out / "face.png")
    return True


def _avatar_stage(work: Work) -> list[Done]:
    if not work.config.needs_avatar():
        return []  # the photo's own lines draw it; the stage is not listed
    work.avatar = _avatar(work.face, work.config)
    return [Done("avatar", "avatar")]


def _save_avatar(work: Work, out: Path) -> str:
    from robocodraw.images import save_gray

    if work.avatar is None:
        return ""
    save_gray(out / "avatar.png", work.avatar)
    return "avatar.png"


def _load_avatar(work: Work, out: Path) -> bool:
    from robocodraw.images import load_gray

    if not work.config.needs_avatar():
        return True
    if not (out / "avatar.png").exists():
        return False
    work.avatar = load_gray(out / "avatar.png")
    return True


def _strokes_stage(work: Work) -> list[Done]:
    from robocodraw.pipeline.sketch import sketch_likeness, sketch_portrait

    if work.config.parts and work.config.align:
        work.lines, work.drawing, likeness = sketch_likeness(work.aligned, work.avatar, shading=work.config.shading,
                                                             timings=work.timings)
        work.summary["likeness"] = {"beard": likeness.beard, "beard_strength": likeness.beard_strength,
                                    "glasses": likeness.glasses,
                                    "strokes": {part: likeness.parts.count(part) for part in sorted(set(likeness.parts))}}
    else:
        work.lines, work.drawing = sketch_portrait(work.avatar, None, shading=work.config.shading, timings=work.timings)
    work.summary["strokes"] = len(work.drawing)
    return [Done("contours", f"{int(work.lines.sum())} line pixels", work.timings["contours"]), Done("strokes", f"{len(work.drawing)} strokes")]


def _save_strokes(work: Work, out: Path) -> str:
    from robocodraw.pipeline.sketch import write_sketch_outputs

    write_sketch_outputs(out, work.avatar if work.avatar is not None else work.face, work.lines, work.drawing)
    return "contours.png, strokes.json, sketch.svg, preview.png"


def _load_strokes(work: Work, out: Path) -> bool:
    if not (out / "strokes.json").exists():
        return False
    work.drawing = Drawing.load(out / "strokes.json")
    return True


def _plan_stage(work: Work) -> list[Done]:
    work.plan, work.greedy = _plans(work.drawing, work.config, work.summary)
    compared = f" (greedy {work.greedy.cost:.0f})" if work.greedy is not None else ""
    return [Done("plan", f"{work.plan.solver}: cost {work.plan.cost:.0f} px, {work.plan.lifts} lifts{compared}")]


def _save_plan(work: Work, out: Path) -> str:
    from robocodraw.planning import save_plan

    save_plan(work.plan, out)
    if work.greedy is not None:
        save_plan(work.greedy, out / "greedy")
    return "plan.json, plan.svg"


def _load_plan(work: Work, out: Path) -> bool:
    from robocodraw.planning import load_plan

    greedy = out / "greedy" / "plan.json"
    if not (out / "plan.json").exists() or (work.config.compare and not greedy.exists()):
        return False
    work.plan = load_plan(out / "plan.json")
    work.greedy = load_plan(greedy) if work.config.compare else None
    return True


def _program_stage(work: Work) -> list[Done]:
    greedy = work.plan_strokes(work.greedy, "greedy/plan.json") if work.greedy is not None else None
    work.program, work.estimate, greedy_estimate = _estimates(work.plan_strokes(work.plan), greedy, work.board, work.summary,
                                                              _plotter(work.config), work.config.limits)
    ur = f"{work.estimate.total_s:.1f} s" + (f" (greedy {greedy_estimate.total_s:.1f} s)" if greedy_estimate else "")
    plotter = work.summary.get("estimated_plotter_s")
    if plotter is None:
        line = f"estimated drawing {ur}"
    else:
        versus = f" (greedy {plotter['greedy']:.1f} s)" if "greedy" in plotter else ""
        line = f"estimated drawing on the {work.config.plotter_preset()} plotter {plotter['chosen']:.1f} s{versus}, on the UR arm {ur}"
    return [Done("program", line)]


def _save_program(work: Work, out: Path) -> str:
    from robocodraw.robot.urscript import write_urscript

    write_urscript(work.program, out / "program.urscript", work.estimate.total_s)
    return "program.urscript"


def _robot_stage(work: Work) -> list[Done]:
    from robocodraw.robot.job import execute_job, load_job, new_job
    from robocodraw.robot.preview import Preview
    from robocodraw.robot.spec import robot_kind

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


def _report_stage(work: Work) -> list[Done]:
    from robocodraw.pipeline.report import write_report

    write_report(work.out, work.summary)
    return [Done("report", "report.png")]


@dataclass(frozen=True)
class Stage:
    """One row of :data:`PIPELINE`.

    Attributes
    ----------
    name : str
        The stage's name in ``summary.json`` (its ``finished`` list).
    compute : callable
        ``compute(work) -> [Done, ...]``: runs the stage, sets its :class:`Work` fields.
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
    compute: Callable[[Work], list[Done]]
    save: Callable[[Work, Path], str] | None = None
    load: Callable[[Work, Path], bool] | None = None
    needs_folder: bool = False
    always: bool = False


#: The stages of ``draw``, in order.
PIPELINE = (
    Stage("align", _align_stage, _save_align, _load_align),
    Stage("avatar", _avatar_stage, _save_avatar, _load_avatar),
    Stage("strokes", _strokes_stage, _save_strokes, _load_strokes),
    Stage("plan", _plan_stage, _save_plan, _load_plan),
    Stage("program", _program_stage, _save_program),
    Stage("robot", _robot_stage, needs_folder=True),
    Stage("report", _report_stage, needs_folder=True, always=True),
)


def run_stages(work: Work, say: Callable[[str], None], on_stage: Callable[[str], None] | None, last: str) -> Work:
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
    if out is not None and any(stage.needs_folder and stage.name == last for stage in PIPELINE):  # the run ended in the folder
        write_json(out / SUMMARY, summary)
    return work

