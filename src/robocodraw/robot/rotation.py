"""Rotation vectors (UR axis-angle) and matrices, without SciPy (whose import takes half a second)."""

from __future__ import annotations

import numpy as np


def matrix_from_rotvec(rotvec: np.ndarray) -> np.ndarray:
    """The 3×3 rotation matrix of a rotation vector (axis × angle in radians), by Rodrigues' formula."""
    v = np.asarray(rotvec, np.float64).reshape(3)
    angle = float(np.linalg.norm(v))
    if angle < 1e-12:
        return np.eye(3)
    k = v / angle
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * cross + (1.0 - np.cos(angle)) * cross @ cross


def rotvec_from_matrix(matrix: np.ndarray) -> np.ndarray:
    """The rotation vector of a 3×3 rotation matrix, angle in [0, π].

    At an angle of π (a tool turned over to face a board) the axis's sign is free; its largest
    component is made positive, as SciPy's ``Rotation.as_rotvec`` does.
    """
    r = np.asarray(matrix, np.float64).reshape(3, 3)
    cos = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    angle = float(np.arccos(cos))
    if angle < 1e-9:
        return np.zeros(3)
    if np.pi - angle > 1e-6:
        axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / (2.0 * np.sin(angle))
        return axis / np.linalg.norm(axis) * angle
    # near π: R ≈ 2 k kᵀ − I, so k k ᵀ = (R + I) / 2; take the column of its largest diagonal entry
    outer = (r + np.eye(3)) / 2.0
    i = int(np.argmax(np.diag(outer)))
    axis = outer[:, i] / np.sqrt(max(outer[i, i], 1e-300))
    axis /= np.linalg.norm(axis)
    if axis[int(np.argmax(np.abs(axis)))] < 0:
        axis = -axis
    return axis * angle
