"""Several robots, one queue: visitors go to the next free robot, each robot is controlled on its own, and a
robot that fails (a plotter's cable pulled mid-stroke) leaves its drawing stopped at stroke N while the other draws on."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from robocodraw.booth import Booth, BoothConfig, OperatorAction, RobotState, VisitState
from robocodraw.booth.booth import BoothRefusal
from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json
from robocodraw.images import load_rgb

SAMPLE = Path(__file__).resolve().parent.parent / "src" / "robocodraw" / "data" / "examples" / "photo.jpg"
sys.path.insert(0, str(Path(__file__).resolve().parent))


def _wait(predicate, timeout: float = 120.0, what: str = "condition"):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def test_two_simulators_share_the_queue_and_are_controlled_apart(tmp_path):
    booth = Booth(BoothConfig(runs=tmp_path, robots=("sim", "sim"), speed=4, warm_up=False))
    booth.start()
    try:
        photo = load_rgb(SAMPLE)
        first, second, third = (booth.add_photo(photo) for _ in range(3))
        _wait(lambda: first.state is VisitState.DRAWING and second.state is VisitState.DRAWING, what="both robots drawing")
        assert {first.robot, second.robot} == {0, 1} and third.state in (VisitState.COMPUTING, VisitState.WAITING)
        robot_of_first = first.robot
        booth.act(OperatorAction.PAUSE, robot_of_first)  # one robot paused, the other draws on
        _wait(lambda: first.state is VisitState.PAUSED, what="the pause")
        assert booth.robot_state(robot_of_first) is RobotState.PAUSED
        assert second.state is VisitState.DRAWING and booth.robot_state(1 - robot_of_first) is RobotState.DRAWING
        snap = booth.snapshot(first.id, operator=True)
        assert [r["index"] for r in snap["robots"]] == [0, 1] and snap["robot"]["index"] == robot_of_first
        assert snap["robot"]["state"] == "paused"
        _wait(lambda: second.state is VisitState.DONE and third.state is VisitState.DRAWING, what="the other robot going on")
        assert third.robot == 1 - robot_of_first  # the free robot takes the next visitor
        booth.act(OperatorAction.RESUME, robot_of_first)
        _wait(lambda: first.state is VisitState.DONE and third.state is VisitState.DONE, what="every drawing finished")
        with pytest.raises(BoothRefusal, match="no robot 2"):
            booth.act(OperatorAction.PAUSE, 2)
    finally:
        booth.close()
    for visit in (first, second, third):
        job = read_json(visit.dir / "job.json")
        assert job["status"] == "done" and job["strokes_done"] == job["strokes_total"]


def test_a_robot_that_fails_leaves_its_drawing_stopped_at_its_stroke_and_the_other_draws_on(tmp_path):
    from grbl_sim import GrblSimulator

    broken, sound = GrblSimulator(unplug_in_stroke=3), GrblSimulator()
    try:
        booth = Booth(BoothConfig(runs=tmp_path, robots=(f"grbl:{broken.path}", f"grbl:{sound.path}"), speed=0, warm_up=False))
        booth.start()
        try:
            photo = load_rgb(SAMPLE)
            lost = booth.add_photo(photo)
            _wait(lambda: lost.state is VisitState.WAITING, what="the first drawing computed")
            assert booth.robot_state(0) is RobotState.READY  # a real machine waits for the operator
            booth.act(OperatorAction.START, 0)
            _wait(lambda: lost.state is VisitState.STOPPED, what="the pulled cable")
            fault = booth.snapshot(operator=True)["robots"][0]["fault"]
            assert fault.startswith("Robot 0 (grbl:") and " stopped at stroke 4" in fault and "\n" not in fault
            assert lost.message == fault and lost.robot == 0
            job = read_json(lost.dir / "job.json")
            assert job["status"] == "interrupted" and job["strokes_done"] == 3  # the strokes before the fault are kept
            other = booth.add_photo(photo)
            _wait(lambda: other.state is VisitState.WAITING, what="the second drawing computed")
            booth.act(OperatorAction.START, 1)
            _wait(lambda: other.state is VisitState.DONE, what="the other robot's drawing")
            assert other.robot == 1 and lost.state is VisitState.STOPPED  # robot 0 keeps its stopped drawing
            assert booth.robot_state(0) is RobotState.STOPPED
            booth.act(OperatorAction.RESUME, 1)  # the free robot takes over the drawing the fault stopped
            _wait(lambda: lost.state is VisitState.DONE, what="the stopped drawing finished on robot 1")
            assert lost.robot == 1 and booth.robot_state(0) is RobotState.IDLE
            runs = read_json(lost.dir / "job.json")["runs"]
            assert runs[-1]["first_stroke"] == 3  # from the stroke it stopped at: none drawn twice
        finally:
            booth.close()
    finally:
        broken.close()
        sound.close()
    total = read_json(other.dir / "job.json")["strokes_total"] + read_json(lost.dir / "job.json")["strokes_total"] - 3
    assert len(sound.polylines) == total  # robot 1 drew the other drawing and the rest of the stopped one


def test_the_booth_refuses_plotters_mixed_with_arms_and_a_robot_named_twice(tmp_path):
    with pytest.raises(RobocodrawError, match="only plotters"):
        Booth(BoothConfig(runs=tmp_path, robots=("sim", "grbl:/dev/null")))
    with pytest.raises(RobocodrawError, match="named twice: ur:10.0.0.2"):
        Booth(BoothConfig(runs=tmp_path, robots=("ur:10.0.0.2", "ur:10.0.0.2")))
    with pytest.raises(RobocodrawError, match="at least one robot"):
        Booth(BoothConfig(runs=tmp_path, robots=()))


def test_a_restarted_booth_puts_a_stopped_drawing_back_at_its_robot(tmp_path):
    config = BoothConfig(runs=tmp_path, robots=("sim", "sim"), speed=2, hold=True, warm_up=False)
    booth = Booth(config)
    booth.start()
    try:
        visit = booth.add_photo(load_rgb(SAMPLE))
        _wait(lambda: visit.state is VisitState.WAITING, what="the drawing computed")
        booth.act(OperatorAction.START, 1)
        _wait(lambda: visit.state is VisitState.DRAWING and visit.strokes_done > 0, what="robot 1 drawing")
        booth.act(OperatorAction.STOP, 1)
        _wait(lambda: visit.state is VisitState.STOPPED, what="the stop")
    finally:
        booth.close()
    again = Booth(config)
    assert again.stations[1].current is not None and again.stations[1].current.id == visit.id
    assert again.stations[0].current is None and again.robot_state(1) is RobotState.STOPPED


def test_a_full_disk_refuses_new_visitors_and_recovers(tmp_path):
    from dataclasses import replace

    booth = Booth(BoothConfig(runs=tmp_path, warm_up=False, min_free_bytes=0))
    photo = load_rgb(SAMPLE)
    accepted = booth.add_photo(photo)
    booth.config = replace(booth.config, min_free_bytes=2**62)  # no disk has that much free
    with pytest.raises(BoothRefusal, match="disk is full") as refused:
        booth.add_photo(photo)
    assert refused.value.status == 507 and len(list(tmp_path.glob("2*"))) == 1  # nothing half-made
    assert booth.visit(accepted.id) is accepted  # the one accepted is kept
    booth.config = replace(booth.config, min_free_bytes=0)  # space returns
    assert booth.add_photo(photo).number == 2


@contextmanager
def small_disk(folder: Path, size: str) -> Iterator[Path]:
    """``folder/small``, a tmpfs of ``size`` (``256k``, ``6m``); the test is skipped without root."""
    mount = folder / "small"
    mount.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mount)]).returncode != 0:
        pytest.skip("mounting a small tmpfs needs root")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)])


def test_a_disk_that_fills_while_the_photo_is_written_leaves_nothing_behind(tmp_path):
    with small_disk(tmp_path, "256k") as mount:
        booth = Booth(BoothConfig(runs=mount, warm_up=False, min_free_bytes=0))
        with pytest.raises(BoothRefusal, match="disk is full"):
            booth.add_photo(load_rgb(SAMPLE))  # its PNG is larger than the disk
        assert [p.name for p in mount.iterdir() if p.is_dir()] == []
