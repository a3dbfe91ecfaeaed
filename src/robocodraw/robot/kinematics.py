"""Optional reachability check: every pose of a program solved on a UR5 DH model within joint limits.

Standard UR5 Denavit-Hartenberg parameters (Universal Robots' published values), base frame as
the controller's, the TCP ``tool_length_m`` along the flange z axis. Inverse kinematics is solved
numerically (damped least squares on the geometric Jacobian), warm-started along the path so the arm keeps one
configuration; a pose also fails when it is within ``singular_margin`` of a wrist or elbow
singularity, where a linear move would stop the robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.robot.program import Program

UR5_D = np.array([0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823])
UR5_A = np.array([0.0, -0.425, -0.39225, 0.0, 0.0, 0.0])
UR5_ALPHA = np.array([np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0])
UR5_LIMIT = 2 * np.pi  # every UR5 joint turns ±360°


@dataclass
class ArmModel:
    """A UR5 with a straight tool.

    Attributes
    ----------
    tool_length_m : float
        Pen tip distance from the flange along its z axis.
    singular_margin : float
        Smallest allowed ``|sin q3|`` (elbow stretched) and ``|sin q5|`` (wrist aligned).
    tolerance_m : float
        Largest position error of an accepted IK solution.
    """

    tool_length_m: float = 0.12
    singular_margin: float = 0.05
    tolerance_m: float = 1e-5


def _frames(q: np.ndarray, tool_length_m: float) -> list[np.ndarray]:
    """Base-to-joint transforms 0..6 and the TCP (8 matrices)."""
    frames = [np.eye(4)]
    for theta, d, a, alpha in zip(q, UR5_D, UR5_A, UR5_ALPHA):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        frames.append(frames[-1] @ np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]]))
    tool = np.eye(4)
    tool[2, 3] = tool_length_m
    frames.append(frames[-1] @ tool)
    return frames


def forward(q: np.ndarray, tool_length_m: float = 0.0) -> np.ndarray:
    """TCP pose (4×4) of the UR5 at joint angles ``q`` (radians)."""
    return _frames(np.asarray(q, dtype=float), tool_length_m)[-1]


def inverse(target: np.ndarray, seed: np.ndarray, arm: ArmModel, iterations: int = 50) -> tuple[np.ndarray, float, float]:
    """Joint angles reaching a 4×4 TCP pose from ``seed`` (damped least squares on the geometric Jacobian).

    Returns
    -------
    q : ndarray (6,)
    position_error_m, rotation_error_rad : float
    """
    q = np.asarray(seed, dtype=float).copy()
    for _ in range(iterations):
        frames = _frames(q, arm.tool_length_m)
        tcp = frames[-1]
        dp = target[:3, 3] - tcp[:3, 3]
        dw = 0.5 * sum(np.cross(tcp[:3, i], target[:3, i]) for i in range(3))
        if np.linalg.norm(dp) < 1e-9 and np.linalg.norm(dw) < 1e-9:
            break
        jac = np.empty((6, 6))
        for i in range(6):
            z, o = frames[i][:3, 2], frames[i][:3, 3]
            jac[:3, i] = np.cross(z, tcp[:3, 3] - o)
            jac[3:, i] = z
        err = np.concatenate([dp, dw])
        q += jac.T @ np.linalg.solve(jac @ jac.T + 1e-6 * np.eye(6), err)
    tcp = forward(q, arm.tool_length_m)
    rot = 0.5 * sum(np.cross(tcp[:3, i], target[:3, i]) for i in range(3))
    return q, float(np.linalg.norm(target[:3, 3] - tcp[:3, 3])), float(np.linalg.norm(rot))


def pose_matrix(pose: np.ndarray) -> np.ndarray:
    """4×4 matrix of a UR pose ``[x, y, z, rx, ry, rz]``."""
    from robocodraw.robot.rotation import matrix_from_rotvec

    t = np.eye(4)
    t[:3, :3] = matrix_from_rotvec(pose[3:])
    t[:3, 3] = pose[:3]
    return t


SEEDS = np.array(
    [[s, -1.6, e, -1.5 - e / 2, -np.pi / 2, 0.0] for s in np.linspace(-np.pi, np.pi, 9) for e in (1.6, -1.6)]
)


def check_reachability(program: Program, arm: ArmModel | None = None) -> np.ndarray:
    """Solve every pose of the program on the UR5 model along its path.

    Returns
    -------
    ndarray (n, 6)
        Joint angles of the start pose then of every target.

    Raises
    ------
    RobocodrawError
        Naming the first stroke with a pose out of reach or too near a singularity.
    """
    arm = arm or ArmModel()
    points, _, _, _, index = program.waypoints()
    poses = program.board.poses(points)
    owners = ["the start pose"] + [
        "the return home" if program.moves[i].stroke < 0 else program.stroke_name(program.moves[i].stroke) for i in index
    ]
    first = pose_matrix(poses[0])
    tries = [inverse(first, seed, arm, iterations=100) for seed in SEEDS]
    q, err, rot = max(tries, key=lambda t: (_solved(t, arm), _distance_to_singular(t[0], arm)))
    solutions = []
    for k, pose in enumerate(poses):
        if k:
            q, err, rot = inverse(pose_matrix(pose), q, arm)
        if not _solved((q, err, rot), arm):
            raise RobocodrawError(
                f"refused: {owners[k]} is out of the UR5's reach at {np.round(pose[:3], 4).tolist()} m "
                f"(tool {arm.tool_length_m:g} m); move the board closer to the base"
            )
        if _distance_to_singular(q, arm) < 0:
            raise RobocodrawError(f"refused: {owners[k]} passes too near a UR5 singularity (wrist or elbow); move or rotate the board")
        solutions.append(q)
    return np.array(solutions)


def _solved(solution: tuple[np.ndarray, float, float], arm: ArmModel) -> bool:
    q, err, rot = solution
    return err <= arm.tolerance_m and rot <= 1e-4 and bool((np.abs(q) <= UR5_LIMIT).all())


def _distance_to_singular(q: np.ndarray, arm: ArmModel) -> float:
    return min(abs(np.sin(q[2])), abs(np.sin(q[4]))) - arm.singular_margin
