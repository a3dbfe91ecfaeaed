"""A GRBL 1.1 controller simulated on a pseudo-terminal, written from GRBL's documented protocol.

What it does, as GRBL does:
- a 127-character serial receive buffer (characters beyond it are lost: ``overflowed`` records it);
- every line answered with ``ok`` once executed (motion: once it is in the 16-block planner),
  ``error:N`` for what it cannot parse, ``error:9`` for G-code during an alarm;
- ``G4`` and spindle commands (``M3``/``M5``) wait for the planner to empty first;
- soft limits: a target beyond the machine's travel raises ``ALARM:2``;
- real-time commands outside the buffer: ``?`` (``<Idle|MPos:x,y,z|FS:f,s>``), ``!`` (feed hold),
  ``~`` (cycle start), Ctrl-X (soft reset: ``ALARM:3`` when reset in motion, then the banner);
- ``$H`` (homing: to the origin) and ``$X`` (unlock);
- a pulled cable: :meth:`unplug` closes the terminal (``unplug_in_stroke`` does it mid-stroke).

It records the machine position, the pen (a servo: down after ``M3`` with S > 0; or a Z axis: down at Z <= 0), and every
pen-down polyline, in millimetres.
"""

from __future__ import annotations

import os
import pty
import re
import select
import threading
import time
import tty
from collections import deque

BANNER = b"\r\nGrbl 1.1h ['$' for help]\r\n"
RX_SIZE = 127
PLANNER_BLOCKS = 16
WORD = re.compile(r"([A-Z])([-+]?(?:\d+\.?\d*|\.\d+))")


