"""An exhibition day at the booth: 300 visitors over an 8-hour day, 3 robots, 50 open event streams, faults on a seed.

The day is compressed by one factor (``--compress``, default 80: the 8 hours in 6 minutes) for the
visitors' arrivals and the robots' speed alike, so the robots are as busy as at the stand (a
drawing takes about 30 s at real speed); the people (how long a visitor looks at the photo before
approving it) and the computer (computing a drawing) run in real time, so the compute worker is
``--compress`` times busier than at the stand: its queue is reported apart. Times come from the
server's own record of each visit (accepted, approved, computing, computed, at a robot, first
stroke): the system's latency is approval -> first stroke less the wait for a free robot and for the
compute worker, and those two waits are reported too, so no number hides a queue.

The booth runs here as ``robocodraw serve`` does (the same Booth, app and uvicorn), with three
simulated robots, its runs folder on a small tmpfs (mounted when run as root; else no full disk),
and faults on a seeded schedule: 10 server kills (``kill -9``, two of them at the moment the server
creates a temporary file of ``queue.json``, i.e. while writing it), 5 robot disconnects and 3 alarms
(protective stops) raised by the simulators at their scheduled times, and a full disk for one
simulated hour (another program's file that takes back, every half second, whatever the booth's
retention frees, so the disk stays full while it lasts). An operator thread resumes every stopped robot and notes each fault's sentence.

Bounded (about 8 minutes) and loopback only. Run: ``.venv/bin/python benchmarks/booth_day.py
[--visitors N] [--compress F] [--no-write]``; writes the ``booth-day`` section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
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
from booth_day_faults import RESTARTED, FaultPlan, kill_while_writing, left_temporaries  # noqa: E402

from robocodraw.files import read_json  # noqa: E402

SAMPLE = (ROOT / "src" / "robocodraw" / "data" / "examples" / "photo.jpg").read_bytes()
TOKEN = "booth-day-operator-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
ROBOTS = 3
STREAMS = 50
DAY_H = 8.0
DISK_MB = 192
LOOK_S = (2.0, 6.0)  # how long a visitor looks at the photo before approving it (real time)
DRAIN_S = 150.0  # after the last arrival, the time the last drawings get (at most)
BUDGET_S = 570.0  # the whole benchmark ends by then (restarts on a loaded machine may delay the day)
START_S = 90.0  # the longest a server start may take
START_UP_S = 15.0  # the day begins this long after the first start


def rss_mb(pid: int) -> float:
    """Resident memory of ``pid`` and its children (the compute workers), MB."""
    total, pids = 0.0, [pid]
    try:
        for task in Path(f"/proc/{pid}/task").iterdir():
            pids += [int(c) for c in (task / "children").read_text().split()]
        for one in pids:
            for line in Path(f"/proc/{one}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1]) / 1024
    except OSError:
        return float("nan")
    return total


def serve(port: int, runs: Path, speed: float, faults: Path) -> None:
    """The booth as ``robocodraw serve`` runs it, with the simulators' scheduled faults (those not raised yet)."""
    import uvicorn

    from robocodraw.booth import Booth, BoothConfig
    from robocodraw.booth.app import create_app
    from robocodraw.robot.backends import FaultKind, TimedFault

    plan = tuple((int(r), TimedFault(float(at), FaultKind(kind))) for r, at, kind in json.loads(faults.read_text()))
    config = BoothConfig(runs=runs, robots=("sim",) * ROBOTS, speed=speed, faults=plan)
    app = create_app(Booth(config), TOKEN, allowed_hosts=["127.0.0.1", "localhost"])
    uvicorn.run(app, host="127.0.0.1", port=port, log_level="warning", timeout_graceful_shutdown=2)


