"""The MuJoCo scene: the shipped UR5, a table, the board where the board file puts it, a pen on the flange."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.robot.board import Board
from robocodraw.twin.config import JOINT_NAMES, TwinConfig

#: Half the table's sides, m, and where its centre is in the base frame: a 1.6 × 1.4 m table with
#: the arm near its back edge, room for a board anywhere the arm reaches in front of it.
TABLE_HALF_M = (0.8, 0.7)
TABLE_CENTRE_M = (0.0, -0.35)
#: Table slab thickness, m (only its top surface matters).
TABLE_THICKNESS_M = 0.04
#: Pen: tip ball radius, barrel radius, the length of pen that sticks out of the holder, m.
PEN_TIP_RADIUS_M = 0.0005
PEN_RADIUS_M = 0.005
PEN_OUT_M = 0.03
#: Length of the pen's tapered point below its barrel, m: pressed to the 2 mm depth, the barrel
#: stays 2 mm above the paper (the point itself is the tip sphere).
PEN_CONE_M = 0.004
#: The pen counts as touching the board within this distance, m: MuJoCo's soft contact lets the sprung
#: pen hover a few micrometres over the paper between contacts, far less than a ball-point's ink line.
PEN_CONTACT_GAP_M = 1e-4
#: Holder radius, m (a tube round the pen on the flange).
HOLDER_RADIUS_M = 0.012
#: Pen mass, kg, and the holder spring: 1000 N/m presses 2 N at the 2 mm pen depth; critically damped.
PEN_MASS_KG = 0.01
PEN_SPRING_N_M = 1000.0
PEN_DAMPING_N_S_M = 2 * np.sqrt(PEN_SPRING_N_M * PEN_MASS_KG)
#: Spring travel of the pen holder, m (the absolute limit on pen depth, ``MAX_PEN_DEPTH_M``).
PEN_TRAVEL_M = 0.010


def import_mujoco() -> Any:
    """The ``mujoco`` module.

    Raises
    ------
    RobocodrawError
        When it is not installed.
    """
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"  # headless: offscreen rendering through EGL (Debian's libegl1, Mesa)
    try:
        import mujoco
    except ImportError:
        raise RobocodrawError("the digital twin needs MuJoCo: install the twin extra: pip install 'robocodraw[twin]'") from None
    return mujoco


@contextmanager
def mujoco_warnings() -> Iterator[list[str]]:
    """Collect MuJoCo's warnings (an unstable simulation, too many contacts) in a list while the block runs.

    Without a handler MuJoCo prints them and appends them to ``MUJOCO_LOG.TXT`` in the working directory;
    the twin reports them instead. The previous handler comes back afterwards.
    """
    mujoco = import_mujoco()
    previous = mujoco.get_mju_user_warning()
    messages: list[str] = []
    mujoco.set_mju_user_warning(messages.append)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)


@dataclass
class Scene:
    """A compiled twin scene.

    Attributes
    ----------
    model, data
        ``mujoco.MjModel`` and ``mujoco.MjData``.
    arm_qpos, arm_dofs : ndarray (6,)
        Indices of the six arm joints in ``qpos`` and ``qvel``.
    tip_site, tcp_site : int
        Sites at the pen tip (it moves with the pen's spring) and at the TCP (``tool_length_m`` from the flange).
    geoms : dict of str to int
        Geom id of each named part: the links, ``table``, ``board``, ``pen``, ``holder``, ``tip``.
    link_joint : dict of str to str
        The joint that moves each link (for messages).
    """

    model: Any
    data: Any
    arm_qpos: np.ndarray
    arm_dofs: np.ndarray
    tip_site: int
    tcp_site: int
    geoms: dict[str, int]
    link_joint: dict[str, str]

    def joint_range(self) -> np.ndarray:
        """``(6, 2)`` lower and upper limit of each arm joint, radians."""
        return np.array([self.model.jnt_range[self.model.joint(f"{n}_joint").id] for n in JOINT_NAMES])

    def contacts_at(self, q: np.ndarray) -> list[tuple[str, str]]:
        """The pairs of parts in contact with the arm at joint angles ``q`` and the pen at rest, the pen's tip on
        the board (drawing) left out; sets the scene's state to that pose."""
        mujoco = import_mujoco()
        self.data.qpos[:] = 0.0
        self.data.qpos[self.arm_qpos] = q
        mujoco.mj_fwdPosition(self.model, self.data)
        names = {g: name for name, g in self.geoms.items()}
        pairs = {tuple(sorted((names.get(int(a), "?"), names.get(int(b), "?")))) for a, b in self.data.contact.geom[: self.data.ncon]}
        return sorted(pair for pair in pairs if pair != ("board", "tip"))

    def tip(self) -> np.ndarray:
        """The pen tip's position in the base frame."""
        return self.data.site_xpos[self.tip_site].copy()


#: Each link geom of ``ur5.xml`` and the joint that moves it.
LINKS = {"shoulder": "shoulder_pan", "upper_arm": "shoulder_lift", "forearm": "elbow", "wrist_1": "wrist_1",
         "wrist_2": "wrist_2", "wrist_3": "wrist_3"}


def build_scene(board: Board, config: TwinConfig) -> Scene:
    """The UR5 with table, board and pen (tool length ``config.tool_length_m``), compiled.

    Raises
    ------
    RobocodrawError
        MuJoCo missing, or the shipped model unreadable.
    """
    mujoco = import_mujoco()
    with resources.as_file(resources.files("robocodraw.twin") / "ur5" / "ur5.xml") as path:
        try:
            spec = mujoco.MjSpec.from_file(str(path))
        except (ValueError, OSError) as exc:
            raise RobocodrawError(f"the twin's UR5 model {path} cannot be read: {exc}") from None
        for name, (low, high) in zip(JOINT_NAMES, config.joint_limits_rad):
            spec.joint(f"{name}_joint").range = [low, high]
        _add_table(spec, config)
        _add_board(spec, board, config)
        _add_pen(spec, config)
        spec.add_exclude(bodyname1="tool0", bodyname2="pen")
        model = spec.compile()
    data = mujoco.MjData(model)
    arm_qpos = np.array([model.jnt_qposadr[model.joint(f"{n}_joint").id] for n in JOINT_NAMES])
    arm_dofs = np.array([model.jnt_dofadr[model.joint(f"{n}_joint").id] for n in JOINT_NAMES])
    names = [*LINKS, "base", "table", "board", "pen", "holder", "tip"]
    geoms = {name: model.geom(name).id for name in names}
    return Scene(model, data, arm_qpos, arm_dofs, model.site("tip").id, model.site("tcp").id, geoms, dict(LINKS))


def _add_table(spec: Any, config: TwinConfig) -> None:
    mujoco = import_mujoco()
    half = [*TABLE_HALF_M, TABLE_THICKNESS_M / 2]
    pos = [*TABLE_CENTRE_M, config.table_top_m - TABLE_THICKNESS_M / 2]
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=half, pos=pos, rgba=[0.55, 0.42, 0.3, 1])


