"""Where a program runs: a simulator, a URScript file, or a real UR robot over RTDE.

Every backend has ``connect()``, ``execute(program, stroke_done)`` (blocks; calls
``stroke_done(k)`` as stroke ``k`` is finished; raises :class:`RobotFault` or
``KeyboardInterrupt``), ``stop()`` (stop the arm and lift the pen where possible; never
raises) and ``close()``. The simulator and the UR backend also take a ``halt`` event: setting it
from another thread makes ``execute`` raise :class:`RobotFault` within one waypoint (simulator)
or one polling period (UR), as a stop button does.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.robot.motion import MotionModel
from robocodraw.robot.program import Program, segment_seconds
from robocodraw.robot.spec import HALTED, RobotFault, RobotKind, StrokeDone, robot_kind
from robocodraw.robot.urscript import import_rtde, rtde_path, write_urscript

START_TIMEOUT_S = 5.0  # how long a sent path may take to start on the controller
#: The controller stops the arm when this client has not kicked its watchdog for 1 / WATCHDOG_HZ s
#: (the client died, hung or lost the link); the client kicks it at every progress poll.
WATCHDOG_HZ = 2.0


class FaultKind(str, Enum):
    """Faults the simulator can inject."""

    INTERRUPT = "interrupt"  # as Ctrl-C
    CONNECTION = "connection"
    PROTECTIVE_STOP = "protective_stop"


@dataclass
class SimFault:
    """Inject a fault when the simulated pen is ``fraction`` of the way through stroke ``at_stroke``."""

    at_stroke: int
    kind: FaultKind = FaultKind.CONNECTION
    fraction: float = 0.5


@dataclass(frozen=True)
class TimedFault:
    """A fault the simulator raises at the first waypoint on or after the wall-clock time ``at`` (``time.time()``)."""

    at: float
    kind: FaultKind = FaultKind.CONNECTION


class FaultSchedule:
    """Faults a simulated robot raises at wall-clock times, each once, across the runs it draws
    (an exhibition day's disconnects and alarms); a fault due while the robot is idle is raised
    at the first waypoint of its next drawing, as a cable pulled between two drawings is noticed then.

    Thread-safe: the booth's robot worker draws while the schedule is read from elsewhere.
    """

    def __init__(self, faults: tuple[TimedFault, ...] | list[TimedFault] = ()) -> None:
        self._lock = threading.Lock()
        self._due = sorted(faults, key=lambda fault: fault.at)
        self.raised: list[TimedFault] = []

    def take(self, now: float) -> FaultKind | None:
        """The kind of the first fault due at ``now``, removed from the schedule; None if none is due."""
        with self._lock:
            if not self._due or self._due[0].at > now:
                return None
            fault = self._due.pop(0)
            self.raised.append(fault)
            return fault.kind


PATH_STEP_M = 0.002  # sample spacing of the simulated path (each blend gets at least two samples)


@dataclass
class SimTrace:
    """What the simulated tool did: positions (board ``(u, v, z)``) at times (seconds), and the
    drawn-order stroke of the move to each position (-1 for the start and the way home)."""

    times: list[float] = field(default_factory=list)
    points: list[np.ndarray] = field(default_factory=list)
    strokes: list[int] = field(default_factory=list)


class SimBackend:
    """A simulated arm: follows the program with the motion model's timing.

    Parameters
    ----------
    motion : MotionModel
        Timing of every move.
    speed : float
        Simulation speed: 1 is real time, 10 ten times faster, 0 as fast as possible.
    fault : SimFault, optional
        A fault to inject (tests and demonstrations).
    lift_m : float
        How far :meth:`stop` lifts the pen.
    halt : threading.Event, optional
        Set from another thread to stop the run (:class:`RobotFault`).
    schedule : FaultSchedule, optional
        Faults raised at wall-clock times (an exhibition day's disconnects and alarms).
    """

    name = "sim"

    def __init__(self, motion: MotionModel, speed: float = 1.0, fault: SimFault | None = None, lift_m: float = 0.015,
                 halt: threading.Event | None = None, schedule: FaultSchedule | None = None) -> None:
        if speed < 0:
            raise RobocodrawError("`speed` must be 0 (as fast as possible) or positive")
        self.motion, self.speed, self.fault, self.lift_m, self.schedule = motion, speed, fault, lift_m, schedule
        self.halt = halt or threading.Event()
        self.trace = SimTrace()
        self.completed: list[int] = []
        self.pen_down = False

    def connect(self) -> None:
        """Nothing to connect to."""

    def execute(self, program: Program, stroke_done: StrokeDone) -> None:
        """Follow the program, sleeping ``1 / speed`` of the modelled time of each move."""
        points, _, _, _, index = program.waypoints()
        seconds = segment_seconds(program, self.motion)
        path, path_target = program.pen_path(PATH_STEP_M)  # the blended path, as the controller moves
        bounds = np.searchsorted(path_target, np.arange(len(index) + 1))
        fault_at = self._fault_target(program, index)
        done_after = {j: stroke for stroke, j in program.stroke_ends().items()}
        clock = self.trace.times[-1] if self.trace.times else 0.0
        self.trace.times.append(clock)
        self.trace.points.append(path[0])
        self.trace.strokes.append(-1)
        wall_start, sim_start = time.monotonic(), clock
        for j in range(len(index)):
            if j == fault_at:
                self._raise_fault()
            if self.schedule is not None and (due := self.schedule.take(time.time())) is not None:
                self.fault = SimFault(-1, due)
                self._raise_fault()
            if self.halt.is_set():
                raise RobotFault(HALTED)
            stroke = program.moves[index[j]].stroke
            samples = path[bounds[j] : bounds[j + 1]]
            if len(samples):
                run = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(np.vstack([self.trace.points[-1], samples]), axis=0), axis=1))]
                share = run[1:] / run[-1] if run[-1] > 0 else np.linspace(1, 1, len(samples))
                for point, f in zip(samples, share):
                    self.trace.times.append(clock + f * float(seconds[j]))
                    self.trace.points.append(point)
                    self.trace.strokes.append(stroke)
            clock += float(seconds[j])
            self.pen_down = points[j + 1][2] <= 0
            if self.speed > 0:
                lag = (clock - sim_start) / self.speed - (time.monotonic() - wall_start)
                if lag > 0.02 and self.halt.wait(lag):
                    raise RobotFault(HALTED)
            if j in done_after:
                self.completed.append(done_after[j])
                stroke_done(done_after[j])

    def _fault_target(self, program: Program, index: np.ndarray) -> int:
        if self.fault is None:
            return -1
        draws = [j for j, i in enumerate(index) if program.moves[i].stroke == self.fault.at_stroke]
        return draws[min(int(self.fault.fraction * len(draws)), len(draws) - 1)] if draws else -1

    def _raise_fault(self) -> None:
        kind = self.fault.kind
        self.fault = None  # once
        if kind is FaultKind.INTERRUPT:
            raise KeyboardInterrupt
        raise RobotFault("lost connection to the robot" if kind is FaultKind.CONNECTION else "protective stop")

    def stop(self) -> None:
        """Stop at once and lift the pen (recorded in the trace)."""
        if self.pen_down and self.trace.points:
            here = np.array(self.trace.points[-1], dtype=float)
            self.trace.times.append(self.trace.times[-1] + 0.3)
            self.trace.points.append(np.array([here[0], here[1], self.lift_m]))
            self.trace.strokes.append(-1)
            self.pen_down = False

    def close(self) -> None:
        """Nothing to release."""


class URScriptBackend:
    """Writes the program to a standalone URScript file instead of moving anything."""

    name = "urscript"

    def __init__(self, path: str | os.PathLike, estimate_s: float | None = None) -> None:
        self.path = Path(path)
        self.estimate_s = estimate_s

    def connect(self) -> None:
        """Check the output folder can be written."""
        if self.path.is_dir():
            raise RobocodrawError(f"{self.path} is a directory; give a file name for the URScript program")

    def execute(self, program: Program, stroke_done: StrokeDone) -> None:
        """Write the file; no stroke is reported done (nothing was drawn)."""
        write_urscript(program, self.path, self.estimate_s)

    def stop(self) -> None:
        """Nothing moves."""

    def close(self) -> None:
        """Nothing to release."""


@contextlib.contextmanager
def _quiet_native_output() -> Iterator[None]:
    """Silence what the ur-rtde C++ library prints on failed connections (fds 1 and 2)."""
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved + [devnull]:
            os.close(fd)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def connect_ur(host: str):
    """Connect ``RTDEReceiveInterface`` and ``RTDEControlInterface`` to a UR robot that can move.

    Returns
    -------
    (RTDEControlInterface, RTDEReceiveInterface)

    Raises
    ------
    RobocodrawError
        Unreachable robot, not in remote control, protective or emergency stop, not running.
    """
    rtde_control, rtde_receive = import_rtde()
    try:
        with _quiet_native_output():
            recv = rtde_receive.RTDEReceiveInterface(host)
    except RuntimeError as exc:
        raise RobocodrawError(f"cannot reach the UR robot at {host} ({_one_line(exc)}): "
                              "check the address, the network and that the controller is on") from None
    try:
        if recv.isEmergencyStopped():
            raise RobocodrawError(f"the UR robot at {host} is emergency-stopped: release the stop and restart it on the pendant")
        if recv.isProtectiveStopped():
            raise RobocodrawError(f"the UR robot at {host} is in a protective stop: clear it on the pendant, then resume")
        mode = recv.getRobotMode()
        if mode != 7:  # ROBOT_MODE_RUNNING
            raise RobocodrawError(f"the UR robot at {host} is not running (robot mode {mode}): power it on and release the brakes")
        try:
            with _quiet_native_output():
                ctrl = rtde_control.RTDEControlInterface(host)
        except RuntimeError as exc:
            raise RobocodrawError(
                f"cannot take control of the UR robot at {host} ({_one_line(exc)}): on an e-Series robot switch the pendant to Remote Control"
            ) from None
    except RobocodrawError:
        with contextlib.suppress(Exception):
            recv.disconnect()
        raise
    return ctrl, recv


class URBackend:
    """A real UR robot through ``ur-rtde``: the whole program as one asynchronous path.

    The ur-rtde watchdog is on while the path runs (:data:`WATCHDOG_HZ`): if this process
    dies or the link drops, the controller stops the arm.

    Parameters
    ----------
    host : str
        Robot address.
    lift_m : float
        How far to lift the pen after a stop.
    poll_s : float
        Progress polling period.
    halt : threading.Event, optional
        Set from another thread to stop the run (:class:`RobotFault`; the caller then calls :meth:`stop`).
    """

    name = "ur"

    def __init__(self, host: str, lift_m: float = 0.015, poll_s: float = 0.05, halt: threading.Event | None = None) -> None:
        self.host, self.lift_m, self.poll_s = host, lift_m, poll_s
        self.halt = halt or threading.Event()
        self.ctrl = self.recv = None
        self.board = None

    def connect(self) -> None:
        """Connect both interfaces and check the robot can move (see :func:`connect_ur`)."""
        self.ctrl, self.recv = connect_ur(self.host)

    def execute(self, program: Program, stroke_done: StrokeDone) -> None:
        """Send the path asynchronously and report strokes as the controller's progress passes them."""
        self.board = program.board
        path = rtde_path(program)
        last_entry = {stroke: j + 1 for stroke, j in program.stroke_ends().items()}  # entry 0 is the start move
        pending = sorted(last_entry)
        try:
            self.ctrl.setWatchdog(WATCHDOG_HZ)
            if not self.ctrl.movePath(path, True):
                raise RobotFault("the controller refused the path")
            started, sent = False, time.monotonic()
            while True:
                self.ctrl.kickWatchdog()
                status = self.ctrl.getAsyncOperationProgressEx()
                self._check_motion()
                running = status.isAsyncOperationRunning()
                if running:
                    started = True
                    progress = status.progress()
                    while pending and progress > last_entry[pending[0]]:
                        stroke_done(pending.pop(0))
                elif started or time.monotonic() - sent > START_TIMEOUT_S:
                    break
                time.sleep(self.poll_s)
            self._check_motion()
        except RuntimeError as exc:
            raise RobotFault(f"lost connection to the robot ({_one_line(exc)})") from None
        if pending:  # the move back home follows the last stroke, so a complete run reports every stroke
            raise RobotFault(f"the robot program ended before stroke {pending[0]} was finished (stopped on the pendant?)")

    def _check_motion(self) -> None:
        if self.halt.is_set():
            raise RobotFault(HALTED)
        if not (self.ctrl.isConnected() and self.recv.isConnected()):
            raise RobotFault("lost connection to the robot")
        if self.recv.isEmergencyStopped():
            raise RobotFault("emergency stop")
        if self.recv.isProtectiveStopped():
            raise RobotFault("protective stop")

    def stop(self) -> None:
        """``stopL``, then lift the pen along the board normal when the arm can still move."""
        if self.ctrl is None:
            return
        try:
            self.ctrl.stopL(2.0)
            if self.recv.isProtectiveStopped() or self.recv.isEmergencyStopped() or self.board is None:
                return
            pose = np.asarray(self.recv.getActualTCPPose(), dtype=float)
            pose[:3] += self.board.rotation[:, 2] * self.lift_m
            self.ctrl.moveL(list(pose), 0.05, 0.5)
        except Exception:  # noqa: BLE001 - best effort after a fault; the job file records progress  # nosec B110
            pass

    def close(self) -> None:
        """Stop the control script and disconnect."""
        for iface, finish in ((self.ctrl, "stopScript"), (self.ctrl, "disconnect"), (self.recv, "disconnect")):
            if iface is not None:
                with contextlib.suppress(Exception):
                    getattr(iface, finish)()
        self.ctrl = self.recv = None


def parse_robot(spec: str, motion: MotionModel, speed: float = 1.0, lift_m: float = 0.015, halt: threading.Event | None = None,
                baud: int = 115200, home: bool = False, unlock: bool = False, schedule: FaultSchedule | None = None):
    """The backend named by ``--robot`` (see :func:`robot_kind`); ``baud``, ``home`` and ``unlock`` are GRBL's.

    ``halt``, set from another thread, stops a run on the simulator, the UR robot or the plotter;
    ``schedule`` injects faults into the simulator (other backends have real ones).

    Raises
    ------
    RobocodrawError
        For an unknown spelling.
    """
    kind, arg = robot_kind(spec)
    if kind is RobotKind.SIM:
        return SimBackend(motion, speed, lift_m=lift_m, halt=halt, schedule=schedule)
    if kind is RobotKind.URSCRIPT:
        return URScriptBackend(arg)
    if kind is RobotKind.UR:
        return URBackend(arg, lift_m, halt=halt)
    from robocodraw.robot.grbl import GrblBackend

    return GrblBackend(arg, baud, home, unlock, halt=halt)
