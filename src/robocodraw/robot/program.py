"""Robot programs: linear moves on the board built from a plan, their safety check and time estimate."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.robot.board import Board, BoardConfig, image_to_board, layout_transform
from robocodraw.robot.curves import BLEND_FRACTION, corner_blends, sample_path, simplify
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits, check_reach
from robocodraw.robot.motion import MotionModel, lift_blend_radius, run_segment_seconds
from robocodraw.robot.plan import PlanStrokes


class MoveKind(str, Enum):
    """What a move does; the pen is up during APPROACH and END (the program starts above home)."""

    APPROACH = "approach"  # pen-up travel to above a stroke's first point
    LOWER = "lower"  # pen down onto the stroke's first point
    DRAW = "draw"  # blended pen-down moves through the stroke's waypoints
    LIFT = "lift"  # pen up after a stroke
    END = "end"  # back above home


@dataclass
class Move:
    """Linear moves of one kind to ``targets`` (board ``(u, v, z)`` metres), for one stroke.

    ``stroke`` is the position in the plan's drawing order (-1 for START and END); ``blend``
    holds the blend radius at each target (0: the arm stops there).
    """

    kind: MoveKind
    stroke: int
    targets: np.ndarray
    speed: float
    accel: float
    blend: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        self.targets = np.asarray(self.targets, dtype=float).reshape(-1, 3)
        if len(self.blend) != len(self.targets):
            self.blend = np.zeros(len(self.targets))


@dataclass
class Program:
    """A complete robot program for strokes ``first_stroke ..`` of a plan.

    Attributes
    ----------
    board : Board
        The board the program is expressed on (``Board.poses`` gives UR poses).
    start : ndarray (3,)
        Start point, ``pen.safe_height_m`` above home.
    moves : list of Move
    first_stroke, n_strokes : int
        Drawn-order index of the first stroke drawn here, and the plan's stroke count.
    source_index : list of int
        Input-stroke index of each of the plan's drawn strokes (for messages).
    px_to_m : float
        Metres per image pixel.
    limits : SafetyLimits
        The absolute limits the program was built under; :func:`check_program` checks against them.
    """

    board: Board
    start: np.ndarray
    moves: list[Move]
    first_stroke: int
    n_strokes: int
    source_index: list[int]
    px_to_m: float
    limits: SafetyLimits = UR5_LIMITS

    def waypoints(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """All targets in order: ``points (N + 1, 3)`` (with the start first), ``blend``,
        ``speed``, ``accel`` and ``move_index`` (each ``(N,)``)."""
        points = [np.asarray(self.start, dtype=float).reshape(1, 3)] + [m.targets for m in self.moves]
        blend = np.concatenate([np.zeros(0)] + [m.blend for m in self.moves])
        speed = np.concatenate([np.zeros(0)] + [np.full(len(m.targets), m.speed) for m in self.moves])
        accel = np.concatenate([np.zeros(0)] + [np.full(len(m.targets), m.accel) for m in self.moves])
        index = np.concatenate([np.zeros(0, dtype=int)] + [np.full(len(m.targets), i) for i, m in enumerate(self.moves)])
        return np.vstack(points), blend, speed, accel, index

    @property
    def strokes(self) -> list[int]:
        """Drawn-order indices of the strokes this program draws."""
        return sorted({m.stroke for m in self.moves if m.kind is MoveKind.DRAW})

    @property
    def n_lifts(self) -> int:
        """Number of pen lifts (pen-up transitions)."""
        return sum(m.kind is MoveKind.LIFT for m in self.moves)

    def stroke_ends(self) -> dict[int, int]:
        """For each stroke drawn, the index (into the targets of :meth:`waypoints`) after which it is done.

        That is its lift, or its last waypoint when the next stroke joins it pen-down; a
        stroke without targets of its own is done with the target before it.
        """
        ends: dict[int, int] = {}
        j = 0
        for move in self.moves:
            j += len(move.targets)
            if move.stroke >= 0:
                ends[move.stroke] = max(j - 1, ends.get(move.stroke, -1))
        return ends

    def pen_path(self, step_m: float = 0.001) -> tuple[np.ndarray, np.ndarray]:
        """The path the pen tip takes, blends included (:func:`robocodraw.robot.curves.sample_path`).

        Returns
        -------
        (points (k, 3), target (k,))
            Board ``(u, v, z)`` samples at most ``step_m`` apart, the start first, and the index
            (into the targets of :meth:`waypoints`) of the target being moved to at each.
        """
        points, blend, _, _, _ = self.waypoints()
        return sample_path(points, blend, step_m)

    def stroke_name(self, stroke: int) -> str:
        """How messages name a stroke: drawn position and input index."""
        return f"stroke {stroke} (input stroke {self.source_index[stroke]})"


@dataclass
class TimeEstimate:
    """Estimated execution time and its breakdown (seconds) plus path lengths (metres)."""

    total_s: float
    drawing_s: float
    travel_s: float
    lifts_s: float
    n_strokes: int
    n_lifts: int
    n_waypoints: int
    drawing_m: float
    travel_m: float

    def breakdown(self) -> dict[str, float]:
        """Seconds in total and by kind, rounded to 0.01 s (as ``summary.json`` keeps them)."""
        return {"total": round(self.total_s, 2), "drawing": round(self.drawing_s, 2), "travel": round(self.travel_s, 2),
                "lifts": round(self.lifts_s, 2)}

    def summary(self) -> str:
        """One line for the command line."""
        return (
            f"{self.total_s:.1f} s (drawing {self.drawing_s:.1f} s, travel {self.travel_s:.1f} s, "
            f"lifts {self.lifts_s:.1f} s) for {self.n_strokes} strokes, {self.n_lifts} pen lifts, "
            f"{self.n_waypoints} waypoints, {self.drawing_m:.2f} m drawn, {self.travel_m:.2f} m pen-up travel"
        )


#: The pen lift and blend cap of the stop-and-go motion of earlier versions (:func:`stop_and_go_config`).
STOP_AND_GO_LIFT_M = 0.015
STOP_AND_GO_BLEND_M = 0.001


def stop_and_go_config(config: BoardConfig) -> BoardConfig:
    """``config`` with the motion of earlier versions, for before-and-after comparisons.

    Waypoints every ``pen.min_spacing_m`` with blends of at most 1 mm, and three stops per pen lift
    of 15 mm (or the board's own lift, when higher); board, layout, speeds and accelerations are kept.
    """
    pen = replace(config.pen, smooth=False, lift_m=max(config.pen.lift_m, min(STOP_AND_GO_LIFT_M, config.pen.safe_height_m)))
    motion = replace(config.motion, blend_radius_m=min(config.motion.blend_radius_m, STOP_AND_GO_BLEND_M))
    return replace(config, pen=pen, motion=motion)


def thin_polyline(points: np.ndarray, spacing: float) -> np.ndarray:
    """Drop waypoints closer than ``spacing`` to the last kept one (ends always kept).

    Returns the kept points, without repeated consecutive points; a stroke shorter than the
    spacing keeps its two ends, a single point stays one point.
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) <= 1:
        return pts.copy()
    keep = [0]
    for i in range(1, len(pts) - 1):
        if np.hypot(*(pts[i, :2] - pts[keep[-1], :2])) >= spacing:
            keep.append(i)
    if len(keep) > 1 and np.hypot(*(pts[-1, :2] - pts[keep[-1], :2])) < spacing:
        keep[-1] = len(pts) - 1
    else:
        keep.append(len(pts) - 1)
    out = pts[keep]
    step = np.linalg.norm(np.diff(out, axis=0), axis=1)
    return out[np.concatenate([[True], step > 1e-12])]


