"""The drawing board: its frame in the robot base, its rectangle, pen settings, and the TOML board file.

Board coordinates are ``(u, v, z)`` in metres: ``u`` along the board's +x edge, ``v`` along its
+y edge, ``z`` along the board normal (``x × y``), positive away from the surface towards the
pen. The pen touches the paper at ``z = 0``; it presses to ``z = -depth`` and travels at
``z = +lift``. The tool z axis points into the board (perpendicular to it).
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import InitVar, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.files import write_atomic
from robocodraw.robot.limits import MIN_NORMAL_UP, UR5_LIMITS, SafetyLimits
from robocodraw.robot.motion import MotionModel
from robocodraw.validation import finite_float, finite_vector


@dataclass
class Board:
    """The drawing plane and its safety limits.

    Attributes
    ----------
    origin : tuple of 3 floats
        Board corner (``u = v = 0``) in the robot base frame, metres.
    x_axis, y_axis : tuple of 3 floats
        Unit vectors of the board's +x and +y edges in the base frame (orthonormal).
    width_m, height_m : float
        Size of the usable rectangle ``0 <= u <= width_m``, ``0 <= v <= height_m``.
    z_min_m, z_max_m : float
        Allowed range of ``z`` (negative: pressing into the board).
    max_speed, max_accel : float
        Caps on every move's tool speed (m/s) and acceleration (m/s²).
    flatness_m : float
        How far the paper surface departs from the board plane (``calibrate`` measures it from a
        fourth taught corner; 0: not measured). The pen's lift height must exceed it.

    Every value must lie within the absolute limits ``limits`` (init only, default
    :data:`~robocodraw.robot.limits.UR5_LIMITS`), and the normal ``x × y`` must not point down
    (the tool comes from above: a mirrored point order
    would send every lift into the table).
    """

    origin: tuple[float, float, float] = (-0.15, -0.60, 0.0)
    x_axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    y_axis: tuple[float, float, float] = (0.0, 1.0, 0.0)
    width_m: float = 0.30
    height_m: float = 0.30
    z_min_m: float = -0.005
    z_max_m: float = 0.08
    max_speed: float = 0.5
    max_accel: float = 2.0
    flatness_m: float = 0.0
    limits: InitVar[SafetyLimits] = UR5_LIMITS

    def __post_init__(self, limits: SafetyLimits) -> None:
        self.origin = finite_vector(self.origin, "[board] origin", 3, 2 * limits.max_reach_m)  # type: ignore[assignment]
        self.x_axis = finite_vector(self.x_axis, "[board] x_axis", 3, 1.0 + 1e-6)  # type: ignore[assignment]
        self.y_axis = finite_vector(self.y_axis, "[board] y_axis", 3, 1.0 + 1e-6)  # type: ignore[assignment]
        x, y = np.array(self.x_axis), np.array(self.y_axis)
        if abs(np.linalg.norm(x) - 1) > 1e-6 or abs(np.linalg.norm(y) - 1) > 1e-6 or abs(x @ y) > 1e-6:
            raise RobocodrawError("board x_axis and y_axis must be orthogonal unit vectors")
        if np.cross(x, y)[2] < MIN_NORMAL_UP:
            raise RobocodrawError(
                "board normal (x_axis × y_axis) points down, into the table: the y axis is mirrored "
                "(teach the origin, then the +x point, then the +y point counter-clockwise seen from above)"
            )
        side = (limits.min_board_side_m, limits.max_board_side_m)
        self.width_m = finite_float(self.width_m, "[board] width_m", *side)
        self.height_m = finite_float(self.height_m, "[board] height_m", *side)
        self.z_min_m = finite_float(self.z_min_m, "[board] z_min_m", -limits.max_pen_depth_m, 0.0)
        self.z_max_m = finite_float(self.z_max_m, "[board] z_max_m", 0.0, limits.max_lift_m, low_open=True)
        self.max_speed = finite_float(self.max_speed, "[board] max_speed", 0.0, limits.max_tcp_speed, low_open=True)
        self.max_accel = finite_float(self.max_accel, "[board] max_accel", 0.0, limits.max_tcp_accel, low_open=True)
        self.flatness_m = finite_float(self.flatness_m, "[board] flatness_m", 0.0, limits.max_lift_m)

    @property
    def rotation(self) -> np.ndarray:
        """3×3 matrix whose columns are the board x, y and normal axes in the base frame."""
        x, y = np.asarray(self.x_axis), np.asarray(self.y_axis)
        return np.column_stack([x, y, np.cross(x, y)])

    def to_base(self, uvz: np.ndarray) -> np.ndarray:
        """Board ``(n, 3)`` points to base-frame positions ``(n, 3)``."""
        return np.asarray(self.origin) + np.asarray(uvz, dtype=float) @ self.rotation.T

    def from_base(self, xyz: np.ndarray) -> np.ndarray:
        """Base-frame positions ``(n, 3)`` to board ``(u, v, z)`` points."""
        return (np.asarray(xyz, dtype=float) - np.asarray(self.origin)) @ self.rotation

    def tool_rotvec(self) -> np.ndarray:
        """Rotation vector (UR axis-angle) of a tool whose z axis points into the board."""
        from robocodraw.robot.rotation import rotvec_from_matrix

        x, y, n = self.rotation.T
        return rotvec_from_matrix(np.column_stack([x, -y, -n]))

    def poses(self, uvz: np.ndarray) -> np.ndarray:
        """UR poses ``(n, 6)`` ``[x, y, z, rx, ry, rz]`` for board points, tool perpendicular to the board."""
        xyz = self.to_base(np.asarray(uvz, dtype=float).reshape(-1, 3))
        return np.hstack([xyz, np.tile(self.tool_rotvec(), (len(xyz), 1))])


@dataclass
class Layout:
    """Where the drawing goes on the board.

    Attributes
    ----------
    size_m : float
        Length of the drawing's longer side on the board (0.25 m, as the paper).
    margin_m : float
        Smallest allowed distance of the drawing box from the board edge.
    rotation_deg : float
        Rotation of the drawing about its centre, counter-clockwise on the board.
    center_m : tuple of 2 floats or None
        Board point for the drawing's centre; ``None`` centres it on the board.
    """

    size_m: float = 0.25
    margin_m: float = 0.02
    rotation_deg: float = 0.0
    center_m: tuple[float, float] | None = None
    limits: InitVar[SafetyLimits] = UR5_LIMITS

    def __post_init__(self, limits: SafetyLimits) -> None:
        self.size_m = finite_float(self.size_m, "[layout] size_m", 0.0, limits.max_board_side_m, low_open=True)
        self.margin_m = finite_float(self.margin_m, "[layout] margin_m", 0.0, limits.max_board_side_m)
        self.rotation_deg = finite_float(self.rotation_deg, "[layout] rotation_deg", -360.0, 360.0)
        if self.center_m is not None:
            self.center_m = finite_vector(self.center_m, "[layout] center_m", 2, limits.max_board_side_m)  # type: ignore[assignment]


@dataclass
class PenSettings:
    """Pen heights and stroke handling.

    Attributes
    ----------
    depth_m : float
        Pen-down depth below the paper surface (preload into the spring holder).
    lift_m : float
        Pen-up height above the paper: the pen is never lower than this over the paper between
        strokes (a few millimetres plus the board's flatness).
    lift_threshold_m : float
        Gaps up to this length between strokes are drawn without lifting the pen.
    min_spacing_m : float
        Waypoints of a stroke are thinned to at least this spacing.
    safe_height_m : float
        Height of the program's start and end pose above home (the joint move to the start
        pose happens there, well clear of the paper).
    smooth : bool
        Smooth motion: each stroke is sent as few waypoints with blends as large as
        ``curve_tolerance_m`` allows, and lift, travel and lower are one blended motion (the
        travel runs higher by the blend radius). False: waypoints every ``min_spacing_m`` and
        three stops per lift (the motion of earlier versions).
    curve_tolerance_m : float
        With smooth motion, how far the drawn line may depart from the planned stroke.

    Depth and heights are bounded by ``limits`` (init only, default the UR5's).
    """

    depth_m: float = 0.002
    lift_m: float = 0.005
    lift_threshold_m: float = 0.003
    min_spacing_m: float = 0.002
    safe_height_m: float = 0.05
    smooth: bool = True
    curve_tolerance_m: float = 0.0003
    limits: InitVar[SafetyLimits] = UR5_LIMITS

    def __post_init__(self, limits: SafetyLimits) -> None:
        self.depth_m = finite_float(self.depth_m, "[pen] depth_m", 0.0, limits.max_pen_depth_m)
        self.lift_m = finite_float(self.lift_m, "[pen] lift_m", 0.0, limits.max_lift_m, low_open=True)
        self.lift_threshold_m = finite_float(self.lift_threshold_m, "[pen] lift_threshold_m", 0.0, limits.max_board_side_m)
        self.min_spacing_m = finite_float(self.min_spacing_m, "[pen] min_spacing_m", 0.0, limits.max_board_side_m)
        self.safe_height_m = finite_float(self.safe_height_m, "[pen] safe_height_m", 0.0, limits.max_lift_m)
        if self.safe_height_m < self.lift_m:
            raise RobocodrawError("pen settings: safe_height_m must be at least lift_m")
        if not isinstance(self.smooth, bool):
            raise RobocodrawError(f"[pen] smooth must be true or false, got {self.smooth!r}")
        self.curve_tolerance_m = finite_float(self.curve_tolerance_m, "[pen] curve_tolerance_m", 0.0, 0.01, low_open=True)


@dataclass
class BoardConfig:
    """Everything a board file holds: the board, the drawing layout, the pen and the motion settings."""

    board: Board = field(default_factory=Board)
    layout: Layout = field(default_factory=Layout)
    pen: PenSettings = field(default_factory=PenSettings)
    motion: MotionModel = field(default_factory=MotionModel)

    def __post_init__(self) -> None:
        if self.pen.lift_m <= self.board.flatness_m:
            raise RobocodrawError(
                f"the pen's lift height {self.pen.lift_m * 1000:.1f} mm is not above the board's measured flatness "
                f"{self.board.flatness_m * 1000:.1f} mm: the pen would touch the paper between strokes; raise [pen] lift_m"
            )

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict, as in the TOML file (``center_m`` left out when ``None``)."""
        out = {name: asdict(getattr(self, name)) for name in ("board", "layout", "pen", "motion")}
        if out["layout"]["center_m"] is None:
            del out["layout"]["center_m"]
        for section in out.values():
            for key, value in section.items():
                if isinstance(value, tuple):
                    section[key] = list(value)
        return out

    @classmethod
    def from_dict(cls, data: Any, source: str = "board file", limits: SafetyLimits = UR5_LIMITS) -> BoardConfig:
        """Build from the nested dict form, every value within ``limits``; unknown sections or keys are refused."""
        if not isinstance(data, dict):
            raise RobocodrawError(f"{source}: expected tables [board], [layout], [pen], [motion]")
        kinds = {"board": Board, "layout": Layout, "pen": PenSettings, "motion": MotionModel}
        unknown = set(data) - set(kinds)
        if unknown:
            raise RobocodrawError(f"{source}: unknown table [{sorted(unknown)[0]}] (known: board, layout, pen, motion)")
        parts = {}
        for name, kind in kinds.items():
            section = data.get(name, {})
            if not isinstance(section, dict):
                raise RobocodrawError(f"{source}: [{name}] must be a table")
            allowed = {f.name for f in fields(kind)}
            bad = set(section) - allowed
            if bad:
                raise RobocodrawError(f"{source}: unknown key '{sorted(bad)[0]}' in [{name}] (known: {', '.join(sorted(allowed))})")
            try:
                parts[name] = kind(**section, limits=limits)
            except (TypeError, ValueError) as exc:
                raise RobocodrawError(f"{source}: bad value in [{name}]: {exc}") from None
            except RobocodrawError as exc:
                raise RobocodrawError(f"{source}: {exc}") from None
        return cls(**parts)


def default_board() -> BoardConfig:
    """The default board: 0.30 m square in front of the robot base, drawing 0.25 m across.

    The board lies in the base's xy plane (``z = 0``), spanning x from -0.15 to 0.15 m and y
    from -0.60 to -0.30 m, its +x edge along base +x; the tool points straight down.
    """
    return BoardConfig()


def frame_from_points(origin: Any, x_point: Any, y_point: Any, min_distance_m: float = 0.05,
                      limits: SafetyLimits = UR5_LIMITS) -> Board:
    """A board from three taught points: its origin corner, a point along +x, a point on the +y side.

    The board rectangle spans from the origin to the x point's distance along x and to the
    y point's distance from the x edge along y (teach three corners of the paper).

    Raises
    ------
    RobocodrawError
        If a point is not in metres (farther from the base than the arm reaches), the points are
        too close together or (nearly) collinear, the board is larger than the limits allow, or
        the point order is mirrored (the board normal would point down); ``limits`` (default the
        UR5's) gives the reach and the largest board.
    """
    p0, p1, p2 = (np.array(finite_vector(p, name, 3)) for p, name in ((origin, "origin"), (x_point, "x point"), (y_point, "y point")))
    for p, name in ((p0, "origin"), (p1, "x point"), (p2, "y point")):
        if np.linalg.norm(p) > 2 * limits.max_reach_m:
            raise RobocodrawError(
                f"the {name} {np.round(p, 4).tolist()} is {np.linalg.norm(p):.1f} m from the robot base, beyond the "
                f"arm's {limits.max_reach_m:g} m reach: give points in metres, not millimetres"
            )
    ex = p1 - p0
    width = float(np.linalg.norm(ex))
    if width < min_distance_m:
        raise RobocodrawError(f"the x point is only {width * 1000:.1f} mm from the origin; "
                              f"teach points at least {min_distance_m * 1000:.0f} mm apart")
    ex /= width
    ey = (p2 - p0) - ((p2 - p0) @ ex) * ex
    height = float(np.linalg.norm(ey))
    if height < min_distance_m:
        raise RobocodrawError(f"the y point is only {height * 1000:.1f} mm from the board's x edge; the three points must not be collinear")
    ey /= height
    return Board(origin=tuple(p0), x_axis=tuple(ex), y_axis=tuple(ey), width_m=width, height_m=height, limits=limits)


def load_board(path: str | os.PathLike | None, limits: SafetyLimits = UR5_LIMITS) -> BoardConfig:
    """Read a board TOML file (``None``: the default board), every value within ``limits`` (default the UR5's).

    Raises
    ------
    RobocodrawError
        If the file is missing, not TOML, or holds an unknown or bad setting.
    """
    if path is None:
        return default_board()
    path = Path(path)
    if not path.is_file():
        raise RobocodrawError(f"board file not found: {path}")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RobocodrawError(f"{path} is not a valid TOML board file: {str(exc).splitlines()[0]}") from None
    return BoardConfig.from_dict(data, source=str(path), limits=limits)


def save_board(config: BoardConfig, path: str | os.PathLike, comment: str = "") -> Path:
    """Write a board TOML file atomically (readable back with :func:`load_board`)."""
    lines = ["# robocodraw board file: lengths in metres, speeds in m/s, accelerations in m/s²"]
    if comment:
        lines.append(f"# {comment}")
    for section, values in config.to_dict().items():
        lines.append(f"\n[{section}]")
        lines.extend(f"{key} = {_toml_value(value)}" for key, value in values.items())
    return write_atomic(path, "\n".join(lines) + "\n")


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(float(value))
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} to TOML")


