"""Motion-time model of a UR-style linear-move robot, and the planner's per-transition objective.

Every rest-to-rest move of length ``d`` with speed cap ``v`` and acceleration ``a`` follows a
trapezoidal profile: ``t = 2 sqrt(d / a)`` if ``d <= v² / a``, else ``d / v + v / a``. A blended
run of moves does not stop at its waypoints: its speed through a blend of radius ``r`` at a
corner turning by ``φ`` is capped by the centripetal limit ``sqrt(a ρ)`` of the blend arc
(``ρ = r / tan(φ / 2)``), and the profile between the caps is computed forward and backward.
One calibration factor scales every time (fit it to a measured run).
"""

from __future__ import annotations

from dataclasses import InitVar, dataclass

import numpy as np

from robocodraw.robot.curves import BLEND_FRACTION, segments, turn_cosines
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits
from robocodraw.validation import finite_float


@dataclass
class MotionModel:
    """Speeds, accelerations and blend settings of the arm (UR defaults v = 0.25 m/s, a = 1.2 m/s²).

    Attributes
    ----------
    draw_speed, draw_accel : float
        Pen-down moves along the strokes (m/s, m/s²).
    travel_speed, travel_accel : float
        Pen-up moves between strokes at lift height.
    z_speed, z_accel : float
        Pen lift and lower moves along the board normal.
    blend_radius_m : float
        Largest blend radius at a waypoint (each radius is also kept below half of both
        neighbouring segments, and with smooth motion below what the curve tolerance allows).
    calibration : float
        Factor applied to every estimated time.
    limits : SafetyLimits, init only
        The absolute limits the speeds, accelerations and blend radius must lie within (default: the UR5's).
    """

    draw_speed: float = 0.25
    draw_accel: float = 1.2
    travel_speed: float = 0.25
    travel_accel: float = 1.2
    z_speed: float = 0.25
    z_accel: float = 1.2
    blend_radius_m: float = 0.01
    calibration: float = 1.0
    limits: InitVar[SafetyLimits] = UR5_LIMITS

    def __post_init__(self, limits: SafetyLimits) -> None:
        for name in ("draw_speed", "travel_speed", "z_speed"):
            setattr(self, name, finite_float(getattr(self, name), f"[motion] {name}", 0.0, limits.max_tcp_speed, low_open=True))
        for name in ("draw_accel", "travel_accel", "z_accel"):
            setattr(self, name, finite_float(getattr(self, name), f"[motion] {name}", 0.0, limits.max_tcp_accel, low_open=True))
        self.blend_radius_m = finite_float(self.blend_radius_m, "[motion] blend_radius_m", 0.0, limits.max_blend_radius_m)
        self.calibration = finite_float(self.calibration, "[motion] calibration", 0.0, 100.0, low_open=True)


def trapezoid_seconds(distance, speed, accel) -> np.ndarray:
    """Time of rest-to-rest moves with a trapezoidal (or triangular) speed profile.

    Parameters
    ----------
    distance : array_like
        Move lengths (m); zero gives zero.
    speed, accel : float or array_like
        Speed cap (m/s) and acceleration (m/s²).

    Returns
    -------
    ndarray
        Seconds, the shape of the broadcast inputs.
    """
    d = np.abs(np.asarray(distance, dtype=float))
    v = np.asarray(speed, dtype=float)
    a = np.asarray(accel, dtype=float)
    return np.where(d <= v * v / a, 2.0 * np.sqrt(d / a), d / v + v / a)


def lift_blend_radius(gap_m, lift_m: float, depth_m: float, max_radius_m: float) -> np.ndarray:
    """Blend radius of the two top corners of a blended pen-up transition (lift, travel, lower).

    At most ``max_radius_m`` (0: the three moves stop at their ends), :data:`BLEND_FRACTION` of the
    travel ``gap_m`` and 0.8 of the lift plus depth, so that it stays below half of each vertical
    move (which is ``lift_m + depth_m`` plus the radius: the travel runs that much higher, and the
    blended corners never come lower than ``lift_m`` away from the stroke ends).
    """
    gap = np.asarray(gap_m, dtype=float)
    return np.minimum(np.minimum(max_radius_m, BLEND_FRACTION * gap), 0.8 * (lift_m + depth_m))


