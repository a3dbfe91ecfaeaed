# Over 450 lines: the queue, its workers and the operator's controls share one lock and one state; apart they would share private state.
"""The booth's queue: photos are computed as they arrive and drawn by the next free robot, under the operator's control.

A compute worker process (:mod:`robocodraw.booth.compute`) runs every stage of
:func:`robocodraw.pipeline.draw.draw_photo` up to the robot program for each photo, in arrival
order, so the next visitor's drawing is ready while the robots draw. A photo may be sent as a
*proposal* while the visitor still looks at it (:meth:`Booth.add_photo` with ``approved=False``):
it is computed at once, and the visitor's approval (:meth:`Booth.approve`) only puts the drawing
in the line for a robot; a retake drops it (:meth:`Booth.discard`). Each robot (a :class:`Station`: a simulator, a UR arm, a GRBL plotter) has
its own worker, which takes the first visit waiting and draws it by calling ``draw_photo`` again
with ``resume=True`` on the same run folder: every visit is an ordinary run folder, and
``robocodraw resume RUN`` or ``robocodraw draw --resume`` continue it after an interruption.

Pause ends a robot's drawing after the current stroke, stop ends it at once (the arm stops and
the pen lifts, as Ctrl-C does in ``robocodraw run``); resume continues either from its first
unfinished stroke. A robot that fails (its connection lost, an alarm, a protective stop) leaves
its drawing *stopped at stroke N* with the fault in one sentence, resumable from there, and the
other robots go on drawing. State changes bump :attr:`Booth.changes`, which the event streams of
the web page wait on.

The queue is kept in ``RUNS/queue.json`` at every change, so a restarted booth (a crash, a power
cut, a new version) takes its visitors back: photos being computed are computed again, computed
ones wait for the robot as before, and the drawing that was at the robot comes back stopped,
resumable from its first unfinished stroke; finished drawings come back to the gallery.

A visit drawn to the end loses the files nothing reads any more, and when the runs folder's disk has
less than :attr:`BoothConfig.keep_free_bytes` free, the finished visits, oldest first, keep only
what the gallery shows (:mod:`robocodraw.booth.retention`); the operator reads one sentence in the log.
"""

from __future__ import annotations

import json
import logging
import re
import secrets
import shutil
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from robocodraw.booth.changes import Changes
from robocodraw.booth.compute import NO_FACE as NO_FACE
from robocodraw.booth.compute import SHOWN_STAGES, Computer, kept_stroke_ends_s, stroke_ends_s
from robocodraw.booth.retention import disk_free, prune, trim_drawn
from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json, write_json
from robocodraw.images import MAX_PIXELS
from robocodraw.pipeline.draw import SUMMARY, DrawConfig, draw_photo
from robocodraw.robot.backends import FaultSchedule, TimedFault
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits

log = logging.getLogger("robocodraw.booth")

#: Run folders (and visit ids): made by the server, never taken from a request.
RUN_ID = re.compile(r"^\d{8}-\d{6}-[0-9a-f]{12}$")
PAUSED = "paused by the operator"
#: The queue, kept in the runs folder for a restart.
QUEUE_FILE = "queue.json"
RESTARTED = "the booth was restarted during this drawing"
#: Snapshots kept as JSON text (one per open page, at most).
MAX_CACHED_SNAPSHOTS = 512
#: A proposed photo that is neither approved nor retaken within this time is dropped (the visitor left).
PROPOSAL_TTL_S = 600.0
NOT_PROPOSED = "this photo was already approved, or it is gone"
#: How often the booth looks at the runs folder's free space (it also looks after each drawing and each refusal).
RETENTION_CHECK_S = 2.0
DISK_FULL = "the booth's disk is full, so it takes no new visitors for now (those waiting are still drawn); please try again later"


class BoothRefusal(RobocodrawError):
    """A request the booth refuses; ``status`` is the HTTP status the web server answers with."""

    def __init__(self, message: str, status: int = 409) -> None:
        super().__init__(message)
        self.status = status


class VisitState(str, Enum):
    """Where a visitor's drawing is."""

    COMPUTING = "computing"  # the stages up to the robot program
    COMPUTED = "computed"  # a proposed photo, computed, waiting for the visitor's approval
    WAITING = "waiting"  # for the robot
    DRAWING = "drawing"
    PAUSED = "paused"
    STOPPED = "stopped"
    DONE = "done"
    FAILED = "failed"


class RobotState(str, Enum):
    """What the robot is doing."""

    IDLE = "idle"  # nobody to draw
    READY = "ready"  # a drawing waits for the operator's start
    DRAWING = "drawing"
    PAUSING = "pausing"  # finishing the current stroke
    PAUSED = "paused"
    STOPPED = "stopped"