def _add_board(spec: Any, board: Board, config: TwinConfig) -> None:
    mujoco = import_mujoco()
    rotation = board.rotation
    centre = board.to_base(np.array([[board.width_m / 2, board.height_m / 2, -config.board_thickness_m / 2]]))[0]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rotation.reshape(-1))
    body = spec.worldbody.add_body(name="board", pos=centre, quat=quat)  # its own (fixed) body: movable by body_pos
    body.add_geom(name="board", type=mujoco.mjtGeom.mjGEOM_BOX,
                  size=[board.width_m / 2, board.height_m / 2, config.board_thickness_m / 2], rgba=[0.97, 0.97, 0.95, 1])


def _add_pen(spec: Any, config: TwinConfig) -> None:
    """The holder on the flange and the pen on its spring, tip at ``tool_length_m`` when uncompressed."""
    mujoco = import_mujoco()
    tool0 = spec.body("tool0")
    length = config.tool_length_m
    holder_end = max(length - PEN_OUT_M, 0.005)
    tool0.add_geom(name="holder", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[HOLDER_RADIUS_M, holder_end / 2, 0],
                   pos=[0, 0, holder_end / 2], rgba=[0.2, 0.2, 0.22, 1])
    pen = tool0.add_body(name="pen", gravcomp=1)
    pen.add_joint(name="pen_spring", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1], range=[-PEN_TRAVEL_M, 0.0],
                  stiffness=PEN_SPRING_N_M, damping=PEN_DAMPING_N_S_M, armature=0.0)
    barrel_from = max(length - PEN_OUT_M - 0.02, 0.0)
    barrel_to = length - PEN_RADIUS_M / 2 - PEN_CONE_M  # the barrel's end stays PEN_CONE_M above the tip
    pen.add_geom(name="pen", type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, barrel_from, 0, 0, barrel_to],
                 size=[PEN_RADIUS_M / 2, 0, 0], mass=PEN_MASS_KG * 0.9, rgba=[0.1, 0.25, 0.7, 1])
    pen.add_geom(name="tip", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[PEN_TIP_RADIUS_M, 0, 0], condim=1,
                 margin=PEN_CONTACT_GAP_M, gap=PEN_CONTACT_GAP_M,
                 pos=[0, 0, length - PEN_TIP_RADIUS_M], mass=PEN_MASS_KG * 0.1, rgba=[0.05, 0.05, 0.05, 1])
    pen.add_site(name="tip", pos=[0, 0, length])
    tool0.add_site(name="tcp", pos=[0, 0, length])
