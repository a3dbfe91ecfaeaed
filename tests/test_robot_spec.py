"""``--robot`` is checked before anything runs: its spelling, its address, its file's folder, its extra."""

from __future__ import annotations

import pytest
from conftest import SAMPLE_PHOTO, run_cli

from robocodraw.errors import RobocodrawError
from robocodraw.robot import spec
from robocodraw.robot.spec import RobotKind, check_robot


@pytest.mark.parametrize("good, kind", [("sim", RobotKind.SIM), ("ur:192.168.1.10", RobotKind.UR), ("ur:fe80::1", RobotKind.UR),
                                        ("ur:ur5-lab.local", RobotKind.UR), ("grbl:/dev/ttyUSB0", RobotKind.GRBL)])
def test_good_robots_pass(good, kind):
    assert check_robot(good)[0] is kind


@pytest.mark.parametrize("bad, words", [("ur:999.1.1.1", "not a UR robot's address"), ("ur:10.0.0", "not a UR robot's address"),
                                        ("ur:-bad-", "not a UR robot's address"), ("ur5", "unknown robot")])
def test_bad_robots_are_refused_in_one_line(bad, words):
    with pytest.raises(RobocodrawError, match=words) as error:
        check_robot(bad)
    assert "\n" not in str(error.value)


def test_a_missing_extra_is_named(monkeypatch):
    monkeypatch.setitem(spec.BACKEND_MODULES, RobotKind.UR, ("no_such_module_rtde", "pip install 'robocodraw[ur]'"))
    with pytest.raises(RobocodrawError, match=r"robocodraw\[ur\]"):
        check_robot("ur:192.168.1.10")


def test_draw_refuses_a_bad_address_before_the_first_stage(tmp_path):
    out = tmp_path / "run"
    done = run_cli("draw", SAMPLE_PHOTO, "--out", out, "--robot", "ur:999.1.1.1")
    assert done.returncode == 2 and "not a UR robot's address" in done.stderr and "Traceback" not in done.stderr
    assert not (out / "face.png").exists()  # nothing ran
