"""An exhibition day at the booth: 300 visitors over a simulated 8-hour day, 3 robots, 50 open event streams, faults on a seed.

A local ``robocodraw serve`` runs with three simulated robots (at high speed) and its runs folder
on a small size-limited filesystem (a tmpfs, mounted when run as root; else an ordinary folder and
no full disk). Visitors arrive at seeded times over the day, compressed to ``--hour`` seconds per
simulated hour; some reload their page, some abandon it, some retake their photo. Fifty "browsers"
hold the visitor event stream open, a poller times the page and the state. On the fault schedule
(seeded): the server is killed with ``kill -9`` and restarted (10 times); the disk is filled for
one simulated hour (uploads refused with a reason, those accepted still drawn); after each restart
the operator resumes every robot whose drawing came back stopped. The simulators cannot lose their
connection or raise an alarm, so those faults (tests/test_booth_robots.py drives them with GRBL
controllers on pseudo-terminals) are not part of this day.

Bounded (about 6 minutes) and loopback only. Run: ``.venv/bin/python benchmarks/booth_day.py
[--visitors N] [--hour S] [--no-write]``; writes the ``booth-day`` section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import os
import random
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
from _report import free_port, git_revision, machine, publish  # noqa: E402

from robocodraw.files import read_json  # noqa: E402

SAMPLE = (ROOT / "src" / "robocodraw" / "data" / "examples" / "photo.jpg").read_bytes()
TOKEN = "booth-day-operator-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
ROBOTS = 3
SPEED = 60.0
STREAMS = 50
KILLS = 10
DISK_MB = 192


def rss_mb(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return float("nan")


class Server:
    """``robocodraw serve`` in a process of its own, killed with SIGKILL and started again on the same port and runs."""

    def __init__(self, runs: Path) -> None:
        self.runs, self.port = runs, free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.process: subprocess.Popen | None = None
        self.memory: list[list[tuple[float, float]]] = []  # per process: (seconds since its start, RSS MB) samples
        self.born = 0.0

    def start(self) -> None:
        args = [sys.executable, "-m", "robocodraw", "-q", "serve", "--port", str(self.port), "--runs", str(self.runs),
                "--speed", str(SPEED), "--token", TOKEN]
        for _ in range(ROBOTS):
            args += ["--robot", "sim"]
        self.process = subprocess.Popen(args, env=dict(os.environ, PYTHONPATH=str(ROOT / "src")),
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        end = time.monotonic() + 60
        while time.monotonic() < end:
            try:
                httpx.get(self.base + "/api/state", timeout=2).raise_for_status()
                break
            except httpx.HTTPError:
                time.sleep(0.1)
        self.born = time.monotonic()
        self.memory.append([])
        self.sample()

    def sample(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.memory[-1].append((time.monotonic() - self.born, rss_mb(self.process.pid)))

    def kill(self) -> None:
        self.sample()
        self.process.kill()
        self.process.wait(10)

    def stop(self) -> None:
        self.sample()
        self.process.terminate()
        self.process.wait(15)

    def growth(self, warm_s: float = 20.0) -> tuple[float, float, float]:
        """(seconds, warm RSS, last RSS) of the longest-lived process: RSS once warm (``warm_s`` in) and at its end."""
        lives = [m for m in self.memory if m and m[-1][0] > warm_s]
        if not lives:
            return float("nan"), float("nan"), float("nan")
        life = max(lives, key=lambda m: m[-1][0])
        warm = next(r for t, r in life if t >= warm_s)
        return life[-1][0], warm, life[-1][1]


class Day:
    """What happened to every visitor, and the page's answer times."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.accepted: dict[str, dict] = {}  # visit id -> record
        self.refused: dict[str, int] = {}  # reason -> count
        self.answers: list[float] = []
        self.retried = 0
        self.stop = threading.Event()


