# Over 450 lines: the queue, its workers and the operator's controls share one lock and one state; apart they would share private state.
"""The booth's queue: photos are computed one at a time and drawn by the next free robot, under the operator's control.

One compute worker runs every stage of :func:`robocodraw.pipeline.draw.draw_photo` up to the
robot program for each approved photo, in arrival order, so the next visitor's drawing is ready
while the robots draw. Each robot (a :class:`Station`: a simulator, a UR arm, a GRBL plotter) has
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
"""

from __future__ import annotations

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
from robocodraw.errors import NoFaceError, RobocodrawError
from robocodraw.files import read_json, write_json
from robocodraw.images import MAX_PIXELS
from robocodraw.pipeline.draw import SUMMARY, DrawConfig, draw_photo
from robocodraw.robot.limits import UR5_LIMITS, SafetyLimits

log = logging.getLogger("robocodraw.booth")

#: Run folders (and visit ids): made by the server, never taken from a request.
RUN_ID = re.compile(r"^\d{8}-\d{6}-[0-9a-f]{12}$")
#: The stages a visitor sees, in order.
SHOWN_STAGES = ("align", "contours", "strokes", "plan")  # the default drawing makes no avatar
NO_FACE = "We could not find a face in this photo. Look straight at the camera, come a little closer, and try again."
PAUSED = "paused by the operator"
#: The queue, kept in the runs folder for a restart.
QUEUE_FILE = "queue.json"
RESTARTED = "the booth was restarted during this drawing"
DISK_FULL = "the booth's disk is full, so it takes no new visitors for now (those waiting are still drawn); please try again later"


class BoothRefusal(RobocodrawError):
    """A request the booth refuses; ``status`` is the HTTP status the web server answers with."""

    def __init__(self, message: str, status: int = 409) -> None:
        super().__init__(message)
        self.status = status


class VisitState(str, Enum):
    """Where a visitor's drawing is."""

    COMPUTING = "computing"  # the stages up to the robot program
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
        Free space the runs folder's disk must have for a new visitor (a visit takes about 1 MB);
        below it uploads are refused with a sentence, the visitors accepted are still drawn, and
        uploads are taken again once space returns.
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


