"""The controller's path in time: the blended ``movel`` path at its speeds and accelerations, and the joint move to the start.

The path is the one the controller makes through the program's waypoints (blends included,
:meth:`~robocodraw.robot.program.Program.pen_path`), sampled every ``path_step_m``. Its speed
profile is found on the samples themselves, not from the time model's formulas: at most each
move's speed, zero at every unblended waypoint, at most ``sqrt(a / curvature)`` through the blends,
and within the move's acceleration forwards and backwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robocodraw.robot.motion import trapezoid_seconds
from robocodraw.robot.program import MoveKind, Program


@dataclass
class TimedPath:
    """Samples of the pen path with the time at which the controller passes each.

    Attributes
    ----------
    points : ndarray (k, 3)
        Board ``(u, v, z)`` samples, the start first.
    times : ndarray (k,)
        Seconds from the start of the program.
    target : ndarray (k,)
        Index (into the targets of :meth:`Program.waypoints`) of the target being moved to.
    move : ndarray (k,)
        Index of the move (into ``program.moves``) each sample belongs to.
    """

    points: np.ndarray
    times: np.ndarray
    target: np.ndarray
    move: np.ndarray

    @property
    def duration_s(self) -> float:
        """Seconds from the start pose to the end of the program."""
        return float(self.times[-1]) if len(self.times) else 0.0

    def at(self, t: float | np.ndarray) -> np.ndarray:
        """Board points at times ``t`` (linear between samples)."""
        return np.column_stack([np.interp(t, self.times, self.points[:, i]) for i in range(3)])

    def sample_index(self, t: float) -> int:
        """Index of the sample being moved to at time ``t``."""
        return int(min(np.searchsorted(self.times, t), len(self.times) - 1))


def timed_path(program: Program, step_m: float) -> TimedPath:
    """The program's path sampled every ``step_m`` with the controller's timing (see the module)."""
    points, target = program.pen_path(step_m)
    _, blend, speed, accel, move_of_target = program.waypoints()
    if len(target) < 2:
        return TimedPath(points, np.zeros(len(points)), target, np.zeros(len(points), dtype=int))
    ds = np.linalg.norm(np.diff(points, axis=0), axis=1)
    seg_speed, seg_accel = speed[target[1:]], accel[target[1:]]
    cap = np.minimum(np.r_[seg_speed[:1], seg_speed], np.r_[seg_speed, seg_speed[-1:]])
    cap = np.minimum(cap, _curvature_caps(points, np.minimum(np.r_[seg_accel[:1], seg_accel], np.r_[seg_accel, seg_accel[-1:]])))
    cap[_stops(target, blend, len(points))] = 0.0
    vel = _profile(ds, cap, seg_accel)
    mean = (vel[:-1] + vel[1:]) / 2
    dt = np.where(ds > 0, ds / np.maximum(mean, 1e-9), 0.0)
    times = np.concatenate([[0.0], np.cumsum(dt)])
    return TimedPath(points, times, target, move_of_target[np.maximum(target, 0)])


def _stops(target: np.ndarray, blend: np.ndarray, n: int) -> np.ndarray:
    """Sample indices where the arm stops: the start, each unblended waypoint, the end."""
    last_of_target = np.flatnonzero(np.diff(target) != 0)  # the last sample moving to target[i] is its waypoint
    stops = last_of_target[blend[target[last_of_target]] == 0]
    return np.unique(np.r_[0, stops, n - 1])


def _curvature_caps(points: np.ndarray, accel: np.ndarray) -> np.ndarray:
    """``sqrt(a / curvature)`` at each sample (infinite on straight stretches)."""
    caps = np.full(len(points), np.inf)
    if len(points) < 3:
        return caps
    a, b, c = points[:-2], points[1:-1], points[2:]
    ab, bc, ca = (np.linalg.norm(x, axis=1) for x in (b - a, c - b, a - c))
    cross = np.linalg.norm(np.cross(b - a, c - b), axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        curvature = np.where(ab * bc * ca > 0, 2 * cross / (ab * bc * ca), 0.0)  # 1 / circumradius
        caps[1:-1] = np.where(curvature > 1e-6, np.sqrt(accel[1:-1] / curvature), np.inf)
    return caps


def _profile(ds: np.ndarray, cap: np.ndarray, accel: np.ndarray) -> np.ndarray:
    """Speed at each sample: the caps, then what accelerating forwards and braking backwards allow."""
    vel = cap.copy()
    for i in range(len(ds)):
        vel[i + 1] = min(vel[i + 1], np.sqrt(vel[i] ** 2 + 2 * accel[i] * ds[i]))
    for i in range(len(ds) - 1, -1, -1):
        vel[i] = min(vel[i], np.sqrt(vel[i + 1] ** 2 + 2 * accel[i] * ds[i]))
    return vel


def pen_down_samples(program: Program, path: TimedPath) -> np.ndarray:
    """Whether each sample is on the pen-down path (a drawing move at the pen's depth)."""
    kinds = np.array([program.moves[i].kind is MoveKind.DRAW for i in path.move])
    return kinds & (path.points[:, 2] < 0)


def pen_up_samples(program: Program, path: TimedPath, lift_m: float) -> np.ndarray:
    """Whether each sample is on the pen-up path: at least half the lift height above the paper."""
    return path.points[:, 2] >= lift_m / 2


def joint_move(start: np.ndarray, end: np.ndarray, speed: float, accel: float, period_s: float) -> np.ndarray:
    """Joint targets ``(k, 6)`` every ``period_s`` of a ``movej``: every joint on one trapezoid, led by the farthest."""
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    span = float(np.abs(end - start).max())
    if span == 0:
        return end[None, :].copy()
    total = float(trapezoid_seconds(span, speed, accel))
    t = np.arange(0.0, total + period_s, period_s)
    v = min(speed, np.sqrt(span * accel))  # the cruise speed (a triangle never reaches the cap)
    ramp = v / accel
    s = np.where(t < ramp, 0.5 * accel * t**2,
                 np.where(t < total - ramp, 0.5 * accel * ramp**2 + v * (t - ramp), span - 0.5 * accel * np.maximum(total - t, 0) ** 2))
    frac = np.clip(s / span, 0.0, 1.0)
    return start + frac[:, None] * (end - start)
