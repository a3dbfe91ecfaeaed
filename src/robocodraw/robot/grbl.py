"""Live GRBL streaming over a serial port (pyserial), with character-counting flow control.

GRBL's serial receive buffer holds 127 characters. The host keeps the length of every line sent
but not yet answered; it sends the next line only when the sum, with the new line, stays within
127 (GRBL's "character counting" protocol), so the buffer never overflows and the planner never
starves. GRBL answers every line with ``ok`` or ``error:N``; ``ALARM:N`` reports a stop; the
real-time commands ``?`` (status report ``<Idle|MPos:x,y,z|...>``), ``!`` (feed hold), ``~``
(cycle start) and Ctrl-X (soft reset) act at once, outside the buffer.

A stroke is finished when GRBL answers its last line, the dwell after the pen lift: GRBL answers a
``G4`` only after every earlier move is done.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections import deque
from collections.abc import Callable

from robocodraw.errors import RobocodrawError
from robocodraw.robot.plotter import PlotterProgram
from robocodraw.robot.spec import HALTED, RobotFault, StrokeDone

#: Characters of GRBL's serial receive buffer that a host may fill (the ring buffer holds 128).
RX_BUFFER_CHARS = 127
SOFT_RESET = b"\x18"
DEFAULT_BAUD = 115200

#: GRBL 1.1 error and alarm codes (from GRBL's documentation), for one-line messages.
ERRORS = {
    1: "a G-code word has no letter", 2: "a number is missing or malformed", 3: "unknown '$' command",
    8: "'$' command only allowed when idle", 9: "G-code locked out during an alarm or jog", 15: "jog target beyond the machine's travel",
    16: "invalid jog command", 20: "unsupported or invalid G-code command", 22: "feed rate not set",
    24: "two G-code commands that both need the XYZ axis words", 33: "invalid motion target",
}
ALARMS = {
    1: "hard limit triggered", 2: "soft limit: the target is beyond the machine's travel",
    3: "reset while in motion (position lost: home the machine)",
    4: "probe fail", 5: "probe fail", 6: "homing fail: reset during homing", 7: "homing fail: door opened during homing",
    8: "homing fail: could not clear the limit switch", 9: "homing fail: limit switch not found",
}


class GrblBackend:
    """A GRBL controller on a serial port, streaming a :class:`~robocodraw.robot.plotter.PlotterProgram`.

    Parameters
    ----------
    port : str
        Serial device (``/dev/ttyUSB0``, ``/dev/ttyACM0``, ``COM3``).
    baud : int
        Baud rate (GRBL 1.1: 115200).
    home, unlock : bool
        Home the machine (``$H``) on connect, or unlock an alarm (``$X``) after checking the head's position.
    poll_s : float
        Period of the ``?`` status polls.
    link_timeout_s : float
        A controller that answers nothing (not even a status report) this long is lost.
    halt : threading.Event, optional
        Set from another thread to stop the run (:class:`RobotFault`; the caller then calls :meth:`stop`).

    Attributes
    ----------
    pen_change : callable or None
        ``pen_change(layer_name) -> bool`` before each new layer, once the machine is idle:
        True continues, False stops the run (resumable). None draws every layer without a pause.
    ask : callable or None
        ``ask(question) -> bool`` after Ctrl-C: the plotter is in a feed hold; True resumes (``~``),
        False stops. None stops at once.
    status : str
        The last status report.
    max_in_flight : int
        The most characters that were sent but not yet answered (never above :data:`RX_BUFFER_CHARS`).
    """

    name = "grbl"

    def __init__(self, port: str, baud: int = DEFAULT_BAUD, home: bool = False, unlock: bool = False,
                 poll_s: float = 0.2, link_timeout_s: float = 5.0, open_timeout_s: float = 3.0,
                 halt: threading.Event | None = None) -> None:
        self.port, self.baud, self.home, self.unlock = port, baud, home, unlock
        self.halt = halt or threading.Event()
        self.poll_s, self.link_timeout_s, self.open_timeout_s = poll_s, link_timeout_s, open_timeout_s
        self.pen_change: Callable[[str], bool] | None = None
        self.ask: Callable[[str], bool] | None = None
        self.status = ""
        self.max_in_flight = 0
        self.serial = None
        self._pending = b""
        self._in_flight: deque[tuple[int, str, int | None]] = deque()
        self._pen_up: list[str] = []
        self._interrupted = False
        self._last_poll = self._last_heard = 0.0

    # --- connection ---------------------------------------------------------------------------

    def connect(self) -> None:
        """Open the port, reset GRBL, clear or refuse an alarm, home when asked; the machine must end idle.

        Raises
        ------
        RobocodrawError
            No such port, no GRBL answer, an alarm without ``home``/``unlock``, a failed homing.
        """
        import serial

        try:
            self.serial = serial.Serial(self.port, self.baud, timeout=0.02, write_timeout=2.0)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise RobocodrawError(f"cannot open the plotter on {self.port}: {_one_line(exc)}; check the cable and the port") from None
        try:
            self._write(SOFT_RESET)
            if not self._wait_for(lambda line: line.startswith("Grbl"), self.open_timeout_s):
                raise RobocodrawError(f"no GRBL answer on {self.port} at {self.baud} baud: is it a GRBL controller, and is the `baud` rate right?")
            state = self._state()
            if state.startswith("Alarm"):
                if not (self.home or self.unlock):
                    raise RobocodrawError(f"the plotter on {self.port} is in an alarm ({self.status}): home it (`home=True`, $H), "
                                          "or check the head is at the page origin and unlock it (`unlock=True`, $X)")
                self._command("$H" if self.home else "$X", 120.0 if self.home else 5.0)
            elif self.home:
                self._command("$H", 120.0)
            if not self._state().startswith("Idle"):
                raise RobocodrawError(f"the plotter on {self.port} is not idle ({self.status}); wait for it or reset it")
        except RobotFault as exc:
            raise RobocodrawError(f"the plotter on {self.port}: {exc}") from None

    def close(self) -> None:
        """Close the port."""
        if self.serial is not None:
            with contextlib.suppress(Exception):
                self.serial.close()
        self.serial = None

    # --- drawing ------------------------------------------------------------------------------

    def execute(self, program: PlotterProgram, stroke_done: StrokeDone) -> None:
        """Stream the program's unfinished strokes, reporting each stroke as GRBL finishes it.

        Raises
        ------
        RobotFault
            An error or alarm from GRBL, a lost or silent connection, a declined pen change.
        KeyboardInterrupt
            Ctrl-C, when the operator does not continue from the feed hold.
        """
        self._pen_up = program.pen_up
        steps: list[tuple[str, int | None, str | None]] = [(line, None, None) for line in program.header]
        for k in range(program.first_stroke, program.n_strokes):
            if k in program.pen_changes:
                steps.append(("", None, program.pen_changes[k]))
            block = program.blocks[k]
            steps += [(line, None, None) for line in block[:-1]] + [(block[-1], k, None)]
        steps += [(line, None, None) for line in program.footer]
        with self._sigint_as_flag():
            self._last_heard = time.monotonic()
            for line, stroke, layer in steps:
                if layer is not None:
                    self._drain(stroke_done)
                    if self.pen_change is not None and not self._unguarded(self.pen_change, layer):
                        raise RobotFault(f"stopped at the pen change for layer {layer}")
                    continue
                self._send(line, stroke, stroke_done)
            self._drain(stroke_done)
            while not self._state(stroke_done).startswith("Idle"):
                time.sleep(self.poll_s)

    def stop(self) -> None:
        """Feed hold, then a soft reset once the head stands still (GRBL keeps its position), then lift the pen; never raises."""
        if self.serial is None:
            return
        try:
            self._write(b"!")
            deadline = time.monotonic() + 3.0
            while time.monotonic() < deadline and not self._state().startswith(("Hold:0", "Idle", "Alarm")):
                time.sleep(0.05)
            self._write(SOFT_RESET)
            self._wait_for(lambda line: line.startswith("Grbl"), 3.0)
            self._in_flight.clear()
            if not self._state().startswith("Alarm"):
                for line in self._pen_up:
                    self._command(line, 3.0)
        except Exception:  # noqa: BLE001 - best effort after a fault; the job file records progress  # nosec B110
            pass

    # --- protocol -----------------------------------------------------------------------------

    def _send(self, line: str, stroke: int | None, stroke_done: StrokeDone | None) -> None:
        size = len(line) + 1
        while sum(n for n, _, _ in self._in_flight) + size > RX_BUFFER_CHARS:
            self._poll(stroke_done)
        self._in_flight.append((size, line, stroke))
        self._write((line + "\n").encode("ascii"))
        self.max_in_flight = max(self.max_in_flight, sum(n for n, _, _ in self._in_flight))

    def _drain(self, stroke_done: StrokeDone | None) -> None:
        while self._in_flight:
            self._poll(stroke_done)

    def _command(self, line: str, timeout_s: float) -> None:
        """Send one line and wait for its answer (``$H`` may take a while)."""
        saved, self.link_timeout_s = self.link_timeout_s, max(self.link_timeout_s, timeout_s)
        try:
            self._send(line, None, None)
            self._drain(None)
        finally:
            self.link_timeout_s = saved

    def _state(self, stroke_done: StrokeDone | None = None) -> str:
        """Ask for a status report and return its state (``Idle``, ``Run``, ``Hold:0``, ``Alarm``, ...)."""
        self.status = ""
        self._write(b"?")
        self._last_poll = time.monotonic()
        deadline = time.monotonic() + self.link_timeout_s
        while not self.status:
            if time.monotonic() > deadline:
                raise RobotFault(f"the plotter on {self.port} does not answer status requests")
            for reply in self._read_lines():
                self._handle(reply, stroke_done)
        return self.status[1:].split("|")[0].rstrip(">")

    def _poll(self, stroke_done: StrokeDone | None) -> None:
        now = time.monotonic()
        if now - self._last_poll >= self.poll_s:
            self._write(b"?")
            self._last_poll = now
        replies = self._read_lines()
        if replies:
            self._last_heard = now
        elif now - self._last_heard > self.link_timeout_s:
            raise RobotFault(f"the plotter on {self.port} stopped answering (nothing for {self.link_timeout_s:g} s)")
        for reply in replies:
            self._handle(reply, stroke_done)
        if self.halt.is_set():
            raise RobotFault(HALTED)
        if self._interrupted:
            self._interrupted = False
            self._hold()

    def _handle(self, reply: str, stroke_done: StrokeDone | None) -> None:
        self._last_heard = time.monotonic()
        if reply == "ok":
            if self._in_flight:
                _, _, stroke = self._in_flight.popleft()
                if stroke is not None and stroke_done is not None:
                    stroke_done(stroke)
        elif reply.startswith("error:"):
            line = self._in_flight.popleft()[1] if self._in_flight else "?"
            code = _code(reply)
            raise RobotFault(f"GRBL {reply} ({ERRORS.get(code, 'see the GRBL error codes')}) on line '{line}'")
        elif reply.startswith("ALARM:"):
            code = _code(reply)
            raise RobotFault(f"GRBL {reply} ({ALARMS.get(code, 'see the GRBL alarm codes')})")
        elif reply.startswith("<"):
            self.status = reply
        elif reply.startswith("Grbl") and self._in_flight:
            raise RobotFault("the controller reset itself (power, cable or its reset button?)")

    def _hold(self) -> None:
        """Ctrl-C: feed hold; resume when the operator says so, else stop."""
        self._write(b"!")
        if self.ask is not None and self._unguarded(self.ask, "Feed hold: the plotter is paused. Continue drawing?"):
            self._write(b"~")
            self._last_heard = time.monotonic()
            return
        raise KeyboardInterrupt

    # --- serial port --------------------------------------------------------------------------

    def _write(self, data: bytes) -> None:
        try:
            self.serial.write(data)
        except Exception as exc:  # noqa: BLE001 - pyserial raises SerialException, OSError, termios.error
            raise RobotFault(f"lost connection to the plotter on {self.port} ({_one_line(exc)})") from None

    def _read_lines(self) -> list[str]:
        try:
            waiting = self.serial.in_waiting
            chunk = self.serial.read(waiting or 1)
        except Exception as exc:  # noqa: BLE001
            raise RobotFault(f"lost connection to the plotter on {self.port} ({_one_line(exc)})") from None
        self._pending += chunk
        *lines, self._pending = self._pending.split(b"\n")
        return [text for text in (line.decode("ascii", "replace").strip() for line in lines) if text]

    def _wait_for(self, match: Callable[[str], bool], timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for reply in self._read_lines():
                if match(reply):
                    return True
        return False

    @contextlib.contextmanager
    def _sigint_as_flag(self):
        """While streaming, Ctrl-C sets a flag that the stream loop answers with a feed hold."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return

        def flag(signum, frame) -> None:
            self._interrupted = True

        previous = signal.signal(signal.SIGINT, flag)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, previous)

    def _unguarded(self, ask: Callable[[str], bool], text: str) -> bool:
        """Ask the operator with Ctrl-C acting normally again."""
        if threading.current_thread() is not threading.main_thread():
            return ask(text)
        previous = signal.signal(signal.SIGINT, signal.default_int_handler)
        try:
            return ask(text)
        finally:
            signal.signal(signal.SIGINT, previous)


def _code(reply: str) -> int:
    try:
        return int(reply.split(":", 1)[1])
    except ValueError:
        return -1


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__