def build_program(plan: PlanStrokes, config: BoardConfig, first_stroke: int = 0, limits: SafetyLimits = UR5_LIMITS) -> Program:
    """Build the robot program that draws ``plan.strokes[first_stroke:]`` on the board.

    Per stroke: pen-up approach above its first point, lower, blended moves through its
    waypoints, lift; a stroke that starts within ``pen.lift_threshold_m`` of the previous one's
    end is joined pen-down instead. The program starts and ends above home. With smooth motion
    (``pen.smooth``, the default) the waypoints are the fewest within ``pen.curve_tolerance_m``
    of the stroke, with blends as large as that tolerance allows, and each lift, travel and
    lower is one blended motion; otherwise the waypoints are thinned to ``pen.min_spacing_m``
    and every lift stops three times. ``limits`` (default the UR5's) is recorded in the program
    for :func:`check_program`.

    Raises
    ------
    RobocodrawError
        If the drawing with its margins does not fit the board.
    """
    board, layout, pen, motion = config.board, config.layout, config.pen, config.motion
    _check_layout(plan, board, config)
    px_to_m, _, _ = layout_transform(plan.width, plan.height, board, layout)
    home = image_to_board(np.asarray(plan.home), plan.width, plan.height, board, layout)[0]
    start = np.array([home[0], home[1], pen.safe_height_m])
    moves: list[Move] = []
    down = -pen.depth_m
    current: np.ndarray | None = None  # pen-down position, None when the pen is up
    for k in range(first_stroke, len(plan.strokes)):
        uv = board_waypoints(plan.strokes[k], plan.width, plan.height, config)
        gap = np.inf if current is None else float(np.hypot(*(uv[0] - current)))
        if gap <= pen.lift_threshold_m:
            targets = uv if gap > 1e-12 else uv[1:]
        else:
            up = pen.lift_m
            if current is not None:
                up += float(lift_blend_radius(gap, pen.lift_m, pen.depth_m, motion.blend_radius_m)) if pen.smooth else 0.0
                moves.append(_move(MoveKind.LIFT, k - 1, current, up, motion.z_speed, motion.z_accel))
            moves.append(_move(MoveKind.APPROACH, k, uv[:1], up, motion.travel_speed, motion.travel_accel))
            moves.append(_move(MoveKind.LOWER, k, uv[:1], down, motion.z_speed, motion.z_accel))
            targets = uv[1:]
        moves.append(_move(MoveKind.DRAW, k, targets, down, motion.draw_speed, motion.draw_accel))
        current = uv[-1]
    if current is not None:
        moves.append(_move(MoveKind.LIFT, len(plan.strokes) - 1, current, pen.lift_m, motion.z_speed, motion.z_accel))
    moves.append(_move(MoveKind.END, -1, home, pen.safe_height_m, motion.travel_speed, motion.travel_accel))
    program = Program(board, start, moves, first_stroke, len(plan.strokes), list(plan.source_index), px_to_m, limits)
    _set_blends(program, config)
    return program