class Server:
    """The booth in a process of its own, killed with SIGKILL and started again on the same port and runs."""

    def __init__(self, runs: Path, speed: float, faults: Path) -> None:
        self.runs, self.port, self.speed, self.faults = runs, free_port(), speed, faults
        self.base = f"http://127.0.0.1:{self.port}"
        self.process: subprocess.Popen | None = None
        self.memory: list[list[tuple[float, float]]] = []  # per process: (seconds since its start, RSS MB) samples
        self.born = 0.0
        self.kills: list[tuple[float, float]] = []  # (killed, answering again), time.time()
        self.log = Path(tempfile.gettempdir()) / f"booth-day-server-{self.port}.log"

    def start(self) -> None:
        args = [sys.executable, __file__, "--serve", str(self.port), "--runs", str(self.runs), "--speed", str(self.speed),
                "--faults", str(self.faults)]
        with open(self.log, "a") as log:  # the server's warnings and errors, for the report
            self.process = subprocess.Popen(args, env=dict(os.environ, PYTHONPATH=str(ROOT / "src")), stdout=log, stderr=log)
        end = time.monotonic() + START_S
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

    def kill(self, while_writing: bool, before_restart=lambda: None) -> bool:
        """``kill -9`` (at the creation of a queue.json temporary when ``while_writing``) and restart; whether a
        temporary file was left behind (the kill came in the middle of a write)."""
        self.sample()
        killed = time.time()
        if not (while_writing and kill_while_writing(self.process.pid, self.runs)):
            self.process.kill()
        self.process.wait(10)
        torn = bool(left_temporaries(self.runs))
        before_restart()
        self.start()
        self.kills.append((killed, time.time()))
        return torn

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
    """What happened to every visitor, the page's answer times and what the operator saw."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.accepted: dict[str, dict] = {}  # visit id -> {"number", "times", ...}
        self.refused: dict[str, int] = {}  # reason -> count
        self.answers: list[float] = []
        self.retried = 0
        self.proposals_lost = 0  # approvals of a proposal the server no longer had (a restart): sent again
        self.stops: set[tuple[str, int]] = set()  # (operator's sentence, visit number) of each stopped robot seen
        self.resumed: set[int] = set()  # visit numbers the operator resumed
        self.stop = threading.Event()
        self.filling = threading.Event()  # the injected full disk is scheduled now
        self.disk_full = threading.Event()  # the injected full disk is on (until its file is deleted)
        self.full_outside = 0  # "disk is full" refusals while the injected full disk was off


def post(server: Server, day: Day, path: str, body: bytes | None = None) -> httpx.Response | None:
    """A visitor's request, tried again while the server restarts; None once the day is over."""
    while not day.stop.is_set():
        try:
            if body is None:
                return httpx.request("DELETE" if path.startswith("DELETE ") else "POST", server.base + path.removeprefix("DELETE "), timeout=30)
            return httpx.post(server.base + path, content=body, headers={"content-type": "image/jpeg"}, timeout=30)
        except httpx.TransportError:
            with day.lock:
                day.retried += 1
            time.sleep(0.5)
    return None


def refuse(day: Day, response: httpx.Response) -> None:
    reason = f"{response.status_code} {response.json().get('error', '')}"
    with day.lock:
        day.refused[reason] = day.refused.get(reason, 0) + 1
        day.full_outside += response.status_code == 507 and not day.disk_full.is_set()


def take_photo(server: Server, day: Day, rng: random.Random, retakes: int) -> tuple[str, int] | None:
    """Propose a photo, look at it (retaking it ``retakes`` times), approve it: the visit's (id, number), or None."""
    for attempt in range(retakes + 1):
        response = post(server, day, "/api/visits?approved=false", SAMPLE)
        if response is None:
            return None
        if response.status_code != 201:
            refuse(day, response)
            return None
        proposal = response.json()
        time.sleep(rng.uniform(*LOOK_S))
        if attempt < retakes:
            post(server, day, f"DELETE /api/visits/{proposal['id']}")
    answer = post(server, day, f"/api/visits/{proposal['id']}/approve")
    if answer is not None and answer.status_code == 404:  # the server restarted and lost the proposal: sent approved, as the page does
        with day.lock:
            day.proposals_lost += 1
        answer = post(server, day, "/api/visits", SAMPLE)
        if answer is not None and answer.status_code != 201:
            refuse(day, answer)
            return None
    if answer is None or answer.status_code not in (200, 201):
        return None
    return answer.json()["id"], answer.json()["number"]


