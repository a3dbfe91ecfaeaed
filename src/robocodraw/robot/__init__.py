"""Robot and plotter output: board frame, programs, time model, backends, resume, previews, exports.

The core is plain functions over small dataclasses, shared by ``robocodraw run`` and
``robocodraw draw``::

    config = load_board(path_or_None)          # BoardConfig: board, layout, pen, motion
    plan = load_plan_strokes("out/plan.json")  # PlanStrokes in drawing order
    program = build_program(plan, config)
    check_program(program)                     # refuses poses off the board
    estimate_time(program, config.motion)      # TimeEstimate
    job = new_job(out_dir, plan, config, "sim"); run_job(job, SimBackend(config.motion))

``robocodraw.robot.job.execute_job(job, spec)`` runs a job as ``robocodraw run`` does (estimate,
operator confirmation for a real robot, progress, simulator preview); the command passes its
messages, question and progress bar as callables.
"""

from robocodraw.robot.board import Board, BoardConfig, Layout, PenSettings, default_board, frame_from_points, load_board, save_board
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits, raise_limits
from robocodraw.robot.motion import MotionModel, transition_seconds, trapezoid_seconds
from robocodraw.robot.plan import PlanStrokes, load_plan_strokes
from robocodraw.robot.program import Program, TimeEstimate, build_program, check_program, estimate_time

__all__ = [
    "Board",
    "BoardConfig",
    "Layout",
    "MotionModel",
    "PenSettings",
    "PlanStrokes",
    "Program",
    "SafetyLimits",
    "TimeEstimate",
    "UR5_LIMITS",
    "build_program",
    "check_program",
    "default_board",
    "estimate_time",
    "frame_from_points",
    "load_board",
    "load_plan_strokes",
    "raise_limits",
    "save_board",
    "transition_seconds",
    "trapezoid_seconds",
]
