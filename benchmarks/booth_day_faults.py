"""The exhibition day's faults (``benchmarks/booth_day.py``): their seeded schedule, a kill in the middle of a write, and what became of each."""

from __future__ import annotations

import ctypes
import json
import os
import random
import select
import signal
import struct
import time
from dataclasses import dataclass, field
from pathlib import Path

KILLS = 10
KILLS_WHILE_WRITING = 2
DISCONNECTS = 5
ALARMS = 3
#: Robot faults fall before this share of the day: one due while its robot is idle comes at that
#: robot's next drawing, and late in the day there may be none (the fifth disconnect never came).
ROBOT_FAULTS_BY = 0.75
#: No robot fault is scheduled this close to a kill (seconds before, after): a restart drops the faults it missed.
KILL_GUARD_S = (3.0, 20.0)
WRITE_WAIT_S = 10.0  # how long a kill waits for the server to start writing queue.json
IN_CREATE = 0x100
QUEUE_TEMPORARY = ".queue.json."
RESTARTED = "(came back stopped after a restart)"


def left_temporaries(runs: Path) -> list[Path]:
    """Temporary files of ``queue.json`` in the runs folder: a write was cut short."""
    return list(runs.glob(f"{QUEUE_TEMPORARY}*.tmp"))


def kill_while_writing(pid: int, runs: Path) -> bool:
    """``kill -9`` ``pid`` the moment it creates a temporary file of ``queue.json`` (inotify); False if it wrote none in time."""
    libc = ctypes.CDLL(None, use_errno=True)
    fd = libc.inotify_init()
    if fd < 0:
        return False
    try:
        if libc.inotify_add_watch(fd, str(runs).encode(), IN_CREATE) < 0:
            return False
        end = time.monotonic() + WRITE_WAIT_S
        while time.monotonic() < end:
            if not select.select([fd], [], [], max(0.0, end - time.monotonic()))[0]:
                break
            data, offset = os.read(fd, 4096), 0
            while offset < len(data):
                _, _, _, length = struct.unpack_from("iIII", data, offset)
                name = data[offset + 16: offset + 16 + length].rstrip(b"\0").decode(errors="replace")
                offset += 16 + length
                if name.startswith(QUEUE_TEMPORARY):
                    os.kill(pid, signal.SIGKILL)
                    return True
        return False
    finally:
        os.close(fd)


@dataclass
class FaultPlan:
    """The day's faults, in seconds from the start of the day: kills, the full disk, the robots' disconnects and alarms."""

    kills: list[tuple[float, bool]]  # (when, while writing)
    robot_faults: list[tuple[int, float, str]]  # (robot, when, FaultKind value)
    full: tuple[float, float] | None  # (from, to)
    torn: int = 0  # kills that left a temporary file behind
    extra: dict = field(default_factory=dict)

    @classmethod
    def seeded(cls, rng: random.Random, day_s: float, robots: int, full_disk: bool) -> FaultPlan:
        kills = sorted(rng.uniform(0.05 * day_s, 0.95 * day_s) for _ in range(KILLS))
        writing = set(rng.sample(range(KILLS), KILLS_WHILE_WRITING))
        faults: list[tuple[int, float, str]] = []
        for kind in ["connection"] * DISCONNECTS + ["protective_stop"] * ALARMS:
            while True:  # by three quarters of the day: a fault due while its robot is idle waits for its next drawing
                at = rng.uniform(0.05 * day_s, ROBOT_FAULTS_BY * day_s)
                if all(not (k - KILL_GUARD_S[0] < at < k + KILL_GUARD_S[1]) for k in kills):
                    break
            faults.append((rng.randrange(robots), at, kind))
        start = rng.uniform(0.2, 0.6) * day_s
        return cls([(k, i in writing) for i, k in enumerate(kills)], sorted(faults, key=lambda f: f[1]),
                   (start, start + day_s / 8) if full_disk else None)

    @property
    def writing_kills(self) -> int:
        return sum(w for _, w in self.kills)

    def write(self, path: Path, begin: float, stops: set[tuple[str, int]]) -> None:
        """The robots' faults not raised yet (``stops``: the operator's sightings) at wall-clock times (``begin`` the
        day's start), for the server to read at its next start: a fault due while the server was down comes at the
        robot's next drawing."""
        left = list(self.robot_faults)
        for robot, kind in sorted((int(s.split()[1]), "connection" if "lost connection" in s else "protective_stop")
                                  for s, _ in stops if s.startswith("Robot ")):
            raised = next((f for f in left if f[0] == robot and f[2] == kind), None)
            if raised is not None:
                left.remove(raised)
        path.write_text(json.dumps([[robot, begin + at, kind] for robot, at, kind in left]))

    def host_events(self) -> list[tuple[float, str]]:
        events = [(at, "kill-writing" if writing else "kill") for at, writing in self.kills]
        if self.full is not None:
            events += [(self.full[0], "fill"), (self.full[1], "free")]
        return events

    def per_fault(self, stops: set[tuple[str, int]], resumed: set[int], done: dict[int, bool], refused: dict[str, int]) -> list[str]:
        """Rows of the fault table: ``stops`` are the operator's (sentence, visit number) sightings of stopped robots."""
        def row(name: str, scheduled: int, words: str) -> str:
            seen = sorted({(s, n) for s, n in stops if words in s})
            numbers = {n for _, n in seen if n is not None}
            example = f"“{seen[0][0]}”" if seen else "–"
            return (f"| {name} | {scheduled} | {len(seen) if words != RESTARTED else scheduled} | {len(numbers)}: "
                    f"{len(numbers & resumed)} / {sum(done.get(n, False) for n in numbers)} | {example} |")

        full = sum(n for reason, n in refused.items() if reason.startswith("507"))
        sentence = next((reason[4:] for reason in refused if reason.startswith("507")), "–")
        return [row("server killed (`kill -9`), restarted", KILLS, RESTARTED),
                row("robot disconnected", DISCONNECTS, "lost connection"),
                row("robot alarm (protective stop)", ALARMS, "protective stop"),
                f"| disk full (one simulated hour) | {1 if self.full else 0} | {full} uploads refused | those accepted drawn on | "
                f"“{sentence}” |"]