def board_waypoints(stroke_px: np.ndarray, width: float, height: float, config: BoardConfig) -> np.ndarray:
    """A stroke's pen-down waypoints on the board, ``(n, 2)`` metres, as :func:`build_program` draws it
    (the fewest within the curve tolerance with smooth motion, else thinned to ``pen.min_spacing_m``)."""
    pen = config.pen
    uv = image_to_board(stroke_px, width, height, config.board, config.layout)
    return simplify(uv, pen.curve_tolerance_m / 2) if pen.smooth else thin_polyline(uv, pen.min_spacing_m)


def corner_radii(points: np.ndarray, config: BoardConfig) -> np.ndarray:
    """The largest blend radius at each waypoint of a run of moves ``(n, 3)``, before the choice of which to blend."""
    pen, motion = config.pen, config.motion
    if pen.smooth:
        return corner_blends(points, pen.curve_tolerance_m / 2, motion.blend_radius_m)
    length = np.linalg.norm(np.diff(points, axis=0), axis=1)
    radius = np.zeros(len(points))
    if len(points) > 2:
        radius[1:-1] = np.minimum(motion.blend_radius_m, BLEND_FRACTION * np.minimum(length[:-1], length[1:]))
    return radius


def _move(kind: MoveKind, stroke: int, uv: np.ndarray, z: float, speed: float, accel: float) -> Move:
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    return Move(kind, stroke, np.column_stack([uv, np.full(len(uv), z)]), speed, accel)


