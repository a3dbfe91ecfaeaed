"""The optional UR5 reachability check: DH forward kinematics, numeric IK, refusals."""

from __future__ import annotations

import numpy as np
import pytest
from robot_fixtures import random_strokes

from robocodraw.errors import RobocodrawError
from robocodraw.robot.board import Board, BoardConfig, default_board
from robocodraw.robot.kinematics import ArmModel, check_reachability, forward, inverse
from robocodraw.robot.plan import PlanStrokes
from robocodraw.robot.program import build_program


def test_forward_kinematics_at_zero_is_the_stretched_arm() -> None:
    t = forward(np.zeros(6))
    # all joints at zero: arm stretched along -x, x = a2 + a3, y = -(d4 + d6), z = d1 - d5
    assert np.allclose(t[:3, 3], [-0.425 - 0.39225, -(0.10915 + 0.0823), 0.089159 - 0.09465])
    assert np.allclose(forward(np.zeros(6), 0.1)[:3, 3], t[:3, 3] + 0.1 * t[:3, 2])


def test_inverse_recovers_random_poses() -> None:
    rng = np.random.default_rng(0)
    arm = ArmModel(tool_length_m=0.12)
    solved = 0
    while solved < 10:
        q = rng.uniform(-2.5, 2.5, 6)
        if min(abs(np.sin(q[2])), abs(np.sin(q[4]))) < 0.3:
            continue  # away from singularities
        solved += 1
        target = forward(q, arm.tool_length_m)
        sol, err, rot = inverse(target, q + rng.normal(0, 0.15, 6), arm)
        assert err < 1e-9 and rot < 1e-9
        assert np.allclose(forward(sol, arm.tool_length_m), target, atol=1e-8)


def small_plan() -> PlanStrokes:
    return PlanStrokes(256, 256, [np.array(s) for s in random_strokes(8, seed=5)])


def test_default_board_is_reachable_with_one_configuration() -> None:
    joints = check_reachability(build_program(small_plan(), default_board()))
    assert np.abs(np.diff(joints, axis=0)).max() < 0.5  # no configuration flips along the path
    assert np.allclose(np.abs(joints[:, 4]), np.pi / 2, atol=0.05)  # wrist 2 steady with the pen vertical


def test_far_board_is_refused() -> None:
    far = BoardConfig(board=Board(origin=(-0.15, -1.2, 0.0)))
    with pytest.raises(RobocodrawError, match=r"out of the UR5's reach"):
        check_reachability(build_program(small_plan(), far))


def test_our_rotation_vectors_match_scipy_including_a_tool_turned_over():
    from scipy.spatial.transform import Rotation

    from robocodraw.robot.rotation import matrix_from_rotvec, rotvec_from_matrix

    rng = np.random.default_rng(3)
    for _ in range(500):
        rotation = Rotation.random(random_state=int(rng.integers(1 << 30)))
        assert np.allclose(rotvec_from_matrix(rotation.as_matrix()), rotation.as_rotvec(), atol=1e-9)
        assert np.allclose(matrix_from_rotvec(rotation.as_rotvec()), rotation.as_matrix(), atol=1e-12)
    for matrix in (np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])):
        assert np.allclose(rotvec_from_matrix(matrix), Rotation.from_matrix(matrix).as_rotvec())
    assert np.allclose(rotvec_from_matrix(np.eye(3)), 0.0)
