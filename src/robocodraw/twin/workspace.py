"""Where on the table a board can go: a grid of board centres, each checked at the board's corners, edge middles and centre.

For every placement (the board moved, not turned, so that its centre lies on a grid point and the
whole board on the table), the pen's poses at the board's 9 sample points, pressed to the pen depth
and lifted to the safe height, are checked in this order and the placement takes the first that fails:

1. the absolute safety limits' workspace (what ``draw``'s program check refuses: within ``max_reach_m``
   of the shoulder, at least ``min_radius_m`` from the base axis);
2. reach: the DH model's inverse kinematics (:mod:`robocodraw.robot.kinematics`) within the twin's
   reach tolerance: the posture the twin would start in (:func:`~robocodraw.twin.follow.best_solution`)
   at the lifted centre, then every sample solved from that posture, keeping its configuration (a sample the
   solver cannot jump to is walked to along the straight line from the one before, as the arm moves);
   a placement that fails any check in that posture is checked again from each of the arm's other
   postures there (the seeds at the twin's 100 iterations), and takes the best verdict;
3. joint ranges: every joint at least :data:`JOINT_MARGIN_RAD` inside its range (the twin's, restricted or not);
4. singularity: ``min(|sin q3|, |sin q5|)`` at least the twin's ``singular_margin``;
5. collision: the twin's MuJoCo scene at each pose, the board moved there: the arm, holder or pen touching
   itself, the table or the board (the pen's tip on the board is drawing);
6. joint speed: the joint speeds the board's fastest move needs in its worst direction, from the
   Jacobian at each sample, at most the UR5's limits.

What it does not check: the path between the samples (a drawing's every point is in :func:`~robocodraw.twin.run.run_twin`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.robot.board import Board, BoardConfig
from robocodraw.robot.kinematics import ArmModel, inverse, pose_matrix
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits, check_reach
from robocodraw.twin.config import JOINT_NAMES, UR5_JOINT_SPEED_LIMITS, TwinConfig
from robocodraw.twin.follow import best_solution, into_range
from robocodraw.twin.model import TABLE_CENTRE_M, TABLE_HALF_M, Scene, build_scene, import_mujoco
from robocodraw.twin.report import TABLE_TOLERANCE_M
from robocodraw.twin.seeds import approach

#: Grid spacing of the board centres, m: 5 cm is finer than a board is placed by hand and maps the table in seconds.
GRID_STEP_M = 0.05
#: Smallest distance of each joint from its range at a sample, rad (about 6°): the path between the samples
#: turns the joints a little farther than the samples do.
JOINT_MARGIN_RAD = 0.1
#: Solver iterations per seed for a placement's first posture, fewer than the twin's 100: from the seeds
#: nearest a reachable pose it converges (quadratically) in under 12, and every seed of an unreachable one runs to the end.
SEED_ITERATIONS = 12
#: The twin's own iterations per seed (:func:`~robocodraw.twin.follow.start_joints`), for the other postures.
TWIN_SEED_ITERATIONS = 100
#: Steps from the first posture to every other sample at once (the samples lie within the board's size of it).
CHAIN_ITERATIONS = 10
#: Iterations of the DH model's own solver that finish each seed after :func:`~robocodraw.twin.seeds.approach`.
FINISH_ITERATIONS = 3
#: Steps of the straight line from one sample to the next when the solver cannot jump there at once.
WALK_STEPS = 6
#: Largest tool orientation error of a reached sample, rad (the pen stays perpendicular to the board).
ROTATION_TOLERANCE_RAD = 1e-3
#: What a placement can be, in the order they are checked (the first that fails names the cell); ``ok`` last.
VERDICTS = ("outside the safety workspace", "out of reach", "joint limit", "singularity", "collision", "joint speed", "ok")
#: Board points sampled at each placement, as fractions of its width and height: the centre, then the rim
#: (corners and edge middles) in order round it, so that each inverse kinematics solve starts from its neighbour's.
SAMPLES_UV = ((0.5, 0.5), (0.0, 0.0), (0.5, 0.0), (1.0, 0.0), (1.0, 0.5), (1.0, 1.0), (0.5, 1.0), (0.0, 1.0), (0.0, 0.5))


@dataclass
class Placement:
    """One board placement's verdict.

    Attributes
    ----------
    centre : ndarray (2,)
        Board centre on the table, base frame x and y, m.
    verdict : str
        One of :data:`VERDICTS`: the first check that fails, or ``"ok"``.
    detail : str
        What failed, in words (empty for ``ok``).
    """

    centre: np.ndarray
    verdict: str
    detail: str = ""


@dataclass
class WorkspaceMap:
    """The verdict of every grid placement and of the board's own.

    Attributes
    ----------
    board : Board
        The board as given (its placement is ``current``).
    placements : list of Placement
        The grid's, row by row.
    current : Placement
        The given board's own placement (not snapped to the grid).
    step_m : float
        Grid spacing, m.
    tool_length_m : float
        The tool the map is for.
    counts : dict of str to int
        Placements of each verdict (filled in from ``placements``).
    """

    board: Board
    placements: list[Placement]
    current: Placement
    step_m: float
    tool_length_m: float
    counts: dict[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.counts = {v: sum(p.verdict == v for p in self.placements) for v in VERDICTS}

    def summary(self) -> str:
        """One line: how many placements keep every margin, what fails elsewhere, the current board's verdict."""
        fails = ", ".join(f"{v} {n}" for v, n in self.counts.items() if n and v != "ok") or "none"
        mine = "keeps every margin" if self.current.verdict == "ok" else f"fails: {self.current.detail}"
        return (f"workspace: {self.counts['ok']} of {len(self.placements)} placements of the {self.board.width_m:g} × "
                f"{self.board.height_m:g} m board keep every margin (grid {self.step_m * 100:g} cm, tool {self.tool_length_m:g} m; "
                f"failing first: {fails}); the current board at {np.round(self.current.centre, 3).tolist()} m {mine}")