class OperatorAction(str, Enum):
    """The operator's buttons."""

    START = "start"  # draw the next visitor (abandoning a paused or stopped drawing)
    PAUSE = "pause"  # after the current stroke
    RESUME = "resume"  # a paused or stopped drawing, from its first unfinished stroke (on a free robot: one a fault stopped on another)
    STOP = "stop"  # now: the arm stops and the pen lifts


@dataclass(frozen=True)
class BoothConfig:
    """Options of ``robocodraw serve``.

    Attributes
    ----------
    runs : Path
        Folder of the run folders, one per visitor.
    robots : tuple of str
        The robots' backends (``sim``, ``urscript:FILE``, ``ur:IP``, or ``grbl:PORT`` plotters), one
        :class:`Station` each; arms and simulators may be mixed, plotters only with plotters (a
        drawing is planned once, for one board or page).
    board : Path or None
        Board TOML file of every robot (None: the built-in board).
    speed : float
        Simulator speed (1 real time).
    hold : bool
        Each drawing waits for the operator's start (to change the paper); always so on a real robot.
    max_upload_bytes : int
        Largest photo upload accepted.
    max_pixels : int
        Largest photo accepted, in pixels (checked from the header, before decoding).
    photo_side : int
        Photos are shrunk to at most this many pixels on their longer side.
    max_waiting : int
        Visitors who may wait (computing or waiting for the robot) before uploads are refused.
    warm_up : bool
        Load the models and compile the planner at start, so the first visitor does not wait for it.
    limits : SafetyLimits
        The UR's absolute limits of every visit's board and program (default the UR5's).
    min_free_bytes : int
        Free space the runs folder's disk must have for a new visitor (a visit takes about 1 MB while
        it is computed and drawn); below it uploads are refused with a sentence, the visitors accepted
        are still drawn, and uploads are taken again once space returns.
    keep_free_bytes : int
        Retention: when the runs folder's disk has less than this free, the booth deletes from its
        finished visits, oldest first, every file but what the gallery shows and the drawing's record
        (:data:`robocodraw.booth.retention.GALLERY_FILES`: about 50 kB of the 550 kB a drawn visit
        keeps; the photo goes too) until this much is free again, and says so in one sentence of its
        log. Visits waiting, drawing, paused or stopped are never touched. 0: never.
    compute_workers : int
        Worker processes computing photos (each holds the models, about 300 MB).
    faults : tuple of (int, TimedFault)
        Faults the simulated robots raise, ``(robot index, fault)``: a demonstration or a benchmark of faults.
    """

    runs: Path = Path("booth-runs")
    robots: tuple[str, ...] = ("sim",)
    board: Path | None = None
    speed: float = 1.0
    hold: bool = False
    max_upload_bytes: int = 12 * 2**20
    max_pixels: int = MAX_PIXELS
    photo_side: int = 1600
    max_waiting: int = 10
    warm_up: bool = True
    limits: SafetyLimits = UR5_LIMITS
    min_free_bytes: int = 50 * 2**20
    keep_free_bytes: int = 100 * 2**20
    compute_workers: int = 1
    faults: tuple[tuple[int, TimedFault], ...] = ()

    def needs_start(self, robot: str) -> bool:
        """Whether the operator starts each drawing on ``robot`` (``hold``, or a real robot)."""
        return self.hold or not (robot == "sim" or robot.startswith("urscript:"))

    def seconds_per_model_second(self, robot: str) -> float:
        """Wall-clock seconds per second of the motion model on ``robot`` (0: a simulator as fast as it can, or a file)."""
        if robot == "sim":
            return 1.0 / self.speed if self.speed > 0 else 0.0
        return 0.0 if robot.startswith("urscript:") else 1.0

    def draw_config(self, robot: str | None = None) -> DrawConfig:
        """The pipeline options of a visit on ``robot`` (the first robot by default; the operator's start is the robot's confirmation)."""
        return DrawConfig(robot=robot or self.robots[0], board=self.board, speed=self.speed, yes=True, limits=self.limits)


