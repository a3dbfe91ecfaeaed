"""What the twin observed, as numbers, one line each for the terminal and one sentence per failure."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from robocodraw.robot.program import Program
from robocodraw.twin.config import JOINT_NAMES, UR5_JOINT_SPEED_LIMITS, TwinConfig
from robocodraw.twin.follow import Trace
from robocodraw.twin.model import Scene
from robocodraw.twin.trajectory import TimedPath, pen_down_samples, pen_up_samples

#: Parts a pen may touch without it being a collision: its tip on the board (that is drawing).
DRAWING_CONTACT = ("board", "tip")
#: Parts that never move, and the pen's, for wording a collision.
STILL_PARTS = ("table", "board", "base")
MOVING_PARTS = ("tip", "pen", "holder")
#: How far the board may sink into the table before it counts as inside it, m.
TABLE_TOLERANCE_M = 1e-4


@dataclass
class TwinReport:
    """The twin's findings (``summary.json``'s ``twin`` object is :meth:`to_dict`).

    Attributes
    ----------
    reached : bool
        Every pose of the path reached within ``tolerance_m`` by the TCP.
    worst_error_m : float
        Largest distance of the planned path from the TCP's path.
    collisions : list of dict
        ``{"parts": [a, b], "stroke": name, "time_s": t}``, the first of each pair of parts that touched.
    contact_share, clear_share : float
        Share of the pen-down path with the pen on the board; of the pen-up path with the pen clear of it.
    peak_joint_speed_ratio : float
        Largest joint speed over that joint's limit.
    drawing_s, estimate_s, start_move_s : float
        The twin's time from the start pose to rest on the end pose, the time model's, the joint move to the start.
    joint_margins_rad : dict of str to float
        Smallest distance of each joint from its range along the path.
    singularity_distance : float
        Smallest ``min(|sin q3|, |sin q5|)`` along the path (0: singular).
    restricted_rad : dict of str to [float, float]
        The joint ranges narrower than the URDF's (a safety configuration's), radians; empty for the URDF's.
    failures : list of str
        One sentence per failure, naming the stroke and the joint.
    """

    reached: bool
    worst_error_m: float
    collisions: list[dict]
    contact_share: float
    clear_share: float
    peak_joint_speed_ratio: float
    drawing_s: float
    estimate_s: float
    start_move_s: float
    joint_margins_rad: dict[str, float]
    singularity_distance: float
    tolerance_m: float
    restricted_rad: dict[str, list[float]] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """No failure."""
        return not self.failures

    def to_dict(self) -> dict:
        """Plain values rounded for ``summary.json``."""
        out = asdict(self)
        for key, value in out.items():
            if isinstance(value, float):
                out[key] = round(value, 6)
        out["joint_margins_rad"] = {k: round(v, 4) for k, v in self.joint_margins_rad.items()}
        out["ok"] = self.ok
        return out

    def lines(self) -> list[str]:
        """One line per finding for the terminal, the failures last."""
        margin = min(self.joint_margins_rad, key=self.joint_margins_rad.get)
        return [
            f"reach: {'every pose' if self.reached else 'NOT every pose'} within {self.tolerance_m * 1000:g} mm "
            f"(worst {self.worst_error_m * 1000:.2f} mm)",
            f"joint limits: nearest {margin} at {self.joint_margins_rad[margin]:.2f} rad from its limit ({self._ranges()})",
            f"joint speeds: peak {self.peak_joint_speed_ratio * 100:.0f} % of the UR5's limits",
            f"singularity: nearest at {self.singularity_distance:.3f} (min |sin elbow|, |sin wrist_2|)",
            f"collisions: {'none' if not self.collisions else ', '.join('/'.join(c['parts']) for c in self.collisions)}",
            f"pen contact: {self.contact_share * 100:.1f} % of the pen-down path on the board, "
            f"{self.clear_share * 100:.1f} % of the pen-up path clear of it",
            f"time: {self.drawing_s:.1f} s drawn by the twin, {self.estimate_s:.1f} s estimated "
            f"({(self.drawing_s / self.estimate_s - 1) * 100:+.1f} %), after a {self.start_move_s:.1f} s joint move to the start"
            if self.estimate_s > 0 else f"time: {self.drawing_s:.1f} s drawn by the twin",
            *self.failures,
        ]


    def _ranges(self) -> str:
        if not self.restricted_rad:
            return "the URDF's ranges"
        return "restricted: " + ", ".join(f"{name} {np.degrees(lo):g}° to {np.degrees(hi):g}°"
                                          for name, (lo, hi) in self.restricted_rad.items())


def make_report(program: Program, path: TimedPath, trace: Trace, scene: Scene, config: TwinConfig, lift_m: float,
                estimate_s: float) -> TwinReport:
    """The findings of one twin run (see :class:`TwinReport`)."""
    sample = np.minimum(np.searchsorted(path.times, trace.times), len(path.times) - 1)
    owner = [_owner(program, int(path.move[i])) for i in sample]
    failures: list[str] = []
    worst, worst_at = _path_error(program, path, trace)
    reached = worst <= config.reach_tolerance_m
    failures += _limit_failures(trace, owner, scene.joint_range(), bool(config.restricted()))
    if not reached and not failures:  # after a joint-limit stop every pose is missed: that sentence says why
        failures.append(_reach_failure(program, path, trace, worst, worst_at, sample))
    margins = _joint_margins(trace.q, scene.joint_range())
    ratio = np.abs(trace.qvel) / np.array(UR5_JOINT_SPEED_LIMITS)
    step, joint = np.unravel_index(int(np.argmax(ratio)), ratio.shape) if ratio.size else (0, 0)
    peak = float(ratio.max()) if ratio.size else 0.0
    if peak > 1:
        failures.append(f"{owner[step]} turns {JOINT_NAMES[joint]} at {trace.qvel[step, joint]:.2f} rad/s, "
                        f"over the UR5's {UR5_JOINT_SPEED_LIMITS[joint]:g} rad/s: lower the [motion] speeds")
    singular = np.minimum(np.abs(np.sin(trace.q[:, 2])), np.abs(np.sin(trace.q[:, 4])))
    nearest = int(np.argmin(singular)) if len(singular) else 0
    if len(singular) and singular[nearest] < config.singular_margin:
        joint_name = "elbow" if abs(np.sin(trace.q[nearest, 2])) <= abs(np.sin(trace.q[nearest, 4])) else "wrist_2"
        failures.append(f"{owner[nearest]} passes a singularity ({joint_name} at {trace.q[nearest, 2 if joint_name == 'elbow' else 4]:.2f} rad): "
                        "move or rotate the board")
    failures += [f"{'the joint move to the start' if k < 0 else owner[k]}: the simulation became unstable (MuJoCo: {text}); "
                 "the twin's numbers after it are not to be trusted" for k, text in trace.warnings[:1]]
    collisions = _collisions(program, scene, trace, owner, config)
    failures += [c.pop("sentence") for c in collisions]
    weight = np.r_[0.0, np.linalg.norm(np.diff(trace.planned, axis=0), axis=1)]
    down, up = pen_down_samples(program, path)[sample], pen_up_samples(program, path, lift_m)[sample]
    contact_share, clear_share = _shares(trace, weight, down, up)
    return TwinReport(reached, worst, collisions, contact_share, clear_share, peak, trace.done_s, estimate_s, trace.start_move_s,
                      margins, float(singular.min()) if len(singular) else 1.0, config.reach_tolerance_m,
                      {name: [round(lo, 6), round(hi, 6)] for name, (lo, hi) in config.restricted().items()}, failures)


def _owner(program: Program, move: int) -> str:
    stroke = program.moves[move].stroke if program.moves else -1
    return "the return home" if stroke < 0 else program.stroke_name(stroke)


def _path_error(program: Program, path: TimedPath, trace: Trace) -> tuple[float, int]:
    """Largest distance of a planned sample from the TCP's path, and that sample."""
    from scipy.spatial import cKDTree

    planned = program.board.to_base(path.points)
    distance, _ = cKDTree(trace.tcp).query(planned)
    worst = int(np.argmax(distance))
    return float(distance[worst]), worst