def _stroke_ends_s(run: Path, config: BoothConfig, robot: str | None = None) -> list[float]:
    """Estimated wall-clock seconds from the start of the drawing to the end of each stroke of ``run/plan.json``."""
    from robocodraw.robot import build_program, load_board
    from robocodraw.robot.plan import load_plan_strokes
    from robocodraw.robot.program import stroke_end_seconds

    board = load_board(config.board, config.limits)
    plan = load_plan_strokes(run / "plan.json")
    ends = stroke_end_seconds(build_program(plan, board, limits=config.limits), board.motion)
    scale, last, out = config.seconds_per_model_second(robot or config.robots[0]), 0.0, []
    for k in range(len(plan.strokes)):
        last = ends.get(k, last)
        out.append(round(last * scale, 3))
    return out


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
        from robocodraw.robot.backends import parse_robot, robot_kind

        if config.speed < 0:
            raise RobocodrawError("`speed` must be 0 (as fast as possible) or positive")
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
        self.stations = [Station(i, robot) for i, robot in enumerate(config.robots)]
        self._closing = False
        self._threads: list[threading.Thread] = []
        self._load_finished_runs()
        self._load_queue()

    # ------------------------------------------------------------------ lifecycle

    def start(self) -> None:
        """Start the compute worker and one worker per robot."""
        workers = [("booth-compute", self._compute_loop, ())] + [
            (f"booth-robot-{s.index}", self._robot_loop, (s,)) for s in self.stations]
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
        for thread in self._threads:
            thread.join(timeout)
        self._threads.clear()

    # ------------------------------------------------------------------ visitors

    def add_photo(self, photo: np.ndarray) -> Visit:
        """Queue an approved photo; it is computed and drawn in turn.

        Raises
        ------
        BoothRefusal
            The queue is full (status 503), or the disk is (507).
        """
        with self._lock:
            waiting = sum(v.state in (VisitState.COMPUTING, VisitState.WAITING) for v in self._visits.values())
            if waiting >= self.config.max_waiting:
                raise BoothRefusal(f"the queue is full ({waiting} visitors are waiting); please try again in a few minutes", 503)
            if shutil.disk_usage(self.config.runs).free < self.config.min_free_bytes:
                raise BoothRefusal(DISK_FULL, 507)
            visit_id = f"{time.strftime('%Y%m%d-%H%M%S')}-{secrets.token_hex(6)}"
            number = max((v.number for v in self._visits.values()), default=0) + 1
            visit = Visit(visit_id, number, self.config.runs / visit_id, photo=photo)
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
            line = [v for v in self._visits.values() if v in at_robots or v.state in (VisitState.COMPUTING, VisitState.WAITING)]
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

    # ------------------------------------------------------------------ workers

    def _faulted_elsewhere(self, station: Station) -> Station | None:
        """Another robot of the same kind whose drawing a fault stopped (lock held), or None."""
        from robocodraw.robot.backends import robot_kind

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
        if self.config.warm_up:
            self._warm_up()
        while True:
            with self._lock:
                while not self._to_compute and not self._closing:
                    self._lock.wait()
                if self._closing:
                    return
                visit = self._to_compute.pop(0)
            self._compute(visit)

    def _warm_up(self) -> None:
        """Load the models and compile the planner on the sample photo (the first visitor then waits less)."""
        from importlib.resources import as_file, files

        from robocodraw.images import load_rgb

        start = time.perf_counter()
        try:
            with as_file(files("robocodraw").joinpath("data/examples/photo.jpg")) as sample:
                draw_photo(load_rgb(sample), config=DrawConfig(board=self.config.board, limits=self.config.limits))
            log.info("warmed up in %.1f s", time.perf_counter() - start)
        except Exception:  # noqa: BLE001 - the first visitor then pays for it; the booth still works
            log.exception("warm-up failed")

    def _compute(self, visit: Visit) -> None:
        def stage_done(stage: str) -> None:
            if stage in SHOWN_STAGES:
                with self._lock:
                    visit.stages.append(stage)
                    visit.updated = time.time()
                self.changes.bump()

        try:
            draw_photo(visit.photo, visit.dir, config=self.config.draw_config(), stop_before_robot=True, on_stage=stage_done)
            ends = _stroke_ends_s(visit.dir, self.config)
        except NoFaceError:
            self._set(visit, VisitState.FAILED, NO_FACE)
            return
        except RobocodrawError as exc:
            self._set(visit, VisitState.FAILED, f"This photo cannot be drawn: {exc}")
            return
        except Exception:  # noqa: BLE001 - one visitor's failure must not stop the booth
            log.exception("visit %s failed", visit.id)
            self._set(visit, VisitState.FAILED, "Something went wrong with this photo; please try again.")
            return
        with self._lock:
            visit.strokes_total, visit.stroke_ends_s = len(ends), ends
        self._set(visit, VisitState.WAITING)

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
        self._save_queue()
        self.changes.bump()
        return visit

    def _draw(self, station: Station, visit: Visit) -> None:
        def execute(job, spec: str, speed: float, yes: bool, preview) -> None:
            from robocodraw.robot.job import execute_job

            with self._lock:
                visit.strokes_done, visit.strokes_total, visit.updated = job.strokes_done, len(job.plan.strokes), time.time()
            self.changes.bump()
            execute_job(job, spec, speed, yes, preview, progress=self._progress(station, visit), halt=station.halt)

        try:
            pace = self.config.seconds_per_model_second
            if pace(station.robot) != pace(self.config.robots[0]):  # computed at the first robot's pace: this one's instead
                ends = _stroke_ends_s(visit.dir, self.config, station.robot)
                with self._lock:
                    visit.stroke_ends_s = ends
            draw_photo(visit.photo, visit.dir, config=self.config.draw_config(station.robot), resume=True, execute=execute)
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
        self._set(visit, VisitState.DONE)

    def _progress(self, station: Station, visit: Visit) -> Callable[[str, int], Any]:
        """A :data:`robocodraw.robot.job.Progress` that publishes each stroke and pauses when asked."""
        from robocodraw.robot.backends import RobotFault

        @contextmanager
        def progress(description: str, total: int) -> Iterator[Callable[[int, int], None]]:
            first = [True]

            def update(done: int, total_: int = total) -> None:
                with self._lock:
                    visit.strokes_done, visit.updated = done, time.time()
                    pause = station.pause and not first[0] and done < total_
                    station.pausing = station.pausing or pause
                first[0] = False
                self.changes.bump()
                if pause:
                    raise RobotFault(PAUSED)

            yield update

        return progress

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
        visits = [{"id": v.id, "number": v.number, "state": v.state.value, "message": v.message}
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
                message = str(entry.get("message", ""))
            except (KeyError, TypeError, ValueError):
                continue
            run = self.config.runs / visit_id
            if not RUN_ID.match(visit_id) or not run.is_dir() or visit_id in self._visits or state is VisitState.DONE:
                continue
            visit = Visit(visit_id, number, run, state, message)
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
        visit.stroke_ends_s = _stroke_ends_s(visit.dir, self.config)
        visit.strokes_total = len(visit.stroke_ends_s)
        if (visit.dir / "job.json").exists():
            visit.strokes_done = load_job(visit.dir).strokes_done
        if visit.state is VisitState.WAITING:
            return
        if visit.state in (VisitState.DRAWING, VisitState.PAUSED):
            visit.message = RESTARTED
        visit.state = VisitState.STOPPED
        if at_robot is not None:  # back at the same robot, or the first free one if the booth has fewer now
            free = [s for s in self.stations if s.current is None]
            station = next((s for s in free if s.index == at_robot), free[0] if free else None)
            if station is not None:
                station.current, visit.robot = visit, station.index