def layout_transform(width: float, height: float, board: Board, layout: Layout) -> tuple[float, np.ndarray, np.ndarray]:
    """The affine map from image pixels to board ``(u, v)``: ``uv = A @ (px - c_img) + c_board``.

    Image x (columns) goes to board +u and image y (rows, downwards) to board -v, so the
    drawing reads upright with the board's +y edge at the top.

    Returns
    -------
    px_to_m : float
        Metres per pixel.
    matrix : ndarray (2, 2)
        ``A``, scale times rotation times the y flip.
    offset : ndarray (2,)
        Board point of the image centre.
    """
    px_to_m = layout.size_m / max(width, height)
    t = math.radians(layout.rotation_deg)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    matrix = px_to_m * rot @ np.diag([1.0, -1.0])
    if layout.center_m is None:
        center = np.array([board.width_m / 2, board.height_m / 2])
    else:
        center = np.asarray(layout.center_m, dtype=float)
    return px_to_m, matrix, center


def image_to_board(points_px: np.ndarray, width: float, height: float, board: Board, layout: Layout) -> np.ndarray:
    """Map ``(n, 2)`` image pixels to board ``(u, v)`` metres with the layout."""
    _, matrix, center = layout_transform(width, height, board, layout)
    pts = np.asarray(points_px, dtype=float).reshape(-1, 2) - np.array([width / 2, height / 2])
    return pts @ matrix.T + center