def _set_blends(program: Program, config: BoardConfig) -> None:
    """Blend pen-down waypoints that are followed by more pen-down waypoints; with smooth motion,
    also the top corners of each lift, travel and lower."""
    pen, motion = config.pen, config.motion
    points, _, _, _, index = program.waypoints()
    n = len(index)
    if n == 0:
        return
    kinds = [program.moves[i].kind for i in index]
    is_draw = np.array([kind is MoveKind.DRAW for kind in kinds])
    blended = np.zeros(n, dtype=bool)
    blended[:-1] = is_draw[:-1] & is_draw[1:]
    radius = corner_radii(points, config)[1:]
    if pen.smooth:
        for j in range(n - 2):  # lift, approach, lower: the two top corners
            if kinds[j] is MoveKind.LIFT and kinds[j + 1] is MoveKind.APPROACH and kinds[j + 2] is MoveKind.LOWER:
                gap = float(np.hypot(*(points[j + 2, :2] - points[j + 1, :2])))
                radius[j] = radius[j + 1] = float(lift_blend_radius(gap, pen.lift_m, pen.depth_m, motion.blend_radius_m))
                blended[j] = blended[j + 1] = radius[j] > 0
    radius = np.where(blended, radius, 0.0)
    offset = 0
    for move in program.moves:
        move.blend = radius[offset : offset + len(move.targets)].copy()
        offset += len(move.targets)


def _check_layout(plan: PlanStrokes, board: Board, config: BoardConfig) -> None:
    layout = config.layout
    corners = np.array([[0, 0], [plan.width, 0], [plan.width, plan.height], [0, plan.height]], dtype=float)
    uv = image_to_board(corners, plan.width, plan.height, board, layout)
    m = layout.margin_m
    low, high = uv.min(axis=0), uv.max(axis=0)
    if (low < m - 1e-9).any() or high[0] > board.width_m - m + 1e-9 or high[1] > board.height_m - m + 1e-9:
        raise RobocodrawError(
            f"a {layout.size_m:.3f} m drawing (rotated {layout.rotation_deg:g}°) with {m:.3f} m margins does not fit "
            f"the {board.width_m:.3f} × {board.height_m:.3f} m board; lower layout size_m or margin_m in the board file"
        )