class GrblSimulator:
    """A simulated GRBL controller; ``path`` is the serial device to open.

    Parameters
    ----------
    travel_mm : (float, float)
        Machine travel; soft limits beyond it.
    alarm : bool
        Start in the alarm state (homing required).
    time_scale : float
        Simulated seconds per real second of motion (1000: a thousand times faster).
    unplug_in_stroke : int, optional
        Pull the cable while the pen draws this pen-down polyline (0-based, this session).
    servo : bool
        The pen is a servo on the spindle output (``M3 S..`` down, ``M5`` up); else a Z axis (down at Z <= 0).
    """

    def __init__(self, travel_mm=(300.0, 300.0), alarm: bool = False, time_scale: float = 2000.0,
                 unplug_in_stroke: int | None = None, servo: bool = True) -> None:
        self.servo = servo
        self.master, self.slave = pty.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)
        self.travel = travel_mm
        self.state = "Alarm" if alarm else "Idle"
        self.time_scale = time_scale
        self.unplug_in_stroke = unplug_in_stroke
        self.position = [0.0, 0.0, 0.0]
        self.pen_down = False
        self.spindle = 0.0
        self.feed = 0.0
        self.polylines: list[list[tuple[float, float]]] = []
        self.lines: list[str] = []  # every line executed
        self.rx = bytearray()
        self.max_rx = 0
        self.overflowed = False
        self.planner: deque = deque()
        self.block_left = 0.0
        self.held = False
        self.plugged = True
        self.resets = 0
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    # --- control -------------------------------------------------------------------------------

    def unplug(self) -> None:
        """Pull the cable: the terminal closes, the host's reads and writes fail."""
        if self.plugged:
            self.plugged = False
            self._stop = True
            os.close(self.master)

    def close(self) -> None:
        """Stop the simulator and close the terminal."""
        self._stop = True
        self._thread.join(2)
        if self.plugged:
            self.plugged = False
            os.close(self.master)
        os.close(self.slave)

    # --- the controller's main loop --------------------------------------------------------------

    def _run(self) -> None:
        current: bytes | None = None
        last = time.monotonic()
        while not self._stop:
            try:
                ready, _, _ = select.select([self.master], [], [], 0.0005)
                if ready:
                    self._receive(os.read(self.master, 256))
            except OSError:
                return
            now = time.monotonic()
            self._advance((now - last) * self.time_scale)
            last = now
            if current is None and b"\n" in self.rx:
                end = self.rx.index(b"\n")
                current = bytes(self.rx[: end + 1])
                del self.rx[: end + 1]
            if current is not None and self._execute(current.decode().strip()):
                current = None
            if self._stop:
                return

    def _send(self, data: bytes) -> None:
        if self.plugged:
            try:
                os.write(self.master, data)
            except OSError:
                pass

    def _receive(self, data: bytes) -> None:
        for byte in data:
            char = bytes([byte])
            if char == b"?":
                self._send(self._report().encode() + b"\r\n")
            elif char == b"!":  # a feed hold in Idle holds too (GRBL 1.1: Hold:0 at once)
                self.held = self.state != "Alarm"
            elif char == b"~":
                self.held = False
            elif char == b"\x18":
                self._reset()
            elif len(self.rx) >= RX_SIZE:
                self.overflowed = True
            else:
                self.rx += char
                self.max_rx = max(self.max_rx, len(self.rx))

    def _report(self) -> str:
        if self.state == "Alarm":
            state = "Alarm"
        elif self.held:
            state = "Hold:0"
        else:
            state = "Run" if self.planner else "Idle"
        x, y, z = self.position
        return f"<{state}|MPos:{x:.3f},{y:.3f},{z:.3f}|FS:{self.feed:.0f},{self.spindle:.0f}>"

    def _reset(self) -> None:
        moving = bool(self.planner) and not self.held
        self.rx.clear()
        self.planner.clear()
        self.block_left = 0.0
        self.held = False
        self.resets += 1
        if self.servo:  # a reset turns the spindle (the servo pen) off
            self._pen(False)
        self.spindle = 0.0
        if moving:
            self.state = "Alarm"
            self._send(b"ALARM:3\r\n")
        self._send(BANNER)
        if self.state == "Alarm":
            self._send(b"[MSG:'$H'|'$X' to unlock]\r\n")

    # --- lines -----------------------------------------------------------------------------------

    def _execute(self, line: str) -> bool:
        """Execute one line; False while it must wait (planner full, or a sync command)."""
        if not line:
            self._send(b"ok\r\n")
            return True
        line = line.upper().replace(" ", "")
        if line.startswith("$"):
            if line in ("$H", "$X"):
                if self.planner:
                    return False
                if line == "$H":
                    self.position = [0.0, 0.0, 0.0]
                else:
                    self._send(b"[MSG:Caution: Unlocked]\r\n")
                self.state = "Idle"
                self._send(b"ok\r\n")
            else:
                self._send(b"error:3\r\n")
            return True
        if self.state == "Alarm":
            self._send(b"error:9\r\n")
            return True
        words = WORD.findall(line)
        if "".join(f"{a}{b}" for a, b in words) != line:
            self._send(b"error:1\r\n")
            return True
        codes = {(a, float(b)) for a, b in words if a in "GM"}
        values = {a: float(b) for a, b in words if a not in "GM"}
        sync = any(a == "M" for a, _ in codes) or ("G", 4.0) in codes
        if sync and self.planner:
            return False
        motion = ("G", 0.0) in codes or ("G", 1.0) in codes
        if motion and len(self.planner) >= PLANNER_BLOCKS:
            return False
        known = {("G", 0.0), ("G", 1.0), ("G", 4.0), ("G", 21.0), ("G", 90.0), ("M", 0.0), ("M", 2.0), ("M", 3.0), ("M", 5.0)}
        if not codes <= known:
            self._send(b"error:20\r\n")
            return True
        self.lines.append(line)
        if "F" in values:
            self.feed = values["F"]
        if ("M", 3.0) in codes:
            self.spindle = values.get("S", self.spindle)
            if self.servo:
                self._pen(self.spindle > 0)
        if ("M", 5.0) in codes or ("M", 2.0) in codes:
            self.spindle = 0.0
            if self.servo:
                self._pen(False)
        if motion:
            end = list(self.planner[-1][0]) if self.planner else list(self.position)
            for i, axis in enumerate("XYZ"):
                if axis in values:
                    end[i] = values[axis]
            if not (0 <= end[0] <= self.travel[0] and 0 <= end[1] <= self.travel[1]):
                self.planner.clear()
                self.state = "Alarm"
                self._send(b"ALARM:2\r\n")
                return True
            rate = (5000.0 if ("G", 0.0) in codes else max(self.feed, 1.0)) / 60.0
            length = sum((a - b) ** 2 for a, b in zip(end, self.planner[-1][0] if self.planner else self.position)) ** 0.5
            self.planner.append((end, length / rate))
        self._send(b"ok\r\n")
        return True

    # --- motion ----------------------------------------------------------------------------------

    def _advance(self, seconds: float) -> None:
        while self.planner and not self.held and self.state != "Alarm":
            target, duration = self.planner[0]
            if self.block_left <= 0:
                self.block_left = duration
            take = min(seconds, self.block_left)
            self.block_left -= take
            seconds -= take
            if self.block_left > 1e-12:
                return
            self.planner.popleft()
            self.block_left = 0.0
            self._arrive(target)

    def _arrive(self, target) -> None:
        self.position = list(target)
        if not self.servo:  # a Z-axis pen
            self._pen(self.position[2] <= 0)
        if self.pen_down:
            self.polylines[-1].append((round(target[0], 3), round(target[1], 3)))
            stroke = len(self.polylines) - 1
            if stroke == self.unplug_in_stroke and len(self.polylines[-1]) >= 3:
                self.unplug()

    def _pen(self, down: bool) -> None:
        if down and not self.pen_down:
            self.polylines.append([(round(self.position[0], 3), round(self.position[1], 3))])
        self.pen_down = down
