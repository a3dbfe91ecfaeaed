"""What the exhibition day needs: photos computed while the visitor looks at them (proposed, then approved or
retaken), the computation in a worker process that dies with the server, cached state answers, and simulated
robots that lose their cable or raise an alarm at scheduled times."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from robocodraw.booth import Booth, BoothConfig, OperatorAction, VisitState
from robocodraw.booth.booth import NOT_PROPOSED, QUEUE_FILE, BoothRefusal
from robocodraw.booth.compute import ENDS_FILE
from robocodraw.files import read_json
from robocodraw.images import load_rgb
from robocodraw.robot.backends import FaultKind, FaultSchedule, TimedFault
from tests.test_booth_robots import SAMPLE, _wait

STEPS = ("accepted", "computing", "computed", "approved", "at_robot", "first_stroke")


def test_a_proposed_photo_is_computed_at_once_and_drawn_only_once_approved(tmp_path):
    booth = Booth(BoothConfig(runs=tmp_path, speed=0, warm_up=False))
    booth.start()
    try:
        visit = booth.add_photo(load_rgb(SAMPLE), approved=False)
        _wait(lambda: visit.state is VisitState.COMPUTED, what="the proposal computed")
        time.sleep(0.3)  # a free robot does not take it
        assert visit.strokes_done == 0 and visit.robot is None and visit.stages and visit.strokes_total > 0
        assert booth.snapshot()["queue"] == []  # not in the line before the approval
        booth.approve(visit.id)
        _wait(lambda: visit.state is VisitState.DONE, what="the drawing")
        with pytest.raises(BoothRefusal, match=NOT_PROPOSED):
            booth.approve(visit.id)
    finally:
        booth.close()
    times = visit.public()["times"]
    assert list(sorted(times, key=times.get)) == list(STEPS)  # computed before the visitor approved it
    assert read_json(visit.dir / "job.json")["status"] == "done"


def test_a_retaken_photo_is_dropped_with_its_run_folder_and_a_forgotten_one_expires(tmp_path, monkeypatch):
    import robocodraw.booth.booth as booth_module

    booth = Booth(BoothConfig(runs=tmp_path, speed=0, warm_up=False))
    photo = load_rgb(SAMPLE)
    retaken = booth.add_photo(photo, approved=False)  # not started: nothing computes it
    booth.discard(retaken.id)
    assert booth.visit(retaken.id) is None and not retaken.dir.exists()
    with pytest.raises(BoothRefusal, match="no such visit") as gone:
        booth.approve(retaken.id)
    assert gone.value.status == 404
    approved = booth.add_photo(photo)
    with pytest.raises(BoothRefusal, match=NOT_PROPOSED):
        booth.discard(approved.id)  # an approved photo is drawn: the visitor cannot take it back
    forgotten = booth.add_photo(photo, approved=False)
    monkeypatch.setattr(booth_module, "PROPOSAL_TTL_S", -1.0)
    booth.add_photo(photo)  # the next visitor: the forgotten proposal is dropped
    assert booth.visit(forgotten.id) is None and not forgotten.dir.exists() and booth.visit(approved.id) is approved


def test_the_api_proposes_approves_and_retakes(tmp_path):
    from fastapi.testclient import TestClient

    from robocodraw.booth.app import create_app

    booth = Booth(BoothConfig(runs=tmp_path, speed=0, warm_up=False))
    with TestClient(create_app(booth, "test-operator-token", allowed_hosts=["testserver"])) as client:
        post = lambda: client.post("/api/visits?approved=false", content=SAMPLE.read_bytes(), headers={"content-type": "image/jpeg"})  # noqa: E731
        retake, keep = post().json(), post().json()
        assert client.delete(f"/api/visits/{retake['id']}").status_code == 204
        assert client.delete(f"/api/visits/{retake['id']}").json() == {"error": "no such visit"}
        assert client.post(f"/api/visits/{keep['id']}/approve").json() == keep
        _wait(lambda: client.get("/api/state", params={"visit": keep["id"]}).json()["visit"]["state"] == "done", what="the drawing")
        again = client.post(f"/api/visits/{keep['id']}/approve")
        assert again.status_code == 409 and again.json()["error"] == NOT_PROPOSED
        state = client.get("/api/state")
        assert state.headers["cache-control"] == "no-store" and state.json()["visit"] is None


def test_a_restart_keeps_a_proposal_its_approval_and_its_times(tmp_path):
    config = BoothConfig(runs=tmp_path, speed=0, warm_up=False)
    booth = Booth(config)
    booth.start()
    try:
        proposal = booth.add_photo(load_rgb(SAMPLE), approved=False)
        _wait(lambda: proposal.state is VisitState.COMPUTED, what="the proposal computed")
    finally:
        booth.close()
    (tmp_path / f".{QUEUE_FILE}.k1ll3d.tmp").write_text('{"visits": [')  # a write that a kill cut short
    again = Booth(config)
    back = again.visit(proposal.id)
    assert back.state is VisitState.COMPUTED and not back.approved and back.times == proposal.times
    assert back.stroke_ends_s == proposal.stroke_ends_s and (proposal.dir / ENDS_FILE).exists()  # read, not computed again
    assert not list(tmp_path.glob(f".{QUEUE_FILE}.*.tmp"))  # the torn temporary is removed, queue.json was whole
    again.start()
    try:
        again.approve(proposal.id)
        _wait(lambda: back.state is VisitState.DONE, what="the drawing after the restart")
    finally:
        again.close()


def test_state_answers_are_made_once_per_change(tmp_path):
    booth = Booth(BoothConfig(runs=tmp_path, warm_up=False))
    first = booth.snapshot_json()
    assert booth.snapshot_json() is first and booth.snapshot_json("no-such-visit") is first
    visit = booth.add_photo(load_rgb(SAMPLE))
    mine = booth.snapshot_json(visit.id)
    assert mine is not first and json.loads(mine)["visit"]["id"] == visit.id
    assert json.loads(booth.snapshot_json(operator=True))["visits"][0]["id"] == visit.id


@pytest.mark.parametrize(("kind", "words"), [(FaultKind.CONNECTION, "lost connection to the robot"),
                                             (FaultKind.PROTECTIVE_STOP, "protective stop")])
def test_a_simulator_faults_at_its_scheduled_time_and_the_drawing_resumes_and_finishes(tmp_path, kind, words):
    booth = Booth(BoothConfig(runs=tmp_path, speed=0, warm_up=False, faults=((0, TimedFault(time.time(), kind)),)))  # due at once
    station = booth.stations[0]
    booth.start()
    try:
        visit = booth.add_photo(load_rgb(SAMPLE))
        _wait(lambda: station.fault, what="the robot's fault")
        assert visit.state is VisitState.STOPPED and station.current is visit and visit.message == station.fault
        sentence = station.fault  # one sentence: the robot, the stroke, the fault
        assert sentence.startswith(f"Robot 0 (sim) stopped at stroke {visit.strokes_done + 1}: {words}") and sentence.count(".") == 1
        booth.act(OperatorAction.RESUME, 0)
        _wait(lambda: visit.state is VisitState.DONE, what="the drawing finished")
        assert [f.kind for f in station.faults.raised] == [kind] and not station.fault
    finally:
        booth.close()
    job = read_json(visit.dir / "job.json")
    assert job["status"] == "done" and len(job["runs"]) == 2
    assert job["runs"][1]["first_stroke"] == job["runs"][0]["strokes_done"]  # resumed where it stopped: none drawn twice


def test_a_fault_schedule_raises_each_fault_once_in_time_order():
    now = time.time()
    schedule = FaultSchedule([TimedFault(now + 100, FaultKind.PROTECTIVE_STOP), TimedFault(now - 1)])
    assert schedule.take(now) is FaultKind.CONNECTION and schedule.take(now) is None
    assert schedule.take(now + 100) is FaultKind.PROTECTIVE_STOP and schedule.take(now + 1000) is None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _children(pid: int) -> set[int]:
    out: set[int] = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        out |= {int(c) for c in (task / "children").read_text().split()}
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the worker's death with its server is Linux's PR_SET_PDEATHSIG")
def test_the_compute_worker_is_a_process_of_its_own_and_dies_with_a_killed_server(tmp_path):
    port = _free_port()
    server = subprocess.Popen([sys.executable, "-m", "robocodraw", "-q", "serve", "--port", str(port), "--runs", str(tmp_path / "runs")],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: set[int] = set()
    try:
        def answering_with_a_worker() -> bool:
            nonlocal workers
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/api/state", timeout=2).read()
            except OSError:
                return False
            workers = {c for c in _children(server.pid) if "spawn_main" in Path(f"/proc/{c}/cmdline").read_text()}
            return bool(workers)

        _wait(answering_with_a_worker, 60, "the server and its compute worker")
        server.send_signal(signal.SIGKILL)
        server.wait(10)
        _wait(lambda: not any(Path(f"/proc/{w}").exists() and "spawn_main" in Path(f"/proc/{w}/cmdline").read_text() for w in workers),
              20, "the worker ending with its server")
    finally:
        if server.poll() is None:
            server.kill()
        for worker in workers:
            if Path(f"/proc/{worker}").exists():
                os.kill(worker, signal.SIGKILL)
