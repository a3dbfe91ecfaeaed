"""The solver's seeds moved towards one pose all at once: damped least squares on every seed as one array.

:func:`~robocodraw.twin.follow.best_solution` runs the DH model's solver (:func:`robocodraw.robot.kinematics.inverse`)
from each of 18 seeds, one after the other; the workspace map needs it at hundreds of placements. Here the
same iteration (the same DH parameters, Jacobian and damping) runs on all seeds in one numpy array, and
``best_solution`` then finishes each from where it got to, so the answer is still the solver's.
"""

from __future__ import annotations

import numpy as np

from robocodraw.robot.kinematics import SEEDS, UR5_A, UR5_ALPHA, UR5_D

#: Damping of the least squares step, as the DH model's solver's.
DAMPING = 1e-6


def _chain(q: np.ndarray, tool_length_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint axes ``(n, 6, 3)``, joint origins ``(n, 6, 3)`` and TCP transforms ``(n, 4, 4)`` of ``n`` joint vectors."""
    n = len(q)
    transform = np.tile(np.eye(4), (n, 1, 1))
    axes, origins = np.empty((n, 6, 3)), np.empty((n, 6, 3))
    for i in range(6):
        axes[:, i], origins[:, i] = transform[:, :3, 2], transform[:, :3, 3]
        ct, st = np.cos(q[:, i]), np.sin(q[:, i])
        ca, sa = np.cos(UR5_ALPHA[i]), np.sin(UR5_ALPHA[i])
        link = np.zeros((n, 4, 4))
        link[:, 0] = np.column_stack([ct, -st * ca, st * sa, UR5_A[i] * ct])
        link[:, 1] = np.column_stack([st, ct * ca, -ct * sa, UR5_A[i] * st])
        link[:, 2, 1:] = [sa, ca, UR5_D[i]]
        link[:, 3, 3] = 1.0
        transform = transform @ link
    tcp = transform.copy()
    tcp[:, :3, 3] += tcp[:, :3, 2] * tool_length_m
    return axes, origins, tcp


def approach(target: np.ndarray, tool_length_m: float, iterations: int, seeds: np.ndarray = SEEDS) -> np.ndarray:
    """The seeds ``(n, 6)`` after ``iterations`` damped least squares steps towards the 4×4 TCP pose ``target``
    (or each towards its own of ``(n, 4, 4)`` poses)."""
    q = np.array(seeds, dtype=float)
    target = np.broadcast_to(target, (len(q), 4, 4))
    for _ in range(iterations):
        axes, origins, tcp = _chain(q, tool_length_m)
        dp = target[:, :3, 3] - tcp[:, :3, 3]
        dw = 0.5 * np.cross(np.moveaxis(tcp[:, :3, :3], 2, 1), np.moveaxis(target[:, :3, :3], 2, 1)).sum(axis=1)
        jac = np.concatenate([np.cross(axes, tcp[:, None, :3, 3] - origins), axes], axis=2).transpose(0, 2, 1)
        err = np.concatenate([dp, dw], axis=1)
        step = np.linalg.solve(jac @ jac.transpose(0, 2, 1) + DAMPING * np.eye(6), err[:, :, None])
        q += (jac.transpose(0, 2, 1) @ step)[:, :, 0]
    return q
