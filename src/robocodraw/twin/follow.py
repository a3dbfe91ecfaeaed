"""Following a program on the twin: inverse kinematics per control step, the arm's position servos, contacts."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robocodraw.robot.kinematics import SEEDS, ArmModel, _distance_to_singular, _frames, inverse, pose_matrix
from robocodraw.robot.program import Program
from robocodraw.robot.urscript import START_JOINT_ACCEL, START_JOINT_SPEED
from robocodraw.twin.config import READY_JOINTS, UR5_JOINT_SPEED_LIMITS, TwinConfig
from robocodraw.twin.model import Scene, import_mujoco, mujoco_warnings
from robocodraw.twin.trajectory import TimedPath, joint_move

#: Inverse kinematics iterations per control step: warm-started from the last step's solution, the
#: damped least squares converge quadratically (1 mm -> 1 µm -> 1 pm).
IK_ITERATIONS = 3
#: Inverse kinematics error above which a pose counts as out of reach and the arm holds still, m.
HOLD_ERROR_M = 1e-4
#: Singularity distances (``min(|sin q3|, |sin q5|)``) this close count as equal when choosing the start posture.
SINGULAR_BIN = 0.05
#: Longest wait after the path's last sample for the arm to settle on the end pose, s.
SETTLE_S = 0.5
#: TCP speed under which the arm counts as at rest at the end, m/s.
REST_SPEED_M_S = 0.002


@dataclass
class Trace:
    """What the twin observed at each control step of the program (the joint move to the start not included).

    Attributes
    ----------
    times : ndarray (n,)
        Seconds from the program's start pose.
    planned : ndarray (n, 3)
        Base-frame point the controller commanded.
    tcp, tip : ndarray (n, 3)
        TCP and pen tip (which rides on the pen's spring), base frame.
    q, qvel : ndarray (n, 6)
        Joint angles and speeds of the simulated arm.
    ik_error_m : ndarray (n,)
        Position error of the inverse kinematics solution (0 when the pose is reachable).
    clipped : ndarray (n, 6) of bool
        Where a joint target fell outside the joint's range (the arm then stops: ``stopped_at``).
    pen_contact : ndarray (n,) of bool
        The pen tip touches the board.
    touches : list of (int, str, str)
        Step and the two parts of every other contact (pen on the board included).
    warnings : list of (int, str)
        Step (-1: the joint move to the start) and text of each MuJoCo warning (an unstable simulation).
    stopped_at : int
        Step at which a joint would have left its range and the controller stopped the arm (a UR's protective
        stop: it stays where it is to the end); -1 when it never did.
    start_move_s : float
        Seconds of the joint move to the start pose.
    done_s : float
        When the arm came to rest on the end pose.
    """

    times: np.ndarray
    planned: np.ndarray
    tcp: np.ndarray
    tip: np.ndarray
    q: np.ndarray
    qvel: np.ndarray
    ik_error_m: np.ndarray
    clipped: np.ndarray
    pen_contact: np.ndarray
    touches: list[tuple[int, str, str]] = field(default_factory=list)
    warnings: list[tuple[int, str]] = field(default_factory=list)
    stopped_at: int = -1
    start_move_s: float = 0.0
    done_s: float = 0.0


def start_joints(program: Program, arm: ArmModel, limits: np.ndarray | None = None,
                 scene: Scene | None = None) -> tuple[np.ndarray, float]:
    """Joint angles at the program's start pose, and their position error (see :func:`best_solution`)."""
    return best_solution(pose_matrix(program.board.poses(program.start)[0]), arm, limits, scene)


def best_solution(target: np.ndarray, arm: ArmModel, limits: np.ndarray | None = None,
                  scene: Scene | None = None, iterations: int = 100, seeds: np.ndarray = SEEDS) -> tuple[np.ndarray, float]:
    """Joint angles reaching the 4×4 TCP pose ``target``, and their position error.

    Of the solutions from the seeds, one that reaches the pose, inside the joint ranges ``limits``
    (``(6, 2)``, radians; ``None``: any), touching nothing in ``scene`` (when given: a posture folded
    back on itself reaches too, holder against the upper arm), with the elbow above the shoulder (the
    posture a UR draws in: an elbow-down solution puts the upper arm into the table) and farthest from a
    singularity (to :data:`SINGULAR_BIN`; between postures as far from one, the one with the elbow highest:
    the singularity distance cannot tell the drawing posture from the one folded back over the shoulder).
    ``iterations`` of the solver per seed (of :data:`~robocodraw.robot.kinematics.SEEDS` unless given others).
    """
    tries = [inverse(target, seed, arm, iterations=iterations) for seed in seeds]

    def rank(solution: tuple[np.ndarray, float, float]) -> tuple[bool, bool, bool, bool, float, float]:
        q, err, _ = solution
        q = into_range(q, limits)
        frames = _frames(q, arm.tool_length_m)
        outside = limits is not None and bool(((q < limits[:, 0]) | (q > limits[:, 1])).any())
        touching = err <= 1e-6 and scene is not None and bool(scene.contacts_at(q))
        singular = round(_distance_to_singular(q, arm) / SINGULAR_BIN)
        return err > 1e-6, outside, touching, frames[2][2, 3] < frames[1][2, 3], -singular, -frames[2][2, 3]

    q, err, _ = min(tries, key=rank)
    return into_range(q, limits), err


def wrap_angles(q: np.ndarray) -> np.ndarray:
    """Joint angles wrapped into [-pi, pi) (the same pose; the solver's angles drift by whole turns)."""
    return (np.asarray(q, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def into_range(q: np.ndarray, limits: np.ndarray | None) -> np.ndarray:
    """Each joint angle turned by whole turns to the nearest to the middle of its range (``None``: wrapped into [-pi, pi)).

    The same pose; when the angle fits the range at all, it is then inside it.
    """
    q = wrap_angles(q)
    if limits is None:
        return q
    centre = np.asarray(limits, dtype=float).mean(axis=1)
    return q + 2 * np.pi * np.round((centre - q) / (2 * np.pi))


def follow(program: Program, path: TimedPath, scene: Scene, config: TwinConfig) -> Trace:
    """Drive the twin through the joint move to the start, then along ``path`` (see the module)."""
    arm = ArmModel(tool_length_m=config.tool_length_m, singular_margin=config.singular_margin)
    limits = scene.joint_range()
    q_start, _ = start_joints(program, arm, limits, scene)
    ready = into_range(np.array(READY_JOINTS), limits)
    ready[0] = q_start[0]
    ready = np.clip(ready, limits[:, 0], limits[:, 1])
    start_moves = joint_move(ready, q_start, START_JOINT_SPEED, START_JOINT_ACCEL, config.control_period_s)
    start_moves = np.clip(start_moves, limits[:, 0], limits[:, 1])  # the controller never commands past a range
    model, data = scene.model, scene.data
    mujoco = import_mujoco()
    n = int(np.ceil((path.duration_s + SETTLE_S) / config.control_period_s)) + 1
    trace = _empty_trace(n, config.control_period_s)
    trace.start_move_s = len(start_moves) * config.control_period_s
    rotation = pose_matrix(program.board.poses(program.start)[0])[:3, :3]
    targets = program.board.to_base(path.at(np.minimum(trace.times, path.duration_s)))
    substeps = max(1, round(config.control_period_s / model.opt.timestep))
    with mujoco_warnings() as messages:
        data.qpos[scene.arm_qpos] = ready
        mujoco.mj_forward(model, data)
        previous = ready
        for q in start_moves:
            command(data, q, previous, config.control_period_s)
            mujoco.mj_step(model, data, nstep=substeps)
            previous = q
        trace.warnings += [(-1, m) for m in messages]
        _run_steps(trace, targets, rotation, q_start, scene, arm, substeps, messages)
    return trace


def command(data, q: np.ndarray, previous: np.ndarray, period: float) -> None:
    """Servo targets: the joint angles ``q`` and the speed from ``previous`` (the velocity feedforward)."""
    data.ctrl[:6] = q
    data.ctrl[6:12] = (q - previous) / period


def _empty_trace(n: int, period: float) -> Trace:
    return Trace(times=np.arange(n) * period, planned=np.zeros((n, 3)), tcp=np.zeros((n, 3)), tip=np.zeros((n, 3)),
                 q=np.zeros((n, 6)), qvel=np.zeros((n, 6)), ik_error_m=np.zeros(n), clipped=np.zeros((n, 6), dtype=bool),
                 pen_contact=np.zeros(n, dtype=bool))


def _run_steps(trace: Trace, targets: np.ndarray, rotation: np.ndarray, q: np.ndarray, scene: Scene, arm: ArmModel,
               substeps: int, messages: list[str]) -> None:
    """The control loop: solve, limit, command, step, observe; ends once the arm rests on the end pose."""
    mujoco = import_mujoco()
    model, data = scene.model, scene.data
    limits = scene.joint_range()
    period = float(trace.times[1] - trace.times[0]) if len(trace.times) > 1 else 0.002
    max_step = np.array(UR5_JOINT_SPEED_LIMITS) * period
    tolerance = HOLD_ERROR_M
    pose = np.eye(4)
    pose[:3, :3] = rotation
    names = {g: name for name, g in scene.geoms.items()}
    path_end = len(targets) - int(round(SETTLE_S / period)) - 1
    q = np.clip(q, limits[:, 0], limits[:, 1])
    for k, target in enumerate(targets):
        pose[:3, 3] = target
        q_new, err, _ = inverse(pose, q, arm, iterations=IK_ITERATIONS)
        if err > tolerance or trace.stopped_at >= 0:  # out of reach or stopped: the controller holds the arm
            q_new = q
        q_new = q + np.clip(q_new - q, -max_step, max_step)  # the controller never commands a joint past its speed
        clipped = (q_new < limits[:, 0]) | (q_new > limits[:, 1])
        if clipped.any():  # a joint would leave its range: the UR's protective stop, the arm stays where it is
            trace.stopped_at, q_new = k, q
        command(data, q_new, q, period)
        q = q_new
        mujoco.mj_step(model, data, nstep=substeps)
        if len(messages) > len(trace.warnings):
            trace.warnings += [(k, m) for m in messages[len(trace.warnings):]]
        trace.ik_error_m[k], trace.clipped[k] = err, clipped
        _observe(trace, k, target, scene, names)
        if k > path_end and np.linalg.norm(trace.tcp[k] - trace.tcp[k - 1]) < REST_SPEED_M_S * period:
            _truncate(trace, k + 1)
            break
    trace.done_s = float(trace.times[len(trace.times) - 1])


def _observe(trace: Trace, k: int, target: np.ndarray, scene: Scene, names: dict[int, str]) -> None:
    """Step ``k`` of the trace: joints, TCP, pen tip and contacts of the scene's state."""
    data = scene.data
    trace.q[k], trace.qvel[k] = data.qpos[scene.arm_qpos], data.qvel[scene.arm_dofs]
    trace.planned[k], trace.tcp[k], trace.tip[k] = target, data.site_xpos[scene.tcp_site], data.site_xpos[scene.tip_site]
    for g1, g2 in data.contact.geom[: data.ncon]:
        a, b = sorted((names.get(int(g1), "?"), names.get(int(g2), "?")))
        if (a, b) == ("board", "tip"):
            trace.pen_contact[k] = True
        else:
            trace.touches.append((k, a, b))


def _truncate(trace: Trace, n: int) -> None:
    for name in ("times", "planned", "tcp", "tip", "q", "qvel", "ik_error_m", "clipped", "pen_contact"):
        setattr(trace, name, getattr(trace, name)[:n])