def visitor(server: Server, day: Day, rng: random.Random) -> None:
    """A visitor: photo, then follow the visit as a page would, reloading or leaving."""
    behaviour = rng.choices(["stay", "reload", "abandon", "retake", "leave"], [0.65, 0.15, 0.1, 0.05, 0.05])[0]
    if behaviour == "leave":  # takes a photo and walks away before approving it: the proposal expires
        response = post(server, day, "/api/visits?approved=false", SAMPLE)
        if response is not None and response.status_code != 201:
            refuse(day, response)
        return
    taken = take_photo(server, day, rng, 1 if behaviour == "retake" else 0)
    if taken is None:
        return
    visit, number = taken
    record = {"number": number, "times": {}, "behaviour": behaviour}
    with day.lock:
        day.accepted[visit] = record
    while not day.stop.is_set():
        try:
            state = httpx.get(server.base + "/api/state", params={"visit": visit}, timeout=10).json()["visit"]
        except (httpx.HTTPError, ValueError, KeyError, TypeError):
            time.sleep(0.5)
            continue
        if state:
            record["times"] = state["times"]
        if state and state["state"] in ("done", "failed") or (behaviour == "abandon" and rng.random() < 0.05):
            return
        if behaviour == "reload" and rng.random() < 0.05:
            try:
                httpx.get(server.base + "/", timeout=10)
            except httpx.HTTPError:
                pass
        time.sleep(1.0)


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


def poller(base: str, stop, answers) -> None:
    """Times the page and the state while the streams are open, in a process of its own (so that the benchmark's
    own threads do not slow its clock); sends the answer times over the pipe ``answers`` at the end."""
    times: list[float] = []
    with httpx.Client(timeout=10) as client:
        while not stop.is_set():
            for path in ("/", "/api/state"):
                t = time.perf_counter()
                try:
                    client.get(base + path).raise_for_status()
                    times.append(time.perf_counter() - t)
                except httpx.HTTPError:
                    time.sleep(0.2)
            time.sleep(0.05)
    answers.send(times)


def sampler(server: Server, day: Day) -> None:
    """Samples the server's memory every 2 s."""
    while not day.stop.wait(2.0):
        server.sample()


def operator(server: Server, day: Day) -> None:
    """The operator: notes each robot's fault sentence and resumes every robot whose drawing stopped."""
    while not day.stop.is_set():
        try:
            robots = httpx.get(server.base + "/api/operator/state", headers=AUTH, timeout=10).json()["robots"]
            for robot in robots:
                if robot["state"] not in ("stopped", "paused"):
                    continue
                with day.lock:
                    day.stops.add((robot["fault"] or RESTARTED, robot["drawing"]))
                answer = httpx.post(server.base + f"/api/operator/resume?robot={robot['index']}", headers=AUTH, timeout=10)
                if answer.status_code == 200:
                    with day.lock:
                        day.resumed.add(robot["drawing"])
        except (httpx.HTTPError, ValueError, KeyError):
            pass
        time.sleep(0.3)


def strokes_twice(job: dict) -> int:
    """Finished strokes drawn again: a run that starts before the stroke the previous run recorded as done."""
    runs, twice = job.get("runs", []), 0
    for before, after in zip(runs, runs[1:]):
        if "strokes_done" in before:
            twice += max(0, int(before["strokes_done"]) - int(after["first_stroke"]))
    return twice


def mount_small_disk(folder: Path) -> bool:
    if os.geteuid() != 0:
        return False
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={DISK_MB}m", "tmpfs", str(folder)]).returncode == 0


def run_day(args: argparse.Namespace, folder: Path, small: bool) -> tuple[Server, Day, FaultPlan]:
    """The day itself: arrivals, kills, the full disk; the simulators raise their own faults."""
    rng = random.Random(args.seed)
    day_s = DAY_H * 3600 / args.compress
    plan = FaultPlan.seeded(rng, day_s, ROBOTS, small)
    begin = time.time() + START_UP_S  # the day starts once the first server answers
    server, day = Server(folder / "runs", args.compress, folder / "faults.json"), Day()
    plan.write(server.faults, begin, set())  # the simulators' faults at the day's clock (the server reads them at each start)
    fork = multiprocessing.get_context("fork")  # before any thread of this process
    polling, (answers, sent) = fork.Event(), fork.Pipe(duplex=False)
    timer = fork.Process(target=poller, args=(server.base, polling, sent), daemon=True)
    server.start()
    timer.start()
    helpers = [threading.Thread(target=stream, args=(server, day), daemon=True) for _ in range(STREAMS)]
    helpers += [threading.Thread(target=sampler, args=(server, day), daemon=True),
                threading.Thread(target=operator, args=(server, day), daemon=True)]
    for thread in helpers:
        thread.start()
    arrivals = sorted(rng.uniform(0, day_s) for _ in range(args.visitors))
    events = [(t, "visitor") for t in arrivals] + [(t, what) for t, what in plan.host_events()]
    filler = folder / "filler.bin"
    for at, what in sorted(events):
        time.sleep(max(0.0, begin + at - time.time()))
        if what == "visitor":
            threading.Thread(target=visitor, args=(server, day, random.Random(rng.random())), daemon=True).start()
        elif what in ("kill", "kill-writing"):
            plan.torn += server.kill(what == "kill-writing", lambda: plan.write(server.faults, begin, day.stops))
        elif what == "fill":
            day.filling.set()
            day.disk_full.set()
            threading.Thread(target=fill_disk, args=(filler, day), daemon=True).start()
        elif what == "free":
            day.filling.clear()
    drain(server, day, args.started + BUDGET_S)
    polling.set()
    day.answers = answers.recv()
    timer.join(10)
    day.stop.set()
    server.stop()
    return server, day, plan