def _reach_failure(program: Program, path: TimedPath, trace: Trace, worst: float, at: int, sample: np.ndarray) -> str:
    owner = _owner(program, int(path.move[at]))
    steps = np.flatnonzero(sample == at)
    k = int(steps[0]) if len(steps) else int(np.argmin(np.abs(sample - at)))
    where = np.round(program.board.to_base(path.points[at : at + 1])[0], 3).tolist()
    if trace.ik_error_m[k] > 1e-6:
        q = trace.q[k]
        return (f"{owner} is out of the UR5's reach at {where} m: the arm stops and does not draw it "
                f"(joint elbow at {q[2]:.2f} rad, stretched at 0); move the board closer to the base")
    return (f"{owner} is missed by {worst * 1000:.1f} mm at {where} m (the arm lags; joint {JOINT_NAMES[int(np.argmax(np.abs(trace.qvel[k])))]} "
            "fastest): lower the [motion] speeds")


def _joint_margins(q: np.ndarray, limits: np.ndarray) -> dict[str, float]:
    if not len(q):
        return {name: float(limits[i, 1]) for i, name in enumerate(JOINT_NAMES)}
    margin = np.minimum(q - limits[:, 0], limits[:, 1] - q).min(axis=0)
    return {name: float(margin[i]) for i, name in enumerate(JOINT_NAMES)}