def board_at(board: Board, centre_xy: np.ndarray, limits: SafetyLimits = UR5_LIMITS) -> Board:
    """``board`` moved (not turned) so that its centre lies over ``centre_xy`` (base x, y), its height kept."""
    middle = board.to_base(np.array([[board.width_m / 2, board.height_m / 2, 0.0]]))[0]
    shift = np.array([centre_xy[0] - middle[0], centre_xy[1] - middle[1], 0.0])
    return replace(board, origin=tuple(float(c) for c in np.asarray(board.origin) + shift), limits=limits)


def on_table(board: Board) -> bool:
    """The board's four corners lie over the twin's table."""
    corners = board.to_base(np.array([[u, v, 0.0] for u in (0, board.width_m) for v in (0, board.height_m)]))
    offset = np.abs(corners[:, :2] - np.array(TABLE_CENTRE_M))
    return bool((offset <= np.array(TABLE_HALF_M)).all())


def workspace_map(config: BoardConfig, twin: TwinConfig = TwinConfig(), step_m: float = GRID_STEP_M,
                  limits: SafetyLimits = UR5_LIMITS) -> WorkspaceMap:
    """The verdict of every placement of ``config``'s board on a ``step_m`` grid over the table (see the module).

    Raises
    ------
    RobocodrawError
        MuJoCo missing, a step outside 1 cm to 0.5 m, or a board below the table top.
    """
    if not 0.01 <= step_m <= 0.5:
        raise RobocodrawError(f"the workspace grid step must lie from 0.01 to 0.5 m, got {step_m!r}")
    board = config.board
    scene = build_scene(board, twin)
    checker = _Checker(config, twin, scene, limits)
    xs = np.arange(TABLE_CENTRE_M[0] - TABLE_HALF_M[0], TABLE_CENTRE_M[0] + TABLE_HALF_M[0] + 1e-9, step_m)
    ys = np.arange(TABLE_CENTRE_M[1] - TABLE_HALF_M[1], TABLE_CENTRE_M[1] + TABLE_HALF_M[1] + 1e-9, step_m)
    corners = np.array([[u, v, -twin.board_thickness_m] for u in (0, board.width_m) for v in (0, board.height_m)])
    sunk = twin.table_top_m - float(board.to_base(corners)[:, 2].min())
    if sunk > TABLE_TOLERANCE_M:  # the board and the table never touch in the scene (both fixed): said here
        raise RobocodrawError(f"the board sits {sunk * 1000:.0f} mm inside the table at every placement: raise it or the [board] origin")
    placements = []
    for y in ys:
        for x in xs:
            moved = board_at(board, np.array([x, y]), limits)
            if on_table(moved):
                placements.append(checker.check(moved))
    middle = board.to_base(np.array([[board.width_m / 2, board.height_m / 2, 0.0]]))[0]
    current = checker.check(board) if on_table(board) else Placement(middle[:2], "collision", "the board overhangs the table")
    return WorkspaceMap(board, placements, current, step_m, twin.tool_length_m)