def transition_seconds(
    from_xy_px: np.ndarray,
    to_xy_px: np.ndarray,
    lifted: np.ndarray | None,
    model: MotionModel,
    px_to_m: float,
    lift_m: float = 0.015,
    depth_m: float = 0.002,
    lift_threshold_m: float = 0.003,
    lift_blend_m: float = 0.0,
) -> np.ndarray:
    """Seconds from the end of one stroke (pen at rest on the paper) to the start of the next.

    A lifted transition is a lift by ``lift_m + depth_m``, a pen-up travel and a lower; with
    ``lift_blend_m = 0`` each is rest to rest, otherwise the two top corners are blended
    (:func:`lift_blend_radius`) and the travel runs that radius higher, as the program builder
    makes them. A pen-down join is one drawing move (an upper bound: the program blends it).
    Stroke drawing times do not depend on the order, so the sum of these is the part of the
    drawing time that a planner can change.

    Parameters
    ----------
    from_xy_px, to_xy_px : ndarray (n, 2)
        End of the previous stroke and start of the next, image pixels.
    lifted : bool ndarray (n,) or None
        Whether each transition lifts the pen; ``None``: lifted when the gap exceeds
        ``lift_threshold_m`` on the board (as the program builder decides).
    model : MotionModel
        Speeds, accelerations and calibration.
    px_to_m : float
        Metres per pixel on the board (0.25 m / 256 px by default).
    lift_m, depth_m, lift_threshold_m : float
        Pen settings (see :class:`robocodraw.robot.board.PenSettings`).
    lift_blend_m : float
        Largest blend radius of the lifted transitions (0: three stops).

    Returns
    -------
    ndarray (n,)
        Seconds per transition.
    """
    a = np.asarray(from_xy_px, dtype=float).reshape(-1, 2)
    b = np.asarray(to_xy_px, dtype=float).reshape(-1, 2)
    gap = np.linalg.norm(b - a, axis=1) * px_to_m
    up = gap > lift_threshold_m if lifted is None else np.asarray(lifted, dtype=bool).reshape(-1)
    radius = lift_blend_radius(gap, lift_m, depth_m, lift_blend_m)
    vertical = lift_m + depth_m + radius
    # both top corners pass at the same speed: what the corner allows and accelerating up the lift does
    corner = np.minimum(min(model.z_speed, model.travel_speed), np.sqrt(min(model.z_accel, model.travel_accel) * radius))
    top = np.minimum(corner, np.sqrt(2 * model.z_accel * vertical))
    lifted_t = (2 * segment_seconds_between(vertical, 0.0, top, model.z_speed, model.z_accel)
                + segment_seconds_between(gap, top, top, model.travel_speed, model.travel_accel))
    joined_t = trapezoid_seconds(gap, model.draw_speed, model.draw_accel)
    return model.calibration * np.where(up, lifted_t, joined_t)