def visitor(server: Server, day: Day, rng: random.Random) -> None:
    """Upload (retrying while the server is down), then follow the visit as a page would, reloading or leaving."""
    behaviour = rng.choices(["stay", "reload", "abandon", "retake"], [0.7, 0.15, 0.1, 0.05])[0]
    for attempt in range(2 if behaviour == "retake" else 1):
        start, response = time.monotonic(), None
        while response is None and not day.stop.is_set():
            try:
                response = httpx.post(server.base + "/api/visits", content=SAMPLE, headers={"content-type": "image/jpeg"}, timeout=30)
            except httpx.TransportError:
                with day.lock:
                    day.retried += 1
                time.sleep(0.5)
        if response is None:
            return
        if response.status_code != 201:
            reason = f"{response.status_code} {response.json().get('error', '')}"
            with day.lock:
                day.refused[reason] = day.refused.get(reason, 0) + 1
            return
        visit = response.json()["id"]
        record = {"approved": start, "first_stroke": None, "behaviour": behaviour}
        with day.lock:
            day.accepted[visit] = record
        if behaviour == "retake" and attempt == 0:
            continue  # a second photo; the first one is drawn all the same
    deadline = time.monotonic() + 600
    while not day.stop.is_set() and time.monotonic() < deadline:
        try:
            state = httpx.get(server.base + "/api/state", params={"visit": visit}, timeout=10).json()["visit"]
        except (httpx.HTTPError, ValueError, KeyError, TypeError):
            time.sleep(0.3)
            continue
        if state and state["strokes_done"] >= 1 and record["first_stroke"] is None:
            record["first_stroke"] = time.monotonic()
        if state and state["state"] in ("done", "failed") or (behaviour == "abandon" and rng.random() < 0.05):
            return
        if behaviour == "reload" and rng.random() < 0.05:
            try:
                httpx.get(server.base + "/", timeout=10)
            except httpx.HTTPError:
                pass
        time.sleep(0.25 if record["first_stroke"] is None else 1.0)  # a page gets pushed events; this polls gently


def stream(server: Server, day: Day) -> None:
    """A browser holding the visitor event stream open, reconnecting after a restart."""
    while not day.stop.is_set():
        try:
            with httpx.stream("GET", server.base + "/api/events", timeout=httpx.Timeout(30, read=40)) as response:
                for _ in response.iter_lines():
                    if day.stop.is_set():
                        return
        except httpx.HTTPError:
            time.sleep(0.5)


def poller(server: Server, day: Day) -> None:
    last = 0.0
    while not day.stop.is_set():
        if time.monotonic() - last > 2.0:
            server.sample()
            last = time.monotonic()
        for path in ("/", "/api/state"):
            t = time.perf_counter()
            try:
                httpx.get(server.base + path, timeout=10).raise_for_status()
                with day.lock:
                    day.answers.append(time.perf_counter() - t)
            except httpx.HTTPError:
                time.sleep(0.2)
        time.sleep(0.05)


def resume_stopped(server: Server) -> int:
    """The operator resumes every robot whose drawing came back stopped after a restart; how many."""
    try:
        robots = httpx.get(server.base + "/api/operator/state", headers=AUTH, timeout=10).json()["robots"]
    except (httpx.HTTPError, ValueError, KeyError):
        return 0
    resumed = 0
    for robot in robots:
        if robot["state"] in ("stopped", "paused"):
            answer = httpx.post(server.base + f"/api/operator/resume?robot={robot['index']}", headers=AUTH, timeout=10)
            resumed += answer.status_code == 200
    return resumed


def mount_small_disk(folder: Path) -> bool:
    if os.geteuid() != 0:
        return False
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={DISK_MB}m", "tmpfs", str(folder)]).returncode == 0