class _Checker:
    """The checks of one placement in the twin's scene."""

    def __init__(self, config: BoardConfig, twin: TwinConfig, scene: Scene, limits: SafetyLimits) -> None:
        self.config, self.twin, self.scene, self.limits = config, twin, scene, limits
        self.arm = ArmModel(tool_length_m=twin.tool_length_m, singular_margin=twin.singular_margin)
        self.ranges = scene.joint_range()
        self.board_body = scene.model.body("board").id
        motion = config.motion
        self.speeds = (min(max(motion.draw_speed, motion.travel_speed), config.board.max_speed), min(motion.z_speed, config.board.max_speed))

    def targets(self, board: Board) -> tuple[np.ndarray, list[str]]:
        """4×4 TCP poses at the samples, pen down then pen up, and their names."""
        pen = self.config.pen
        uv = np.array(SAMPLES_UV) * np.array([board.width_m, board.height_m])
        points = np.vstack([np.column_stack([uv, np.full(len(uv), z)]) for z in (-pen.depth_m, pen.safe_height_m)])
        poses = np.array([pose_matrix(pose) for pose in board.poses(points)])
        names = [f"({u:g}, {v:g}) m {'pressed' if z < 0 else 'lifted'}" for u, v, z in np.round(points, 3)]
        return poses, names

    def start(self, first: np.ndarray) -> np.ndarray:
        """The twin's start posture at the 4×4 pose ``first`` (:func:`~robocodraw.twin.follow.best_solution`)."""
        seeds = approach(first, self.arm.tool_length_m, SEED_ITERATIONS)  # the solver's steps, on all seeds at once
        return best_solution(first, self.arm, self.ranges, self.scene, iterations=FINISH_ITERATIONS, seeds=seeds)[0]

    def postures(self, first: np.ndarray) -> list[np.ndarray]:
        """Every other posture that reaches ``first`` inside the joint ranges, one per configuration."""
        out: dict[tuple, np.ndarray] = {}
        for seed in approach(first, self.arm.tool_length_m, TWIN_SEED_ITERATIONS):
            q, err, rot = inverse(first, seed, self.arm, iterations=FINISH_ITERATIONS)
            q = into_range(q, self.ranges)
            if err < 1e-6 and rot < 1e-4 and ((q >= self.ranges[:, 0]) & (q <= self.ranges[:, 1])).all():
                out.setdefault(tuple(np.round(q, 1)), q)
        return list(out.values())

    def solve(self, poses: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, int]:
        """Joint angles at each pose, every one solved from the posture ``q`` at the lifted centre;
        the index of the first pose out of reach (-1: none)."""
        near = approach(poses, self.arm.tool_length_m, CHAIN_ITERATIONS, np.tile(q, (len(poses), 1)))
        solutions = []
        for k, pose in enumerate(poses):
            q, err, rot = inverse(pose, near[k], self.arm, iterations=FINISH_ITERATIONS)
            if err > self.twin.reach_tolerance_m and solutions:  # a long jump: walk there as the arm would
                q, err, rot = self._walk(solutions[-1], poses[k - 1], pose)
            if err > self.twin.reach_tolerance_m or rot > ROTATION_TOLERANCE_RAD:
                return np.array(solutions), k
            q = into_range(q, self.ranges)
            solutions.append(q)
        return np.array(solutions), -1

    def _walk(self, q: np.ndarray, start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, float, float]:
        """Joint angles at pose ``end`` solved through :data:`WALK_STEPS` poses on the straight line from ``start``."""
        pose = end.copy()
        for t in np.linspace(0.0, 1.0, WALK_STEPS + 1)[1:]:
            pose[:3, 3] = (1 - t) * start[:3, 3] + t * end[:3, 3]
            q, err, rot = inverse(pose, q, self.arm)
        return q, err, rot

    def check(self, board: Board) -> Placement:
        """The verdict of ``board``'s placement (see the module)."""
        middle = board.to_base(np.array([[board.width_m / 2, board.height_m / 2, 0.0]]))[0][:2]
        poses, names = self.targets(board)
        try:
            check_reach(poses[:, :3, 3], "a sample pose", self.limits)
        except RobocodrawError:
            return Placement(middle, VERDICTS[0], "a corner lies outside the safety limits' workspace")
        self._move_board(board)
        first = poses[len(SAMPLES_UV)]
        found = self._solved(middle, poses, names, self.start(first))
        if found.verdict == VERDICTS[-1]:
            return found
        for posture in self.postures(first):  # the arm may start in another posture: the best of them
            again = self._solved(middle, poses, names, posture)
            found = again if VERDICTS.index(again.verdict) > VERDICTS.index(found.verdict) else found
            if found.verdict == VERDICTS[-1]:
                break
        return found

    def _solved(self, middle: np.ndarray, poses: np.ndarray, names: list[str], posture: np.ndarray) -> Placement:
        q, missed = self.solve(poses, posture)
        if missed >= 0:
            return Placement(middle, VERDICTS[1], f"the pen at {names[missed]} is out of the UR5's reach")
        return self._margins(middle, q, names)

    def _margins(self, middle: np.ndarray, q: np.ndarray, names: list[str]) -> Placement:
        margin = np.minimum(q - self.ranges[:, 0], self.ranges[:, 1] - q)
        if margin.min() < JOINT_MARGIN_RAD:
            k, j = np.unravel_index(int(np.argmin(margin)), margin.shape)
            return Placement(middle, VERDICTS[2], f"{JOINT_NAMES[j]} comes within {margin[k, j]:.2f} rad of its range at {names[k]}")
        singular = np.minimum(np.abs(np.sin(q[:, 2])), np.abs(np.sin(q[:, 4])))
        if singular.min() < self.twin.singular_margin:
            return Placement(middle, VERDICTS[3], f"the arm is near a singularity at {names[int(np.argmin(singular))]}")
        ratio = []
        for k, qk in enumerate(q):
            touching = self.scene.contacts_at(qk)
            if touching:
                return Placement(middle, VERDICTS[4], f"the {touching[0][0]} touches the {touching[0][1]} at {names[k]}")
            ratio.append(self._speed_ratio())
        worst = int(np.argmax(ratio))
        if ratio[worst] > 1.0:
            return Placement(middle, VERDICTS[5], f"a joint would turn at {ratio[worst] * 100:.0f} % of its speed limit at {names[worst]}")
        return Placement(middle, VERDICTS[6])

    def _move_board(self, board: Board) -> None:
        """The scene's board body to ``board``'s placement (it is fixed to the world, so moving it is a model change)."""
        centre = board.to_base(np.array([[board.width_m / 2, board.height_m / 2, -self.twin.board_thickness_m / 2]]))[0]
        self.scene.model.body_pos[self.board_body] = centre

    def _speed_ratio(self) -> float:
        """Largest joint speed over its limit for the board's fastest move along the board (and along its normal),
        in the worst direction, at the scene's current pose (``contacts_at`` computed it)."""
        mujoco = import_mujoco()
        model, data = self.scene.model, self.scene.data
        jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jacp, jacr, self.scene.tcp_site)
        jac = np.vstack([jacp, jacr])[:, self.scene.arm_dofs]
        inverse_linear = np.linalg.pinv(jac)[:, :3]
        rotation = self.config.board.rotation  # every placement keeps the board's orientation
        along = np.linalg.norm(inverse_linear @ rotation[:, :2], axis=1) * self.speeds[0]
        normal = np.abs(inverse_linear @ rotation[:, 2]) * self.speeds[1]
        return float((np.maximum(along, normal) / np.array(UR5_JOINT_SPEED_LIMITS)).max())