def fill_disk(filler: Path, day: Day) -> None:
    """Another program fills the disk while ``day.filling`` is set: 20 MB left (under the booth's 50 MB floor), taken
    again every half second from what the booth frees; the file is deleted at the end."""
    with open(filler, "ab") as handle:
        while day.filling.is_set() and not day.stop.is_set():
            stat = os.statvfs(filler.parent)
            handle.write(b"\0" * max(0, stat.f_bavail * stat.f_frsize - 20 * 2**20))
            handle.flush()
            time.sleep(0.5)
    filler.unlink(missing_ok=True)
    day.disk_full.clear()


def drain(server: Server, day: Day, deadline: float) -> None:
    """Wait for the last drawings (at most :data:`DRAIN_S`, and not past ``deadline``, a ``time.time()``)."""
    end = min(time.time() + DRAIN_S, deadline)
    while time.time() < end:
        try:
            snap = httpx.get(server.base + "/api/operator/state", headers=AUTH, timeout=10).json()
            if not [v for v in snap["visits"] if v["approved"]]:
                break
        except (httpx.HTTPError, ValueError, KeyError):
            pass
        time.sleep(1.0)


def percentiles(values: list[float]) -> str:
    return f"{np.percentile(values, 50):.2f} / {np.percentile(values, 95):.2f} s" if values else "none"


def latencies(day: Day, server: Server) -> dict[str, list[float]]:
    """Per drawn visit: the system's latency, the waits, and the visitor's whole approval -> first stroke."""
    out: dict[str, list[float]] = {"system": [], "calm": [], "robot_wait": [], "compute_wait": [], "compute": [], "dispatch": [], "lived": []}
    for record in day.accepted.values():
        t = record["times"]
        if not all(k in t for k in ("approved", "computing", "computed", "at_robot", "first_stroke")):
            continue
        robot_wait = max(0.0, t["at_robot"] - max(t["approved"], t["computed"]))
        compute_wait = max(0.0, min(t["computing"], t["first_stroke"]) - max(t["approved"], t["accepted"]))
        system = t["first_stroke"] - t["approved"] - robot_wait - compute_wait
        out["system"].append(system)
        if not any(killed < t["first_stroke"] and back > t["approved"] for killed, back in server.kills):
            out["calm"].append(system)  # no kill between approval and the first stroke
        out["robot_wait"].append(robot_wait)
        out["compute_wait"].append(max(0.0, t["computing"] - t["accepted"]))
        out["compute"].append(t["computed"] - t["computing"])
        out["dispatch"].append(t["first_stroke"] - t["at_robot"])
        out["lived"].append(t["first_stroke"] - t["approved"])
    return out


def outcome(day: Day, runs: Path) -> tuple[int, int, dict[int, bool]]:
    """(finished, strokes drawn twice, visit number -> finished) of the accepted visits."""
    finished, twice, done = 0, 0, {}
    for visit, record in day.accepted.items():
        try:
            job = read_json(runs / visit / "job.json")
        except Exception:  # noqa: BLE001 - a visit never drawn has no job file
            done[record["number"]] = False
            continue
        done[record["number"]] = job.get("status") == "done"
        finished += job.get("status") == "done"
        twice += strokes_twice(job)
    return finished, twice, done


