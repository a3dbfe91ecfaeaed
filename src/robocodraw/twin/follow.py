"""Following a program on the twin: inverse kinematics per control step, the arm's position servos, contacts."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robocodraw.robot.kinematics import SEEDS, ArmModel, _distance_to_singular, _frames, inverse, pose_matrix
from robocodraw.robot.program import Program
from robocodraw.robot.urscript import START_JOINT_ACCEL, START_JOINT_SPEED
from robocodraw.twin.config import READY_JOINTS, UR5_JOINT_SPEED_LIMITS, TwinConfig
from robocodraw.twin.model import Scene, import_mujoco
from robocodraw.twin.trajectory import TimedPath, joint_move

#: Inverse kinematics iterations per control step: warm-started from the last step's solution, the
#: damped least squares converge quadratically (1 mm -> 1 µm -> 1 pm).
IK_ITERATIONS = 3
#: Inverse kinematics error above which a pose counts as out of reach and the arm holds still, m.
HOLD_ERROR_M = 1e-4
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
        Where a joint target was cut to the joint's range.
    pen_contact : ndarray (n,) of bool
        The pen tip touches the board.
    touches : list of (int, str, str)
        Step and the two parts of every other contact (pen on the board included).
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
    start_move_s: float = 0.0
    done_s: float = 0.0


def start_joints(program: Program, arm: ArmModel) -> tuple[np.ndarray, float]:
    """Joint angles at the program's start pose, and their position error.

    Of the solutions from the seeds, one that reaches the pose, with the elbow above the shoulder
    (the posture a UR draws in: an elbow-down solution puts the upper arm into the table) and
    farthest from a singularity.
    """
    first = pose_matrix(program.board.poses(program.start)[0])
    tries = [inverse(first, seed, arm, iterations=100) for seed in SEEDS]

    def rank(solution: tuple[np.ndarray, float, float]) -> tuple[bool, bool, float]:
        q, err, _ = solution
        frames = _frames(q, arm.tool_length_m)
        return err > 1e-6, frames[2][2, 3] < frames[1][2, 3], -_distance_to_singular(q, arm)

    q, err, _ = min(tries, key=rank)
    return wrap_angles(q), err


def wrap_angles(q: np.ndarray) -> np.ndarray:
    """Joint angles wrapped into [-pi, pi) (the same pose; the solver's angles drift by whole turns)."""
    return (np.asarray(q, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def follow(program: Program, path: TimedPath, scene: Scene, config: TwinConfig) -> Trace:
    """Drive the twin through the joint move to the start, then along ``path`` (see the module)."""
    arm = ArmModel(tool_length_m=config.tool_length_m, singular_margin=config.singular_margin)
    q_start, _ = start_joints(program, arm)
    ready = np.array(READY_JOINTS)
    ready[0] = q_start[0]
    start_moves = joint_move(ready, q_start, START_JOINT_SPEED, START_JOINT_ACCEL, config.control_period_s)
    model, data = scene.model, scene.data
    mujoco = import_mujoco()
    data.qpos[scene.arm_qpos] = ready
    mujoco.mj_forward(model, data)
    substeps = max(1, round(config.control_period_s / model.opt.timestep))
    previous = ready
    for q in start_moves:
        command(data, q, previous, config.control_period_s)
        mujoco.mj_step(model, data, nstep=substeps)
        previous = q
    n = int(np.ceil((path.duration_s + SETTLE_S) / config.control_period_s)) + 1
    trace = _empty_trace(n, config.control_period_s)
    trace.start_move_s = len(start_moves) * config.control_period_s
    rotation = pose_matrix(program.board.poses(program.start)[0])[:3, :3]
    targets = program.board.to_base(path.at(np.minimum(trace.times, path.duration_s)))
    _run_steps(trace, targets, rotation, q_start, scene, arm, substeps)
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
               substeps: int) -> None:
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
    for k, target in enumerate(targets):
        pose[:3, 3] = target
        q_new, err, _ = inverse(pose, q, arm, iterations=IK_ITERATIONS)
        if err > tolerance:  # out of reach: the controller holds the arm (a UR stops) instead of chasing the pose
            q_new = q
        q_new = q + np.clip(q_new - q, -max_step, max_step)  # the controller never commands a joint past its speed
        clipped = (q_new < limits[:, 0]) | (q_new > limits[:, 1])
        q_new = np.clip(q_new, limits[:, 0], limits[:, 1])
        command(data, q_new, q, period)
        q = q_new
        mujoco.mj_step(model, data, nstep=substeps)
        trace.ik_error_m[k], trace.clipped[k] = err, clipped
        trace.q[k], trace.qvel[k] = data.qpos[scene.arm_qpos], data.qvel[scene.arm_dofs]
        trace.planned[k], trace.tcp[k], trace.tip[k] = target, data.site_xpos[scene.tcp_site], data.site_xpos[scene.tip_site]
        for g1, g2 in data.contact.geom[: data.ncon]:
            a, b = sorted((names.get(int(g1), "?"), names.get(int(g2), "?")))
            if (a, b) == ("board", "tip"):
                trace.pen_contact[k] = True
            else:
                trace.touches.append((k, a, b))
        if k > path_end and np.linalg.norm(trace.tcp[k] - trace.tcp[k - 1]) < REST_SPEED_M_S * period:
            _truncate(trace, k + 1)
            break
    trace.done_s = float(trace.times[len(trace.times) - 1])


def _truncate(trace: Trace, n: int) -> None:
    for name in ("times", "planned", "tcp", "tip", "q", "qvel", "ik_error_m", "clipped", "pen_contact"):
        setattr(trace, name, getattr(trace, name)[:n])