@dataclass
class Visit:
    """One visitor's photo and drawing.

    Attributes
    ----------
    id : str
        Server-made id, also the run folder's name.
    number : int
        The visitor's number, shown on the page.
    dir : Path
        The run folder.
    state : VisitState
    message : str
        Why it failed or stopped.
    stages : list of str
        Finished stages among :data:`SHOWN_STAGES`.
    strokes_done, strokes_total : int
        Drawing progress.
    stroke_ends_s : list of float
        Wall-clock seconds from the drawing's start to the end of each stroke (estimated).
    updated : float
        ``time.time()`` of the last progress.
    robot : int or None
        The robot (:attr:`Station.index`) that draws or drew it.
    approved : bool
        The visitor approved the photo (a proposed one is computed but not drawn before).
    times : dict of str to float
        ``time.time()`` of its steps (kept across restarts): ``accepted``, ``approved``, ``computing``
        (a compute worker took it), ``computed``, ``at_robot`` (a robot took it) and ``first_stroke``.
    """

    id: str
    number: int
    dir: Path
    state: VisitState = VisitState.COMPUTING
    message: str = ""
    stages: list[str] = field(default_factory=list)
    strokes_done: int = 0
    strokes_total: int = 0
    stroke_ends_s: list[float] = field(default_factory=list, repr=False)
    updated: float = field(default_factory=time.time)
    photo: np.ndarray | None = field(default=None, repr=False)
    robot: int | None = None
    approved: bool = True
    times: dict[str, float] = field(default_factory=dict, repr=False)

    def mark(self, step: str) -> None:
        """Note the time of a step (the first time only)."""
        self.times.setdefault(step, time.time())

    def remaining_s(self) -> float:
        """Estimated seconds of drawing left."""
        if not self.stroke_ends_s:
            return 0.0
        done = self.stroke_ends_s[self.strokes_done - 1] if self.strokes_done else 0.0
        return max(0.0, self.stroke_ends_s[-1] - done)

    def public(self) -> dict[str, Any]:
        """What the visitor's page shows."""
        return {
            "id": self.id,
            "number": self.number,
            "state": self.state.value,
            "message": self.message,
            "stages": list(self.stages),
            "strokes_done": self.strokes_done,
            "strokes_total": self.strokes_total,
            "drawing_s": round(self.stroke_ends_s[-1], 2) if self.stroke_ends_s else 0.0,
            "remaining_s": round(self.remaining_s(), 2),
            "updated": self.updated,
            "robot": self.robot,
            "approved": self.approved,
            "times": dict(self.times),
        }


@dataclass
class Station:
    """One robot of the booth and the drawing at it.

    Attributes
    ----------
    index : int
        Its number (0, 1, ...), as the operator's actions name it.
    robot : str
        Its backend spec.
    current : Visit or None
        The visit at this robot (drawing, paused or stopped).
    start, resume, pause : bool
        The operator's requests, not yet carried out.
    pausing : bool
        The pause has been raised in the robot job; the drawing is ending.
    halt : threading.Event
        Set to stop this robot's drawing now.
    fault : str
        The last fault, one sentence (empty once a drawing goes on).
    faults : FaultSchedule or None
        Faults a simulator raises (:attr:`BoothConfig.faults`).
    """

    index: int
    robot: str
    current: Visit | None = None
    start: bool = False
    resume: bool = False
    pause: bool = False
    pausing: bool = False
    halt: threading.Event = field(default_factory=threading.Event, repr=False)
    fault: str = ""
    faults: FaultSchedule | None = field(default=None, repr=False)


def _times(record: Any) -> dict[str, float]:
    """A visit's step times as kept in ``queue.json`` (anything else in the record is left out)."""
    if not isinstance(record, dict):
        return {}
    return {str(k): float(v) for k, v in record.items() if isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)}


