"""How faithfully a robot program draws its plan: the drawn line against the planned strokes, and pen clearance.

Both are measured on the path the controller makes (blends included,
:meth:`~robocodraw.robot.program.Program.pen_path`), not on the waypoints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from robocodraw.robot.board import BoardConfig, image_to_board
from robocodraw.robot.plan import PlanStrokes
from robocodraw.robot.program import MoveKind, Program

STEP_M = 0.00005  # sample spacing of both lines (0.05 mm)


@dataclass(frozen=True)
class MotionFidelity:
    """The drawn line against the plan.

    Attributes
    ----------
    hausdorff_m : float
        Largest distance between the pen-down path and the planned strokes, either way
        (the path of a pen-down join across a small gap, which the plan leaves out, only has
        to pass near the strokes it joins).
    low_offset_m : float
        Farthest the pen is, along the board, from a stroke's end while it is above the paper
        but lower than the lift height (0: it only comes lower straight above the points it
        lowers onto or lifts from).
    """

    hausdorff_m: float
    low_offset_m: float


def motion_fidelity(program: Program, plan: PlanStrokes, config: BoardConfig) -> MotionFidelity:
    """Measure a program built from ``plan`` (all its strokes) with ``config``.

    Parameters
    ----------
    program : Program
        From :func:`~robocodraw.robot.program.build_program` with ``first_stroke = 0``.
    plan : PlanStrokes
    config : BoardConfig

    Returns
    -------
    MotionFidelity
    """
    path, target = program.pen_path(STEP_M)
    _, _, _, _, index = program.waypoints()
    kinds = [program.moves[i].kind for i in index]
    joins = _join_targets(program)
    down = (path[:, 2] <= 1e-9) & np.array([kinds[t] is MoveKind.DRAW for t in target])
    on_strokes = down & np.array([t not in joins for t in target])
    planned = np.vstack([_densify(image_to_board(s, plan.width, plan.height, config.board, config.layout)) for s in plan.strokes])
    hausdorff = max(cKDTree(planned).query(path[on_strokes, :2])[0].max(initial=0.0),
                    cKDTree(path[down, :2]).query(planned)[0].max(initial=0.0))
    low = (path[:, 2] > 1e-9) & (path[:, 2] < config.pen.lift_m - 1e-9)
    ends = np.array([m.targets[0, :2] for m in program.moves if m.kind in (MoveKind.LIFT, MoveKind.LOWER)]).reshape(-1, 2)
    offset = cKDTree(ends).query(path[low, :2])[0].max(initial=0.0) if len(ends) and low.any() else 0.0
    return MotionFidelity(float(hausdorff), float(offset))


def _join_targets(program: Program) -> set[int]:
    """Targets reached by a pen-down join: the first target of a stroke drawn straight after the previous one."""
    joins, j, previous = set(), 0, None
    for move in program.moves:
        if move.kind is MoveKind.DRAW and previous is not None and previous.kind is MoveKind.DRAW and previous.stroke != move.stroke:
            joins.add(j)
        j += len(move.targets)
        previous = move
    return joins


def _densify(points: np.ndarray) -> np.ndarray:
    """Points along a polyline at most :data:`STEP_M` apart."""
    pts = np.asarray(points, dtype=float)
    if len(pts) < 2:
        return pts
    out = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:]):
        count = max(1, int(np.ceil(np.linalg.norm(b - a) / STEP_M)))
        out.append(a + np.linspace(0, 1, count + 1)[1:, None] * (b - a))
    return np.vstack(out)
