"""What the robot program spends between and across strokes, as prices for the planner.

:func:`time_cost_matrix` gives the seconds of every transition between stroke ends as
:func:`~robocodraw.robot.program.build_program` makes it, pen-down joins included (priced by the
corner the arm runs through there); :func:`robocodraw.robot.time_plan.plan_for_time` refines its plans with it.
"""

from __future__ import annotations

import numpy as np

from robocodraw.robot.board import BoardConfig, layout_transform
from robocodraw.robot.motion import run_segment_seconds, transition_seconds
from robocodraw.robot.program import board_waypoints, corner_radii


def pen_down_seconds(uv: np.ndarray, config: BoardConfig) -> float:
    """Seconds of one pen-down run through board waypoints ``(n, 2)``, from rest to rest, blended
    as :func:`build_program` blends it (every waypoint between the first and the last)."""
    motion = config.motion
    points = np.column_stack([uv, np.full(len(uv), -config.pen.depth_m)])
    if len(points) < 2:
        return 0.0
    blend = corner_radii(points, config)[1:]
    blend[-1] = 0.0
    n = len(blend)
    return float(motion.calibration * run_segment_seconds(points, blend, np.full(n, motion.draw_speed), np.full(n, motion.draw_accel)).sum())


def transition_prices(from_px: np.ndarray, to_px: np.ndarray, width: float, height: float, config: BoardConfig) -> np.ndarray:
    """Seconds from each stroke end ``(n, 2)`` to each next stroke start (image pixels) by the pen-up
    distance alone: :func:`~robocodraw.robot.motion.transition_seconds` with the board's pen and motion
    (blended lifts with smooth motion; a join priced as one rest-to-rest move)."""
    px_to_m, _, _ = layout_transform(width, height, config.board, config.layout)
    pen, motion = config.pen, config.motion
    blend = motion.blend_radius_m if pen.smooth else 0.0
    return transition_seconds(from_px, to_px, None, motion, px_to_m, pen.lift_m, pen.depth_m, pen.lift_threshold_m, blend)


def time_cost_matrix(strokes: list[np.ndarray], width: float, height: float, home: tuple[float, float],
                     config: BoardConfig) -> np.ndarray:
    """Seconds of every transition between stroke ends as :func:`build_program` makes it.

    Points are ``[home, start 0, end 0, start 1, end 1, ...]`` (image pixels), as the planner
    numbers them. A lifted transition costs what :func:`transition_prices` gives (lift, travel,
    lower, blended). A pen-down join costs what it adds to the drawing: the
    seconds of the two strokes drawn as one blended run less those of each drawn alone, so a
    straight join costs less than a hairpin one (possibly less than nothing: the arm need not
    stop). Runs of three or more joined strokes are priced pair by pair.

    Returns
    -------
    ndarray (2K + 1, 2K + 1)
        Symmetric; entries between the two ends of one stroke are meaningless.
    """
    px_to_m, _, _ = layout_transform(width, height, config.board, config.layout)
    pen = config.pen
    ends = [np.asarray(home, np.float64).reshape(1, 2)]
    for stroke in strokes:
        ends.append(np.asarray(stroke, np.float64)[[0, -1]])
    points = np.vstack(ends)
    n = len(points)
    cost = transition_prices(np.repeat(points, n, axis=0), np.tile(points, (n, 1)), width, height, config).reshape(n, n)
    gap = np.linalg.norm(points[:, None] - points[None], axis=2) * px_to_m
    owner = np.concatenate([[-1], np.repeat(np.arange(len(strokes)), 2)])
    near = (gap <= pen.lift_threshold_m) & (owner[:, None] != owner[None]) & (owner[:, None] >= 0) & (owner[None] >= 0)
    joined_strokes = np.unique(owner[np.nonzero(near)[0]])  # only these need their waypoints
    waypoints = {s: board_waypoints(strokes[s], width, height, config) for s in joined_strokes.tolist()}
    alone = {s: pen_down_seconds(uv, config) for s, uv in waypoints.items()}
    for p, q in zip(*np.nonzero(np.triu(near))):
        first = waypoints[owner[p]] if p % 2 == 0 else waypoints[owner[p]][::-1]  # drawn so that it ends at p
        second = waypoints[owner[q]] if q % 2 == 1 else waypoints[owner[q]][::-1]  # drawn from q
        if np.hypot(*(second[0] - first[-1])) <= 1e-12:
            second = second[1:]
        joined = pen_down_seconds(np.vstack([first, second]), config) - alone[owner[p]] - alone[owner[q]]
        cost[p, q] = cost[q, p] = joined
    return cost