def check_program(program: Program, board: Board | None = None, limits: SafetyLimits | None = None) -> None:
    """Refuse a program with any pose off the board rectangle or z limits, or an unsafe move.

    Every target (the start pose included) must be finite, inside the board rectangle and its
    z limits, inside the absolute limits ``limits`` (default: the program's own, the UR5's unless
    it was built with raised ones; pen depth, lift height, the arm's reach from its base) and every
    move within the board's and the absolute speed and acceleration caps. Backends and the
    URScript writer call this before anything moves.

    Raises
    ------
    RobocodrawError
        Naming the offending stroke (drawn position and input index) and the point.
    """
    board = board or program.board
    limits = limits or program.limits
    tol = 1e-9
    z_low, z_high = max(board.z_min_m, -limits.max_pen_depth_m), min(board.z_max_m, limits.max_lift_m)
    speed_cap, accel_cap = min(board.max_speed, limits.max_tcp_speed), min(board.max_accel, limits.max_tcp_accel)
    for target, move in [(np.asarray(program.start, dtype=float).reshape(1, 3), None)] + [(m.targets, m) for m in program.moves]:
        if not len(target):
            continue
        what = "the start pose" if move is None or move.stroke < 0 else program.stroke_name(move.stroke)
        if not np.isfinite(target).all():
            raise RobocodrawError(f"refused: {what} has a NaN or infinite coordinate; check the board file and the plan")
        u, v, z = target.T
        off = (u < -tol) | (u > board.width_m + tol) | (v < -tol) | (v > board.height_m + tol)
        if off.any():
            i = int(np.argmax(off))
            raise RobocodrawError(
                f"refused: {what} leaves the board at ({u[i]:.4f}, {v[i]:.4f}) m, outside the "
                f"{board.width_m:.3f} × {board.height_m:.3f} m rectangle; fix the plan or the layout"
            )
        bad_z = (z < z_low - tol) | (z > z_high + tol)
        if bad_z.any():
            i = int(np.argmax(bad_z))
            raise RobocodrawError(
                f"refused: {what} goes to z = {z[i] * 1000:.1f} mm, outside the board's z limits "
                f"[{z_low * 1000:.1f}, {z_high * 1000:.1f}] mm; check pen depth_m and lift_m"
            )
        check_reach(board.to_base(target), what, limits)
        if move is None:
            continue
        if not (np.isfinite([move.speed, move.accel]).all() and move.speed > 0 and move.accel > 0):
            raise RobocodrawError(f"refused: {move.kind.value} moves of {what} have speed {move.speed!r} m/s, acceleration {move.accel!r} m/s²")
        if move.speed > speed_cap + tol or move.accel > accel_cap + tol:
            raise RobocodrawError(
                f"refused: {move.kind.value} moves of {what} at {move.speed:g} m/s, {move.accel:g} m/s² exceed the board's "
                f"caps {speed_cap:g} m/s, {accel_cap:g} m/s²; lower the [motion] settings"
            )
    points, blend, _, _, index = program.waypoints()
    if not np.isfinite(blend).all() or (blend > limits.max_blend_radius_m).any():
        raise RobocodrawError(f"refused: a blend radius is not a finite number up to {limits.max_blend_radius_m:g} m")
    length = np.linalg.norm(np.diff(points, axis=0), axis=1)
    if len(blend) > 1:
        limit = np.minimum(length[:-1], length[1:]) / 2
        over = (blend[:-1] > 0) & (blend[:-1] >= limit)
        if over.any() or blend[-1] != 0 or (blend < 0).any():
            i = int(np.argmax(over)) if over.any() else len(blend) - 1
            where = program.stroke_name(program.moves[index[i]].stroke)
            raise RobocodrawError(f"refused: blend radius at a waypoint of {where} overlaps its neighbours")


def segment_seconds(program: Program, motion: MotionModel) -> np.ndarray:
    """Calibrated seconds of the move to each target of :meth:`Program.waypoints`."""
    points, blend, speed, accel, _ = program.waypoints()
    return motion.calibration * run_segment_seconds(points, blend, speed, accel)


def stroke_end_seconds(program: Program, motion: MotionModel) -> dict[int, float]:
    """Modelled seconds from the program's start to the end of each stroke it draws (drawn-order index -> s)."""
    elapsed = np.cumsum(segment_seconds(program, motion))
    return {stroke: float(elapsed[j]) for stroke, j in program.stroke_ends().items()}


def estimate_time(program: Program, motion: MotionModel) -> TimeEstimate:
    """Estimate the program's execution time with the motion model.

    Drawing is pen-down moves (joins included), travel is pen-up moves (approaches and
    the return home), lifts are pen lift and lower moves.
    """
    points, _, _, _, index = program.waypoints()
    seconds = segment_seconds(program, motion)
    length = np.linalg.norm(np.diff(points, axis=0), axis=1)
    kinds = np.array([program.moves[i].kind.value for i in index], dtype=object)
    draw = kinds == MoveKind.DRAW.value
    z_moves = (kinds == MoveKind.LIFT.value) | (kinds == MoveKind.LOWER.value)
    travel = ~draw & ~z_moves
    return TimeEstimate(
        total_s=float(seconds.sum()),
        drawing_s=float(seconds[draw].sum()),
        travel_s=float(seconds[travel].sum()),
        lifts_s=float(seconds[z_moves].sum()),
        n_strokes=len(program.strokes),
        n_lifts=program.n_lifts,
        n_waypoints=int(draw.sum() + (kinds == MoveKind.LOWER.value).sum()),
        drawing_m=float(length[draw].sum()),
        travel_m=float(length[travel].sum()),
    )