class Booth:
    """The visitors, the queue, the robots (:class:`Station`), the workers and the operator's actions.

    Parameters
    ----------
    config : BoothConfig

    Raises
    ------
    RobocodrawError
        A bad robot spec or board file, plotters mixed with arms, one device named twice, or a
        runs folder that cannot be made.
    """

    def __init__(self, config: BoothConfig) -> None:
        from robocodraw.robot import MotionModel, load_board
        from robocodraw.robot.backends import parse_robot
        from robocodraw.robot.spec import robot_kind

        if config.speed < 0:
            raise RobocodrawError("`speed` must be 0 (as fast as possible) or positive")
        if config.keep_free_bytes < 0 or config.min_free_bytes < 0:
            raise RobocodrawError("`min_free_bytes` and `keep_free_bytes` must be 0 or more")
        if config.compute_workers < 1:
            raise RobocodrawError("the booth needs at least one compute worker")
        if not config.robots:
            raise RobocodrawError("the booth needs at least one robot")
        for robot in config.robots:
            parse_robot(robot, MotionModel())
        if len({robot_kind(r)[0].is_plotter for r in config.robots}) > 1:
            raise RobocodrawError("give only plotters (grbl:PORT) or only arms and simulators: a drawing is planned once, for one board")
        devices = [r for r in config.robots if r != "sim"]
        if len(devices) != len(set(devices)):
            raise RobocodrawError(f"a robot is named twice: {', '.join(sorted({r for r in devices if devices.count(r) > 1}))}")
        load_board(config.board, config.limits)
        if config.runs.exists() and not config.runs.is_dir():
            raise RobocodrawError(f"the runs folder {config.runs} is a file, expected a folder")
        config.runs.mkdir(parents=True, exist_ok=True)
        self.config = config
        self.changes = Changes()
        self._lock = threading.Condition()
        self._visits: dict[str, Visit] = {}  # arrival order
        self._to_compute: list[Visit] = []
        self.stations = [Station(i, robot, faults=FaultSchedule([f for r, f in config.faults if r == i]) if config.faults else None)
                         for i, robot in enumerate(config.robots)]
        self._closing = False
        self._threads: list[threading.Thread] = []
        self._computer: Computer | None = None
        self._snapshots: dict[tuple[str | None, bool], tuple[int, str]] = {}
        self._retention = threading.Event()  # set: look at the free space now
        self._pruning = threading.Lock()
        self._pruned: set[str] = set()  # finished visits that keep only the gallery's files
        self._told_short = False  # the sentence that nothing is left to delete was logged
        self._remove_stale_temporaries()
        self._load_finished_runs()
        self._load_queue()

    # ------------------------------------------------------------------ lifecycle

    def start(self) -> None:
        """Start the compute workers (a thread each, feeding a worker process) and one worker per robot."""
        self._computer = Computer(self.config, self._stage_done)
        workers = [(f"booth-compute-{k}", self._compute_loop, ()) for k in range(self.config.compute_workers)] + [
            (f"booth-robot-{s.index}", self._robot_loop, (s,)) for s in self.stations] + [
            ("booth-retention", self._retention_loop, ())]
        for name, target, args in workers:
            thread = threading.Thread(target=target, args=args, name=name, daemon=True)
            thread.start()
            self._threads.append(thread)

    def close(self, timeout: float = 10.0) -> None:
        """Stop the workers; drawings in progress are stopped (arms stopped, pens lifted) and stay resumable."""
        with self._lock:
            self._closing = True
            for station in self.stations:
                station.halt.set()
            self._lock.notify_all()
        self._retention.set()
        if self._computer is not None:
            self._computer.close()
        for thread in self._threads:
            thread.join(timeout)
        self._threads.clear()

    # ------------------------------------------------------------------ visitors

    def add_photo(self, photo: np.ndarray, approved: bool = True) -> Visit:
        """Queue a photo; it is computed at once and, once approved, drawn in turn.

        Parameters
        ----------
        photo : ndarray
        approved : bool
            False for a photo the visitor still looks at: computed now, drawn after :meth:`approve`.

        Raises
        ------
        BoothRefusal
            The queue is full (status 503), or the disk is (507).
        """
        with self._lock:
            self._drop_old_proposals()
            waiting = sum(v.state in (VisitState.COMPUTING, VisitState.WAITING) for v in self._visits.values())  # work to do
            if waiting >= self.config.max_waiting:
                raise BoothRefusal(f"the queue is full ({waiting} visitors are waiting); please try again in a few minutes", 503)
            if disk_free(self.config.runs) < self.config.min_free_bytes:
                self._retention.set()
                raise BoothRefusal(DISK_FULL, 507)
            visit_id = f"{time.strftime('%Y%m%d-%H%M%S')}-{secrets.token_hex(6)}"
            number = max((v.number for v in self._visits.values()), default=0) + 1
            visit = Visit(visit_id, number, self.config.runs / visit_id, photo=photo, approved=approved)
            visit.mark("accepted")
            if approved:
                visit.mark("approved")
            try:
                visit.dir.mkdir()
                Image.fromarray(photo).save(visit.dir / "photo.png")  # kept for a restart (draw_photo writes the same)
            except OSError as exc:  # the disk filled up under us: nothing half-made is kept
                shutil.rmtree(visit.dir, ignore_errors=True)
                log.error("cannot keep a new visitor's photo in %s: %s", visit.dir, exc)
                raise BoothRefusal(DISK_FULL, 507) from None
            self._visits[visit_id] = visit
            self._to_compute.append(visit)
            self._save_queue()
            self._lock.notify_all()
        self.changes.bump()
        return visit

    def visit(self, visit_id: str) -> Visit | None:
        """The visit with this id, or None (ids are only ever looked up, never turned into paths)."""
        with self._lock:
            return self._visits.get(visit_id)

    def _proposed(self, visit_id: str) -> Visit:
        """The proposed (not yet approved) visit with this id (lock held).

        Raises
        ------
        BoothRefusal
            No such visit (404), or it is approved already or failed (409).
        """
        visit = self._visits.get(visit_id)
        if visit is None:
            raise BoothRefusal("no such visit", 404)
        if visit.approved or visit.state not in (VisitState.COMPUTING, VisitState.COMPUTED):
            raise BoothRefusal(NOT_PROPOSED)
        return visit

    def approve(self, visit_id: str) -> Visit:
        """The visitor approves a proposed photo: its drawing joins the line for a robot (at once if computed).

        Raises
        ------
        BoothRefusal
            No such visit (404), or it is not a proposal (409).
        """
        with self._lock:
            visit = self._proposed(visit_id)
            visit.approved = True
            visit.mark("approved")
            if visit.state is VisitState.COMPUTED:
                visit.state = VisitState.WAITING
            self._save_queue()
            self._lock.notify_all()
        self.changes.bump()
        return visit

    def discard(self, visit_id: str) -> None:
        """Drop a proposed photo (the visitor retakes it): its run folder is removed once no worker writes it;
        refused as :meth:`approve` is."""
        with self._lock:
            self._forget(self._proposed(visit_id))
            self._save_queue()
        self.changes.bump()

    def _forget(self, visit: Visit) -> None:
        """Remove a proposal and its run folder (lock held); one being computed is removed when its computation ends."""
        del self._visits[visit.id]
        queued = visit in self._to_compute
        if queued:
            self._to_compute.remove(visit)
        if queued or visit.state is not VisitState.COMPUTING:  # else the compute worker removes it when it ends
            shutil.rmtree(visit.dir, ignore_errors=True)
        visit.photo, visit.state = None, VisitState.FAILED

    def _drop_old_proposals(self) -> None:
        """Forget proposals older than :data:`PROPOSAL_TTL_S` (lock held): their visitors left without a word."""
        old = time.time() - PROPOSAL_TTL_S
        for visit in [v for v in self._visits.values() if not v.approved and v.state is not VisitState.FAILED
                      and v.times.get("accepted", v.updated) < old]:
            log.info("dropping visit %s: proposed and never approved", visit.id)
            self._forget(visit)

    # ------------------------------------------------------------------ operator

    def station(self, robot: int) -> Station:
        """The robot numbered ``robot``.

        Raises
        ------
        BoothRefusal
            No such robot (status 404).
        """
        if not 0 <= robot < len(self.stations):
            raise BoothRefusal(f"there is no robot {robot}: the booth has robots 0 to {len(self.stations) - 1}", 404)
        return self.stations[robot]

    def act(self, action: OperatorAction, robot: int = 0) -> None:
        """Carry out an operator's action on one robot.

        Raises
        ------
        BoothRefusal
            No such robot (404), or the action does not apply now (409), e.g. pause while it is not drawing.
        """
        station = self.station(robot)
        with self._lock:
            current = station.current
            drawing = current is not None and current.state is VisitState.DRAWING
            if action is OperatorAction.START:
                if drawing:
                    raise BoothRefusal("the robot is already drawing: pause or stop it first")
                if current is None and self._next_waiting() is None:
                    raise BoothRefusal("nobody is waiting to be drawn")
                if current is not None:  # a paused or stopped drawing is left as it is, resumable from the command line
                    current.state = VisitState.STOPPED
                    current.message = current.message or "stopped by the operator"
                    station.current = None
                station.start = True
            elif action is OperatorAction.PAUSE:
                if not drawing or station.pause:
                    raise BoothRefusal("nothing to pause: the robot is not drawing")
                station.pause = True
            elif action is OperatorAction.RESUME:
                if drawing and station.pause and not station.pausing:  # not paused yet: carry on
                    station.pause = False
                elif (drawing and station.pausing) or (current is not None and current.state in (VisitState.PAUSED, VisitState.STOPPED)):
                    station.resume = True
                elif current is None and (faulted := self._faulted_elsewhere(station)) is not None:
                    faulted.current.robot, station.current, faulted.current = station.index, faulted.current, None
                    station.resume = True  # a drawing stopped by another robot's fault goes on here
                else:
                    raise BoothRefusal("nothing to resume: no drawing is paused or stopped")
            elif action is OperatorAction.STOP:
                if drawing:
                    station.halt.set()
                elif current is not None and current.state is VisitState.PAUSED:
                    current.state, current.message = VisitState.STOPPED, "stopped by the operator"
                else:
                    raise BoothRefusal("nothing to stop: the robot is not drawing")
            self._save_queue()
            self._lock.notify_all()
        self.changes.bump()

    # ------------------------------------------------------------------ snapshots

    def robot_state(self, robot: int = 0) -> RobotState:
        """What a robot is doing now."""
        station = self.station(robot)
        with self._lock:
            current = station.current
            if current is None:
                return RobotState.READY if self.config.needs_start(station.robot) and self._next_waiting() else RobotState.IDLE
            if current.state is VisitState.DRAWING:
                return RobotState.PAUSING if station.pause else RobotState.DRAWING
            return RobotState.PAUSED if current.state is VisitState.PAUSED else RobotState.STOPPED

    def _robot_public(self, station: Station) -> dict[str, Any]:
        return {"index": station.index, "state": self.robot_state(station.index).value,
                "needs_start": self.config.needs_start(station.robot), "robot": station.robot.partition(":")[0],
                "drawing": station.current.number if station.current else None, "fault": station.fault}

    def snapshot(self, visit_id: str | None = None, operator: bool = False) -> dict[str, Any]:
        """The state a page shows: the robots, the queue, the visitor's own visit (``robot``: the robot that
        draws it, else the first); with ``operator`` every visit and the gallery."""
        with self._lock:
            robots = [self._robot_public(s) for s in self.stations]
            at_robots = [s.current for s in self.stations if s.current is not None]
            line = [v for v in self._visits.values()
                    if v in at_robots or (v.approved and v.state in (VisitState.COMPUTING, VisitState.WAITING))]
            line.sort(key=lambda v: (v not in at_robots, v.number))
            mine = self._visits.get(visit_id) if visit_id else None
            state: dict[str, Any] = {
                "robot": robots[mine.robot if mine is not None and mine.robot is not None else 0],
                "robots": robots,
                "queue": [{"number": v.number, "state": v.state.value} for v in line],
                "visit": None,
            }
            if mine is not None:  # ahead: the drawings at the robots and the visitors waiting before this one
                state["visit"] = mine.public() | {"ahead": line.index(mine) if mine in line and mine not in at_robots else 0}
            if operator:
                state["visits"] = [v.public() for v in line]
                state["gallery"] = [v.public() for v in reversed(self._visits.values()) if v.state is VisitState.DONE]
                state["stopped"] = [v.public() for v in reversed(self._visits.values())
                                    if v.state in (VisitState.STOPPED, VisitState.FAILED) and v not in at_robots]
            return state

    def snapshot_json(self, visit_id: str | None = None, operator: bool = False) -> str:
        """:meth:`snapshot` as JSON text, made once per change of the state (all the pages that show the same share it)."""
        version = self.changes.version
        key = (visit_id if visit_id in self._visits else None, operator)  # unknown ids share the anonymous snapshot
        cached = self._snapshots.get(key)
        if cached is not None and cached[0] == version:
            return cached[1]
        text = json.dumps(self.snapshot(key[0], operator))
        if len(self._snapshots) > MAX_CACHED_SNAPSHOTS:
            self._snapshots.clear()
        self._snapshots[key] = (version, text)
        return text

    # ------------------------------------------------------------------ workers

    def _faulted_elsewhere(self, station: Station) -> Station | None:
        """Another robot of the same kind whose drawing a fault stopped (lock held), or None."""
        from robocodraw.robot.spec import robot_kind

        kind = robot_kind(station.robot)[0]
        return next((s for s in self.stations if s is not station and s.fault and s.current is not None
                     and s.current.state is VisitState.STOPPED and robot_kind(s.robot)[0] is kind), None)

    def _next_waiting(self) -> Visit | None:
        taken = [s.current for s in self.stations]
        return next((v for v in self._visits.values() if v.state is VisitState.WAITING and v not in taken), None)

    def _set(self, visit: Visit, state: VisitState, message: str = "") -> None:
        with self._lock:
            visit.state, visit.message, visit.updated = state, message, time.time()
            if state in (VisitState.DONE, VisitState.FAILED):
                visit.photo = None
                for station in self.stations:
                    if visit is station.current:
                        station.current = None
            self._save_queue()
            self._lock.notify_all()
        self.changes.bump()

    def _compute_loop(self) -> None:
        self._computer.start()  # the workers are started by this thread, which lives as long as the booth
        while True:
            with self._lock:
                while not self._to_compute and not self._closing:
                    self._lock.wait()
                if self._closing:
                    return
                visit = self._to_compute.pop(0)
                visit.mark("computing")
            self._compute(visit)

    def _stage_done(self, visit_id: str, stage: str) -> None:
        """A compute worker finished a shown stage of a visit."""
        with self._lock:
            visit = self._visits.get(visit_id)
            if visit is None or stage in visit.stages:
                return
            visit.stages.append(stage)
            visit.updated = time.time()
        self.changes.bump()

    def _compute(self, visit: Visit) -> None:
        outcome = self._computer.compute(visit.id, visit.photo, visit.dir)
        if outcome.interrupted:  # closing: still computing in queue.json, so computed again at the next start
            return
        with self._lock:
            visit.mark("computed")
            if visit.id not in self._visits:  # discarded while it was computed
                shutil.rmtree(visit.dir, ignore_errors=True)
                return
        if outcome.failure:
            self._set(visit, VisitState.FAILED, outcome.failure)
            return
        with self._lock:
            visit.strokes_total, visit.stroke_ends_s = len(outcome.ends_s), list(outcome.ends_s)
            visit.stages = list(SHOWN_STAGES)
        self._set(visit, VisitState.WAITING if visit.approved else VisitState.COMPUTED)

    def _robot_loop(self, station: Station) -> None:
        while True:
            with self._lock:
                visit = self._next_turn(station)
            if visit is None:
                return
            self._draw(station, visit)

    def _next_turn(self, station: Station) -> Visit | None:
        """Wait (lock held) for this robot's next drawing to start or resume; None when closing."""
        while not self._closing:
            current = station.current
            if current is not None and station.resume:
                return self._begin(station, current)
            if current is None:
                waiting = self._next_waiting()
                if waiting is not None and (station.start or not self.config.needs_start(station.robot)):
                    station.current = waiting
                    return self._begin(station, waiting)
            self._lock.wait()
        return None

    def _begin(self, station: Station, visit: Visit) -> Visit:
        station.start = station.resume = station.pause = station.pausing = False
        station.halt.clear()
        station.fault = ""
        visit.state, visit.message, visit.updated, visit.robot = VisitState.DRAWING, "", time.time(), station.index
        visit.mark("at_robot")
        self._save_queue()
        self.changes.bump()
        return visit

    def _draw(self, station: Station, visit: Visit) -> None:
        def execute(job, spec: str, speed: float, yes: bool, preview) -> None:
            from robocodraw.robot.job import execute_job

            with self._lock:
                visit.strokes_done, visit.strokes_total, visit.updated = job.strokes_done, len(job.plan.strokes), time.time()
            self.changes.bump()
            execute_job(job, spec, speed, yes, preview, progress=self._progress(station, visit), halt=station.halt,
                        faults=station.faults)

        try:
            pace = self.config.seconds_per_model_second
            if pace(station.robot) != pace(self.config.robots[0]):  # computed at the first robot's pace: this one's instead
                ends = stroke_ends_s(visit.dir, self.config, station.robot)
                with self._lock:
                    visit.stroke_ends_s = ends
            draw_photo(visit.photo, visit.dir, config=self.config.draw_config(station.robot), resume=True, execute=execute,
                       report=False)  # the booth shows no report
        except RobocodrawError as exc:
            with self._lock:
                paused = station.pausing and not station.halt.is_set()
            if paused:
                self._set(visit, VisitState.PAUSED, PAUSED)
            elif station.halt.is_set():
                self._set(visit, VisitState.STOPPED, "stopped by the operator")
            else:  # the robot failed: the drawing stays at it, resumable from the stroke it stopped at
                reason = str(exc).split("; ")[0].rstrip(".")  # the fault itself, not the advice for the command line
                fault = f"Robot {station.index} ({station.robot}) stopped at stroke {visit.strokes_done + 1}: {reason}."
                log.warning("%s", fault)
                with self._lock:
                    station.fault = fault
                self._set(visit, VisitState.STOPPED, fault)
            return
        except Exception:  # noqa: BLE001 - the robot stage failed; the run folder says where it stopped
            log.exception("drawing %s failed", visit.id)
            self._set(visit, VisitState.FAILED, "The drawing stopped because of an internal error.")
            return
        trim_drawn(visit.dir)
        self._set(visit, VisitState.DONE)
        self._retention.set()

    # ------------------------------------------------------------------ retention

    def _retention_loop(self) -> None:
        while not self._closing:
            try:
                self.free_space()
            except OSError as exc:  # the runs folder unreadable for a moment: look again later
                log.error("cannot look at the free space of %s: %s", self.config.runs, exc)
            self._retention.wait(RETENTION_CHECK_S)
            self._retention.clear()

    def free_space(self) -> int:
        """With less than :attr:`BoothConfig.keep_free_bytes` free on the runs folder's disk, delete what the gallery
        does not show from the finished visits, oldest first, until that much is free; the bytes deleted."""
        keep, runs = self.config.keep_free_bytes, self.config.runs
        with self._pruning:
            free = before = disk_free(runs)
            if free >= keep:
                self._told_short = False
                return 0
            with self._lock:
                finished = [v for v in self._visits.values() if v.state is VisitState.DONE and v.id not in self._pruned]
            freed, pruned = 0, 0
            for visit in finished:  # in arrival order: the oldest first
                if free >= keep:
                    break
                freed += prune(visit.dir)
                self._pruned.add(visit.id)
                pruned += 1
                free = disk_free(runs)
        mb = 2**20
        if freed:
            visits = "oldest finished visit" if pruned == 1 else f"{pruned} oldest finished visits"
            log.warning("The runs folder's disk had %.0f MB free, under the %.0f MB the booth keeps free, so the %s kept only "
                        "what the gallery shows (their photos and stage pictures deleted, %.1f MB); %.0f MB are free now.",
                        before / mb, keep / mb, visits, freed / mb, free / mb)
        elif free < self.config.min_free_bytes and not self._told_short:
            log.warning("The runs folder's disk has %.0f MB free and the finished visits have nothing left that the gallery "
                        "does not show, so new visitors are refused until space returns.", free / mb)
            self._told_short = True
        return freed

    def _progress(self, station: Station, visit: Visit) -> Callable[[str, int], Any]:
        """A :data:`robocodraw.robot.job.Progress` that publishes each stroke and pauses when asked."""
        from robocodraw.robot.spec import RobotFault

        @contextmanager
        def progress(description: str, total: int) -> Iterator[Callable[[int, int], None]]:
            first = [True]

            def update(done: int, total_: int = total) -> None:
                with self._lock:
                    if done > visit.strokes_done:
                        visit.mark("first_stroke")
                    visit.strokes_done, visit.updated = done, time.time()
                    pause = station.pause and not first[0] and done < total_
                    station.pausing = station.pausing or pause
                first[0] = False
                self.changes.bump()
                if pause:
                    raise RobotFault(PAUSED)

            yield update

        return progress

    def _remove_stale_temporaries(self) -> None:
        """Remove the temporary files of writes that a kill or a power cut interrupted (the files themselves are whole)."""
        for stale in self.config.runs.glob(f".{QUEUE_FILE}.*.tmp"):
            stale.unlink(missing_ok=True)

    def _load_finished_runs(self) -> None:
        """Earlier runs in the runs folder that were drawn to the end join the gallery."""
        for run in sorted(p for p in self.config.runs.iterdir() if p.is_dir() and RUN_ID.match(p.name)):
            try:
                summary = read_json(run / SUMMARY, "run summary")
            except RobocodrawError:
                continue
            if isinstance(summary, dict) and "robot" in summary.get("finished", []):
                visit = Visit(run.name, len(self._visits) + 1, run, VisitState.DONE, stages=list(SHOWN_STAGES))
                visit.updated = run.stat().st_mtime
                self._visits[run.name] = visit

    def _save_queue(self) -> None:
        """Write the visits not yet drawn to the end to ``RUNS/queue.json`` (lock held)."""
        visits = [{"id": v.id, "number": v.number, "state": v.state.value, "message": v.message, "approved": v.approved,
                   "times": v.times}
                  for v in self._visits.values() if v.state is not VisitState.DONE]
        record = {"visits": visits, "at_robots": {str(s.index): s.current.id for s in self.stations if s.current is not None}}
        try:
            write_json(self.config.runs / QUEUE_FILE, record)
        except (OSError, RobocodrawError) as exc:  # the booth goes on; only a restart would lose the queue
            log.error("cannot keep the queue in %s: %s", self.config.runs / QUEUE_FILE, exc)

    def _load_queue(self) -> None:
        """Take back the queue of an earlier run of the booth on this runs folder (see the module's docstring)."""
        path = self.config.runs / QUEUE_FILE
        if not path.exists():
            return
        try:
            record = read_json(path, "booth queue")
            entries = record["visits"]
            at_robots = record.get("at_robots", {"0": record.get("at_robot")})  # one robot before 2026-12-22
            at_robots = {str(v): int(k) for k, v in at_robots.items() if v is not None}
        except (RobocodrawError, KeyError, TypeError, ValueError, AttributeError):
            entries, at_robots = None, {}
        if not isinstance(entries, list):
            log.error("ignoring %s: not a booth queue", path)
            return
        taken = 0
        for entry in entries:
            try:
                visit_id, number, state = str(entry["id"]), int(entry["number"]), VisitState(entry["state"])
                message, approved = str(entry.get("message", "")), entry.get("approved", True) is not False
            except (KeyError, TypeError, ValueError):
                continue
            run = self.config.runs / visit_id
            if not RUN_ID.match(visit_id) or not run.is_dir() or visit_id in self._visits or state is VisitState.DONE:
                continue
            visit = Visit(visit_id, number, run, state, message, approved=approved, times=_times(entry.get("times")))
            if state is not VisitState.FAILED:
                try:
                    self._restore(visit, at_robots.get(visit_id))
                except (OSError, RobocodrawError) as exc:
                    visit.state, visit.message, visit.photo = VisitState.FAILED, f"This photo cannot be drawn after the restart: {exc}", None
            self._visits[visit_id] = visit
            taken += 1
        log.info("took back %d visits from %s", taken, path)

    def _restore(self, visit: Visit, at_robot: int | None) -> None:
        """Bring back a visit that had not failed: its photo; for a computed one, its drawing's
        progress, and a drawing that was at the robot as stopped (at the robot again if it was there)."""
        from robocodraw.images import load_rgb
        from robocodraw.robot.job import load_job

        visit.photo = load_rgb(visit.dir / "photo.png")  # draw_photo checks it against the run's record
        if visit.state is VisitState.COMPUTING:
            self._to_compute.append(visit)
            return
        visit.stages = list(SHOWN_STAGES)
        visit.stroke_ends_s = kept_stroke_ends_s(visit.dir, self.config) or stroke_ends_s(visit.dir, self.config)
        visit.strokes_total = len(visit.stroke_ends_s)
        if (visit.dir / "job.json").exists():
            visit.strokes_done = load_job(visit.dir).strokes_done
        if visit.state in (VisitState.WAITING, VisitState.COMPUTED):
            return
        if visit.state in (VisitState.DRAWING, VisitState.PAUSED):
            visit.message = RESTARTED
        visit.state = VisitState.STOPPED
        if at_robot is not None:  # back at the same robot, or the first free one if the booth has fewer now
            free = [s for s in self.stations if s.current is None]
            station = next((s for s in free if s.index == at_robot), free[0] if free else None)
            if station is not None:
                station.current, visit.robot = visit, station.index
