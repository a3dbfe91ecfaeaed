"""Booth benchmark: 20 concurrent uploads to a local ``robocodraw serve``, and approval to first stroke.

A server process runs with the simulator at 20x real time and at most 10 visitors waiting. After
one visit warms it, three visits in turn measure the time from the upload (the visitor's
approval) to the first stroke drawn. Then 20 uploads arrive at once: each must be accepted or
refused with a clear reason, every accepted one drawn (none lost), in the order of the visitor
numbers, while a poller measures how fast the page and its state answer. Bounded: about a minute.
Run: ``.venv/bin/python benchmarks/booth_load.py``.
"""

from __future__ import annotations

import os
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

from _report import free_port, git_revision, machine, write_section  # noqa: E402

from robocodraw.files import read_json  # noqa: E402

SAMPLE = (ROOT / "src" / "robocodraw" / "data" / "examples" / "photo.jpg").read_bytes()
TOKEN = "benchmark-operator-token"
N_UPLOADS = 20
MAX_WAITING = 10
SPEED = 20.0


def upload(client: httpx.Client) -> httpx.Response:
    return client.post("/api/visits", content=SAMPLE, headers={"Content-Type": "image/jpeg"}, timeout=60)


def wait_for(client: httpx.Client, visit_id: str, test, timeout: float = 120.0) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        visit = client.get("/api/state", params={"visit": visit_id}).json()["visit"]
        if test(visit):
            return visit
        time.sleep(0.01)
    raise RuntimeError(f"visit {visit_id} timed out")


def approval_to_first_stroke(client: httpx.Client) -> float:
    start = time.perf_counter()
    visit_id = upload(client).json()["id"]
    wait_for(client, visit_id, lambda v: v["strokes_done"] >= 1)
    seconds = time.perf_counter() - start
    wait_for(client, visit_id, lambda v: v["state"] == "done")
    return seconds


def main() -> None:
    port = free_port()
    runs = Path(tempfile.mkdtemp(prefix="booth-bench-"))
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    server = subprocess.Popen([sys.executable, "-m", "robocodraw", "-q", "serve", "--port", str(port), "--runs", str(runs),
                               "--speed", str(SPEED), "--token", TOKEN], env=env)
    base = f"http://127.0.0.1:{port}"
    try:
        with httpx.Client(base_url=base, timeout=30) as client:
            for _ in range(200):
                try:
                    client.get("/api/state")
                    break
                except httpx.TransportError:
                    time.sleep(0.1)
            approval_to_first_stroke(client)  # warm-up (models, planner)
            first_stroke = [approval_to_first_stroke(client) for _ in range(3)]

            latencies: list[float] = []
            stop = threading.Event()

            def poll() -> None:
                with httpx.Client(base_url=base, timeout=30) as poller:
                    while not stop.is_set():
                        for path in ("/", "/api/state"):
                            t = time.perf_counter()
                            poller.get(path).raise_for_status()
                            latencies.append(time.perf_counter() - t)
                        time.sleep(0.05)

            poller = threading.Thread(target=poll)
            poller.start()
            responses: list[httpx.Response | None] = [None] * N_UPLOADS
            barrier = threading.Barrier(N_UPLOADS)

            def one(i: int) -> None:
                with httpx.Client(base_url=base, timeout=60) as c:
                    barrier.wait()
                    responses[i] = upload(c)

            start = time.perf_counter()
            threads = [threading.Thread(target=one, args=(i,)) for i in range(N_UPLOADS)]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            accepted = [r.json() for r in responses if r is not None and r.status_code == 201]
            refused = [r for r in responses if r is not None and r.status_code != 201]
            reasons = sorted({f"{r.status_code} {r.json()['error']}" for r in refused})
            for visit in accepted:
                wait_for(client, visit["id"], lambda v: v["state"] in ("done", "failed"), timeout=300)
            elapsed = time.perf_counter() - start
            stop.set()
            poller.join()
            states = [client.get("/api/state", params={"visit": v["id"]}).json()["visit"]["state"] for v in accepted]
            started = [read_json(runs / v["id"] / "job.json")["runs"][0]["started"] for v in sorted(accepted, key=lambda v: v["number"])]
    finally:
        server.terminate()
        server.wait(15)

    lost = N_UPLOADS - len(accepted) - len(refused)
    in_order = started == sorted(started)
    ms = np.array(latencies) * 1000
    p50, p95, p99 = np.percentile(ms, [50, 95, 99])
    body = f"""## Booth: 20 concurrent uploads (`benchmarks/booth_load.py`)

Machine: {machine()}; revision {git_revision()}. A local `robocodraw serve` (simulator at {SPEED:g}x
real time, at most {MAX_WAITING} visitors waiting) receives {N_UPLOADS} uploads of the sample photo at once.

| what | measured |
|---|---|
| approval (upload) to the first stroke, warm server, 3 visits in turn | {', '.join(f'{s:.2f}' for s in first_stroke)} s |
| uploads accepted / refused / lost | {len(accepted)} / {len(refused)} / {lost} |
| refusal reasons | {'; '.join(reasons) or 'none'} |
| accepted visits drawn to the end | {states.count('done')} of {len(accepted)} (failed: {states.count('failed')}) |
| drawn in the order of the visitor numbers | {'yes' if in_order else 'NO'} |
| all accepted visits drawn in | {elapsed:.1f} s |
| page and state requests during the load ({len(ms)}) | p50 {p50:.1f} ms, p95 {p95:.1f} ms, p99 {p99:.1f} ms, max {ms.max():.1f} ms |
"""
    print(body)
    write_section("booth_load", body)
    if lost or not in_order or states.count("done") != len(accepted) or max(first_stroke) > 2.0:
        raise SystemExit("booth benchmark: a requirement is not met (see above)")


if __name__ == "__main__":
    main()