def _limit_failures(trace: Trace, owner: list[str], limits: np.ndarray, restricted: bool) -> list[str]:
    """The sentence for the step where a joint would have left its range and the arm stopped (none when it never did)."""
    k = trace.stopped_at
    if k < 0:
        return []
    joint = int(np.argmax(trace.clipped[k]))
    low, high = np.degrees(limits[joint])
    side = "upper" if trace.q[k, joint] > limits[joint].mean() else "lower"
    where = "the safety configuration's" if restricted else "the URDF's"
    return [f"{owner[k]} drives {JOINT_NAMES[joint]} past its {side} limit ({where} {low:g}° to {high:g}°) at "
            f"{trace.times[k]:.2f} s: the arm stops there and draws nothing after it; change the tool length, "
            "move the board or widen the range"]


def _collisions(program: Program, scene: Scene, trace: Trace, owner: list[str], config: TwinConfig) -> list[dict]:
    """The first touch of each pair of parts (the pen drawing on the board aside), and a board inside the table."""
    found: dict[tuple[str, str], dict] = {}
    board = program.board
    corners = np.array([[u, v, -config.board_thickness_m] for u in (0, board.width_m) for v in (0, board.height_m)])
    depth = config.table_top_m - float(board.to_base(corners)[:, 2].min())
    if depth > TABLE_TOLERANCE_M:
        found[("board", "table")] = {"parts": ["board", "table"], "stroke": "the board itself", "time_s": 0.0,
                                     "sentence": f"the board sits {depth * 1000:.0f} mm inside the table: raise it or the [board] origin"}
    for k, a, b in trace.touches:
        if (a, b) == DRAWING_CONTACT:
            continue
        if a in STILL_PARTS or b in MOVING_PARTS:  # the moving part first: "the forearm hits the table"
            a, b = b, a
        if (a, b) in found:
            continue
        link = a if a in scene.link_joint else b if b in scene.link_joint else None
        joint = f" (joint {scene.link_joint[link]} at {trace.q[k, JOINT_NAMES.index(scene.link_joint[link])]:.2f} rad)" if link else ""
        found[(a, b)] = {"parts": [a, b], "stroke": owner[k], "time_s": round(float(trace.times[k]), 3),
                         "sentence": f"{owner[k]}: the {a} hits the {b}{joint} at {trace.times[k]:.2f} s"}
    return list(found.values())


def _shares(trace: Trace, weight: np.ndarray, down: np.ndarray, up: np.ndarray) -> tuple[float, float]:
    touching = trace.pen_contact.copy()
    for k, a, b in trace.touches:
        if "board" in (a, b) and ({a, b} & {"pen", "tip", "holder"}):
            touching[k] = True
    contact = float((weight * down * trace.pen_contact).sum() / max((weight * down).sum(), 1e-12)) if down.any() else 1.0
    clear = float((weight * up * ~touching).sum() / max((weight * up).sum(), 1e-12)) if up.any() else 1.0
    return contact, clear