def strokes_twice(job: dict) -> int:
    """Finished strokes drawn again: a run that starts before the stroke the previous run recorded as done."""
    runs, twice = job.get("runs", []), 0
    for before, after in zip(runs, runs[1:]):
        if "strokes_done" in before:
            twice += max(0, int(before["strokes_done"]) - int(after["first_stroke"]))
    return twice


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--visitors", type=int, default=300)
    parser.add_argument("--hour", type=float, default=30.0, help="Wall-clock seconds per simulated hour.")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    rng = random.Random(args.seed)
    day_s = 8 * args.hour
    folder = Path(tempfile.mkdtemp(prefix="booth-day-"))
    small = mount_small_disk(folder)
    server, day = Server(folder / "runs"), Day()
    started = time.time()
    server.start()
    arrivals = sorted(rng.uniform(0, day_s) for _ in range(args.visitors))
    kills = sorted(rng.uniform(0.05 * day_s, 0.95 * day_s) for _ in range(KILLS))
    full_from = rng.uniform(0.2, 0.6) * day_s if small else None
    helpers = [threading.Thread(target=stream, args=(server, day), daemon=True) for _ in range(STREAMS)]
    helpers.append(threading.Thread(target=poller, args=(server, day), daemon=True))
    for thread in helpers:
        thread.start()
    visitors: list[threading.Thread] = []
    resumed, filler, begin = 0, folder / "filler.bin", time.monotonic()
    events = [(t, "visitor") for t in arrivals] + [(t, "kill") for t in kills]
    if full_from is not None:
        events += [(full_from, "fill"), (full_from + args.hour, "free")]
    for at, what in sorted(events):
        time.sleep(max(0.0, begin + at - time.monotonic()))
        if what == "visitor":
            thread = threading.Thread(target=visitor, args=(server, day, random.Random(rng.random())), daemon=True)
            thread.start()
            visitors.append(thread)
        elif what == "kill":
            server.kill()
            server.start()
            resumed += resume_stopped(server)
        elif what == "fill":
            free = os.statvfs(folder).f_bavail * os.statvfs(folder).f_frsize
            with open(filler, "wb") as handle:
                handle.truncate(0)
                handle.write(b"\0" * max(0, free - 20 * 2**20))  # leave 20 MB: under the booth's 50 MB floor
        elif what == "free":
            filler.unlink(missing_ok=True)
    end = time.monotonic() + 240  # the last visitors' drawings
    while time.monotonic() < end:
        resumed += resume_stopped(server)
        try:
            snap = httpx.get(server.base + "/api/operator/state", headers=AUTH, timeout=10).json()
            if not snap["visits"]:
                break
        except (httpx.HTTPError, ValueError, KeyError):
            pass
        time.sleep(1.0)
    day.stop.set()
    for thread in visitors:
        thread.join(5)
    server.stop()
    runs = folder / "runs"
    finished, twice, resumed_runs = 0, 0, 0
    for visit in day.accepted:
        try:
            job = read_json(runs / visit / "job.json")
        except Exception:  # noqa: BLE001 - a visit never drawn has no job file
            continue
        finished += job.get("status") == "done"
        twice += strokes_twice(job)
        resumed_runs += len(job.get("runs", [])) > 1
    first = [r["first_stroke"] - r["approved"] for r in day.accepted.values() if r["first_stroke"] is not None]
    answers = np.array(day.answers) * 1000
    lost = len(day.accepted) - finished
    life_s, warm_mb, last_mb = server.growth()
    if small:
        subprocess.run(["umount", str(folder)])
    lines = ["## An exhibition day at the booth (`benchmarks/booth_day.py`)", "",
             f"Machine: {machine()}; git {git_revision()}; {time.time() - started:.0f} s. {args.visitors} visitors over a simulated "
             f"8-hour day ({args.hour:g} s a simulated hour), {ROBOTS} simulated robots at {SPEED:g}x, {STREAMS} open event streams, "
             f"seed {args.seed}; {KILLS} server kills (`kill -9`, restarted at once); "
             + (f"the runs folder on a {DISK_MB} MB tmpfs, filled for one simulated hour." if small
                else "no full disk (mounting a small tmpfs needs root)."),
             "", "| what | measured | target |", "|---|---|---|",
             f"| visitors accepted / refused / finished / lost | {len(day.accepted)} / {sum(day.refused.values())} / {finished} / {lost} | 0 lost |",
             f"| refusal reasons | {'; '.join(f'{n} × {r}' for r, n in sorted(day.refused.items())) or 'none'} | a sentence each |",
             f"| uploads retried while the server restarted | {day.retried} | – |",
             f"| drawings resumed (more than one run) / robots resumed by the operator after a restart | {resumed_runs} / {resumed} "
             "| every stopped drawing finished |",
             f"| finished strokes drawn twice | {twice} | 0 |",
             (f"| approval → first stroke, p50 / p95 | {np.percentile(first, 50):.1f} / {np.percentile(first, 95):.1f} s "
              "| p95 ≤ 2 s with 3 robots busy |") if first else "| approval → first stroke | no drawing started | – |",
             f"| page and state answers under load ({len(answers)}), p50 / p95 | {np.percentile(answers, 50):.0f} / "
             f"{np.percentile(answers, 95):.0f} ms | p95 ≤ 200 ms |",
             f"| server memory, the longest-lived of {len(server.memory)} processes ({life_s:.0f} s): warm (20 s in) → end "
             f"| {warm_mb:.0f} → {last_mb:.0f} MB | growth ≤ 100 MB |",
             "", "The approval → first-stroke times include the queue: with one compute worker and visitors arriving faster than "
             "it draws, most wait behind others; it is the figure a visitor lives through, not the pipeline's speed."]
    publish("booth-day", lines, not args.no_write)


if __name__ == "__main__":
    main()
