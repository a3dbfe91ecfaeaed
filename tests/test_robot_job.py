"""Jobs: progress in job.json, faults, stop and lift, resume without redrawing; the UR backend on a fake."""

from __future__ import annotations

import json

import numpy as np
import pytest
from robot_fixtures import first_pen_down, parse_urscript, random_strokes, write_plan

from robocodraw.errors import RobocodrawError
from robocodraw.robot.backends import WATCHDOG_HZ, FaultKind, SimBackend, SimFault, URBackend, URScriptBackend
from robocodraw.robot.board import default_board, image_to_board
from robocodraw.robot.job import load_job, new_job, run_job
from robocodraw.robot.plan import load_plan_strokes
from robocodraw.robot.program import build_program


@pytest.fixture()
def plan(tmp_path):
    write_plan(tmp_path / "plan", random_strokes(30, seed=7))
    return load_plan_strokes(tmp_path / "plan")


@pytest.mark.parametrize("kind", list(FaultKind))
def test_resume_after_fault_draws_every_stroke_once(tmp_path, plan, kind) -> None:
    config = default_board()
    at = int(np.random.default_rng(list(FaultKind).index(kind)).integers(1, len(plan.strokes) - 1))
    job = new_job(tmp_path / "job", plan, config, "sim")
    first = SimBackend(config.motion, speed=0, fault=SimFault(at, kind, fraction=0.6))
    with pytest.raises(RobocodrawError, match=f"after {at} of 30 strokes.*robocodraw resume"):
        run_job(job, first)
    assert first.completed == list(range(at))
    assert not first.pen_down  # stopped and lifted
    saved = json.loads((tmp_path / "job" / "job.json").read_text())
    assert saved["status"] == "interrupted" and saved["strokes_done"] == at
    resumed = load_job(tmp_path / "job")
    second = SimBackend(resumed.config.motion, speed=0)
    run_job(resumed, second)
    assert sorted(first.completed + second.completed) == list(range(len(plan.strokes)))
    assert second.completed[0] == at
    # the second run's first pen-down point is the first point of the interrupted stroke
    expected = image_to_board(plan.strokes[at][:1], plan.width, plan.height, config.board, config.layout)[0]
    assert np.allclose(first_pen_down(np.array(second.trace.points)), expected)
    final = load_job(tmp_path / "job")
    assert final.status == "done" and final.strokes_done == 30 and len(final.runs) == 2
    assert final.runs[0]["status"] == "interrupted" and final.runs[1]["first_stroke"] == at


def test_job_file_is_readable_after_every_stroke(tmp_path, plan) -> None:
    config = default_board()
    job = new_job(tmp_path / "job", plan, config, "sim")
    seen = []

    def check(done: int, total: int) -> None:
        data = json.loads((tmp_path / "job" / "job.json").read_text())
        seen.append(data["strokes_done"])
        assert data["strokes_done"] == done and data["strokes_total"] == total

    run_job(job, SimBackend(config.motion, speed=0), on_progress=check)
    assert seen == list(range(1, 31))
    with pytest.raises(RobocodrawError, match="unfinished job"):
        (tmp_path / "job" / "job.json").write_text((tmp_path / "job" / "job.json").read_text().replace('"done"', '"interrupted"'))
        new_job(tmp_path / "job", plan, config, "sim")


def test_urscript_backend_writes_remaining_strokes(tmp_path, plan) -> None:
    config = default_board()
    job = new_job(tmp_path / "job", plan, config, "urscript")
    job.strokes_done = 12
    run_job(job, URScriptBackend(tmp_path / "rest.script"))
    assert load_job(tmp_path / "job").status == "written"
    moves = parse_urscript((tmp_path / "rest.script").read_text())
    uvz = config.board.from_base(np.array([m["pose"][:3] for m in moves]))
    assert np.allclose(first_pen_down(uvz), image_to_board(plan.strokes[12][:1], 256, 256, config.board, config.layout)[0], atol=1e-6)


class FakeStatus:
    def __init__(self, progress: int, running: bool) -> None:
        self._p, self._r = progress, running

    def progress(self) -> int:
        return self._p

    def isAsyncOperationRunning(self) -> bool:
        return self._r