def corner_speed_caps(points: np.ndarray, blend: np.ndarray, accel: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """Largest speed at each waypoint of a polyline run.

    Parameters
    ----------
    points : ndarray (n + 1, 3)
        Start point followed by the ``n`` targets.
    blend : ndarray (n,)
        Blend radius at each target (0: the arm stops there).
    accel, speed : ndarray (n,)
        Acceleration and speed cap of the move to each target.

    Returns
    -------
    ndarray (n + 1,)
        Speed cap at the start (0) and at each target (0 where the blend is 0 and at the end).
    """
    n = len(blend)
    caps = np.zeros(n + 1)
    if n < 2:
        return caps
    length, unit = segments(points)
    phi = np.arccos(turn_cosines(unit))
    tan_half = np.tan(phi / 2.0)
    with np.errstate(divide="ignore"):
        radius = np.where(tan_half > 1e-9, blend[:-1] / np.maximum(tan_half, 1e-12), np.inf)
    lateral = np.minimum(accel[:-1], accel[1:])
    interior = np.minimum(np.minimum(speed[:-1], speed[1:]), np.sqrt(lateral * radius))
    interior = np.where((blend[:-1] > 0) & (length[:-1] > 0) & (length[1:] > 0), interior, 0.0)
    caps[1:n] = interior
    return caps


def run_segment_seconds(points: np.ndarray, blend: np.ndarray, speed: np.ndarray, accel: np.ndarray) -> np.ndarray:
    """Seconds of each segment of a run of linear moves, with blends where ``blend > 0``.

    Parameters
    ----------
    points : ndarray (n + 1, 3)
        Start point then the ``n`` targets (metres).
    blend, speed, accel : ndarray (n,)
        Blend radius, speed cap and acceleration of the move to each target.

    Returns
    -------
    ndarray (n,)
        Seconds per segment (uncalibrated); a run without blends gives the trapezoid times.
    """
    points = np.asarray(points, dtype=float)
    blend, speed, accel = (np.asarray(x, dtype=float).reshape(-1) for x in (blend, speed, accel))
    if len(blend) == 0:
        return np.zeros(0)
    length = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return profile_seconds(length, corner_speed_caps(points, blend, accel, speed), speed, accel)


def segment_seconds_between(length, v0, v1, speed, accel) -> np.ndarray:
    """Seconds of straight moves that start at speed ``v0`` and end at ``v1`` (reachable over ``length``).

    Each is a trapezoid (or triangle) capped at ``speed``, with acceleration ``accel``; every
    argument broadcasts.
    """
    length, v0, v1, speed, accel = (np.asarray(x, dtype=float) for x in (length, v0, v1, speed, accel))
    peak = np.minimum(speed, np.sqrt((2 * accel * length + v0**2 + v1**2) / 2))
    peak = np.maximum(peak, np.maximum(v0, v1))
    cruise = np.maximum(length - (2 * peak**2 - v0**2 - v1**2) / (2 * accel), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (peak - v0) / accel + (peak - v1) / accel + np.where(peak > 0, cruise / np.maximum(peak, 1e-12), 0.0)
    return np.where(length > 0, t, 0.0)


def profile_seconds(length: np.ndarray, caps: np.ndarray, speed: np.ndarray, accel: np.ndarray) -> np.ndarray:
    """Seconds of each segment of a run whose speed at each waypoint is at most ``caps``.

    The speed profile is computed forwards (what accelerating allows) and backwards (what braking
    to the next waypoint allows); each segment is then a trapezoid (or triangle) between its end speeds.

    Parameters
    ----------
    length : ndarray (n,)
        Segment lengths.
    caps : ndarray (n + 1,)
        Speed cap at the start, at each waypoint and at the end (0: stop there).
    speed, accel : ndarray (n,)
        Speed cap and acceleration of each segment.

    Returns
    -------
    ndarray (n,)
        Seconds per segment.
    """
    length, caps, speed, accel = (np.asarray(x, dtype=float).reshape(-1) for x in (length, caps, speed, accel))
    n = len(length)
    vel = caps.copy()
    for i in range(n):  # forward: what accelerating from the previous waypoint allows
        vel[i + 1] = min(vel[i + 1], np.sqrt(vel[i] ** 2 + 2 * accel[i] * length[i]))
    for i in range(n - 1, -1, -1):  # backward: what braking to the next waypoint allows
        vel[i] = min(vel[i], np.sqrt(vel[i + 1] ** 2 + 2 * accel[i] * length[i]))
    return segment_seconds_between(length, vel[:-1], vel[1:], speed, accel)