def report(args: argparse.Namespace, server: Server, day: Day, plan: FaultPlan, small: bool, seconds: float) -> list[str]:
    """The section of docs/benchmarks.md."""
    finished, twice, done = outcome(day, server.runs)
    times = latencies(day, server)
    answers = np.array(day.answers) * 1000
    life_s, warm_mb, last_mb = server.growth()
    faults = plan.per_fault(day.stops, day.resumed, done, day.refused)
    return [
        "## An exhibition day at the booth (`benchmarks/booth_day.py`)", "",
        f"Machine: {machine()}; git {git_revision()}; {seconds:.0f} s. {args.visitors} visitors over an 8-hour day compressed "
        f"{args.compress:g}x for arrivals and robots ({DAY_H * 3600 / args.compress:.0f} s), {ROBOTS} simulated robots at "
        f"{args.compress:g}x, {STREAMS} open event streams, seed {args.seed}; visitors look at their photo {LOOK_S[0]:g}–{LOOK_S[1]:g} s "
        "(real time) while it is computed, then approve it; " + (f"the runs folder on a {DISK_MB} MB tmpfs." if small
                                                                 else "no full disk (mounting a small tmpfs needs root)."),
        "", "| what | measured | target |", "|---|---|---|",
        f"| visitors accepted / refused / finished / lost | {len(day.accepted)} / {sum(day.refused.values())} / {finished} / "
        f"{len(day.accepted) - finished} | 0 lost |",
        f"| refusal reasons | {'; '.join(f'{n} × {r}' for r, n in sorted(day.refused.items())) or 'none'} | a sentence each |",
        f"| “disk is full” refusals outside the injected full hour | {day.full_outside} | 0 |",
        f"| requests retried while the server restarted / approvals sent again after a restart | {day.retried} / {day.proposals_lost} | – |",
        f"| finished strokes drawn twice | {twice} | 0 |",
        f"| system latency (approval → first stroke, less the waits below), p50 / p95 | {percentiles(times['system'])} | p95 ≤ 2 s |",
        f"| the same, visits with no kill in between ({len(times['calm'])}) | {percentiles(times['calm'])} | p95 ≤ 2 s |",
        f"| wait for a free robot, p50 / p95 | {percentiles(times['robot_wait'])} | reported |",
        f"| wait for the compute worker ({args.compress:g}x busier than at the stand), p50 / p95 | {percentiles(times['compute_wait'])} | reported |",
        f"| computing a drawing, p50 / p95 | {percentiles(times['compute'])} | – |",
        f"| a robot taking a drawing → its first stroke drawn, p50 / p95 | {percentiles(times['dispatch'])} | – |",
        f"| a restart after a kill, until the server answers, p50 / p95 | {percentiles([b - k for k, b in server.kills])} | – |",
        f"| approval → first stroke as the visitor lives it (all waits), p50 / p95 | {percentiles(times['lived'])} | – |",
        f"| page and state answers under load ({len(answers)}), p50 / p95 | {np.percentile(answers, 50):.0f} / "
        f"{np.percentile(answers, 95):.0f} ms | p95 ≤ 200 ms |",
        f"| server memory with its compute worker, the longest-lived of {len(server.memory)} processes ({life_s:.0f} s): "
        f"warm (20 s in) → end | {warm_mb:.0f} → {last_mb:.0f} MB | growth ≤ 100 MB |",
        "", "| fault | scheduled | happened | drawings it stopped: resumed / finished | what the operator read |", "|---|---|---|---|---|",
        *faults, "",
        f"Kills while writing `queue.json` (a temporary file was left behind, removed at the restart): {plan.torn} of "
        f"{plan.writing_kills} tried.",
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--visitors", type=int, default=300)
    parser.add_argument("--compress", type=float, default=80.0, help="How many times faster than the stand's day (arrivals and robots).")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--no-write", action="store_true")
    parser.add_argument("--serve", type=int, default=0, help=argparse.SUPPRESS)  # the server process: its port
    parser.add_argument("--runs", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--speed", type=float, help=argparse.SUPPRESS)
    parser.add_argument("--faults", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        serve(args.serve, args.runs, args.speed, args.faults)
        return
    if args.visitors < 1 or args.compress <= 0:
        parser.exit(2, "booth_day: --visitors must be 1 or more and --compress positive\n")
    args.started = started = time.time()
    folder = Path(tempfile.mkdtemp(prefix="booth-day-"))
    small = mount_small_disk(folder)
    try:
        server, day, plan = run_day(args, folder, small)
        lines = report(args, server, day, plan, small, time.time() - started)
    finally:
        if small:
            subprocess.run(["umount", "-l", str(folder)])
    publish("booth-day", lines, not args.no_write)


if __name__ == "__main__":
    main()