class FakeUR:
    """Stands in for RTDEControlInterface and RTDEReceiveInterface: runs a path entry per poll."""

    def __init__(self, stop_at: int | None = None, lose_at: int | None = None, end_at: int | None = None) -> None:
        self.stop_at, self.lose_at, self.end_at = stop_at, lose_at, end_at
        self.entry, self.n_entries = -1, 0
        self.calls: list[str] = []
        self.script = ""

    def setWatchdog(self, min_frequency: float) -> None:
        self.watchdog_hz = min_frequency

    def kickWatchdog(self) -> None:
        self.kicks = getattr(self, "kicks", 0) + 1

    def movePath(self, path, asynchronous: bool) -> bool:
        assert asynchronous
        self.n_entries, self.script, self.entry = path.size(), path.toScriptCode(), 0
        return True

    def getAsyncOperationProgressEx(self) -> FakeStatus:
        if self.entry >= 0 and not self.isProtectiveStopped():
            self.entry += 1
        last = self.n_entries if self.end_at is None else self.end_at
        running = 0 <= self.entry < last and not self.isProtectiveStopped()
        return FakeStatus(self.entry if running else -1, running)

    def isProtectiveStopped(self) -> bool:
        return self.stop_at is not None and self.entry >= self.stop_at

    def isEmergencyStopped(self) -> bool:
        return False

    def isConnected(self) -> bool:
        return self.lose_at is None or self.entry < self.lose_at

    def stopL(self, a: float) -> None:
        self.calls.append("stopL")

    def getActualTCPPose(self) -> list[float]:
        return [0.0, -0.45, -0.002, 3.14159, 0.0, 0.0]

    def moveL(self, pose, v: float, a: float) -> None:
        if not self.isConnected():
            raise RuntimeError("not connected")
        self.calls.append(f"moveL z={pose[2]:.3f}")

    def stopScript(self) -> None:
        self.calls.append("stopScript")

    def disconnect(self) -> None:
        self.calls.append("disconnect")


class FakeURBackend(URBackend):
    def __init__(self, fake: FakeUR) -> None:
        super().__init__("fake", lift_m=0.015, poll_s=0)
        self.fake = fake

    def connect(self) -> None:
        self.ctrl = self.recv = self.fake


def interrupted_ur_run(folder, plan, fake: FakeUR, message: str) -> int:
    """Run a job on the fake robot until it fails; return the strokes recorded as done."""
    job = new_job(folder, plan, default_board(), "ur:fake")
    with pytest.raises(RobocodrawError, match=message):
        run_job(job, FakeURBackend(fake))
    assert fake.calls[0] == "stopL"
    return load_job(folder).strokes_done


def test_ur_backend_protective_stop_stops_and_records(tmp_path, plan) -> None:
    fake = FakeUR(stop_at=120)
    done = interrupted_ur_run(tmp_path / "job", plan, fake, "protective stop after")
    assert not any(c.startswith("moveL") for c in fake.calls)  # no lift in a protective stop
    ends = build_program(plan, default_board()).stroke_ends()
    # the last progress seen before the stop was entry 119 (entry 0 is the start move)
    assert done == sum(1 for j in ends.values() if j + 1 < 119) and 0 < done < 30
    assert "movel(" in fake.script and fake.script.count("signal_async_progress") == fake.n_entries


def test_ur_backend_program_stopped_on_the_pendant(tmp_path, plan) -> None:
    done = interrupted_ur_run(tmp_path / "job", plan, FakeUR(end_at=150), "ended before stroke")
    ends = build_program(plan, default_board()).stroke_ends()
    assert done == sum(1 for j in ends.values() if j + 1 < 149)


def test_ur_backend_lost_connection_then_resume(tmp_path, plan) -> None:
    config = default_board()
    done = interrupted_ur_run(tmp_path / "job", plan, FakeUR(lose_at=200), "lost connection")
    assert 0 < done < 30
    ok = FakeUR()
    run_job(load_job(tmp_path / "job"), FakeURBackend(ok))
    assert load_job(tmp_path / "job").status == "done"
    moves = parse_urscript(ok.script.replace("\t", " "))
    uvz = config.board.from_base(np.array([m["pose"][:3] for m in moves]))
    assert np.allclose(first_pen_down(uvz), image_to_board(plan.strokes[done][:1], 256, 256, config.board, config.layout)[0], atol=1e-5)


def test_ur_backend_lifts_after_ctrl_c(tmp_path, plan) -> None:
    config = default_board()
    fake = FakeUR()
    backend = FakeURBackend(fake)

    def interrupt(done: int, total: int) -> None:
        if done == 5:
            raise KeyboardInterrupt

    job = new_job(tmp_path / "job", plan, config, "ur:fake")
    with pytest.raises(RobocodrawError, match=r"interrupted \(Ctrl-C\) after 5 of 30"):
        run_job(job, backend, on_progress=interrupt)
    assert fake.calls[:2] == ["stopL", "moveL z=0.013"]  # lifted 15 mm along the board normal
    assert fake.watchdog_hz == WATCHDOG_HZ and fake.kicks >= 5  # the arm stops if this process dies
    assert "stopScript" in fake.calls
