"""Every command in the README runs as written, in the README's order, in a folder holding ``photo.jpg``.

A command that needs what only the reader has (a robot, a plotter, a camera, their own photos, a
calibrated board) must end with one actionable ``error:`` line and exit status 2; every other
command must succeed.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
README = REPO / "README.md"

#: Commands the walk does not run, and why.
NOT_RUN = {
    "robocodraw serve": "a server that runs until stopped (the booth's tests start and stop it)",
    "robocodraw bench paper": "the paper's experiments, minutes of work (make reproduce)",
}

#: Commands that need what only the reader has (a robot, a plotter, a camera, a calibrated board,
#: their own photos and training run) -> the start of the one error line they end with here.
NEEDS_THE_READERS = {
    "robocodraw draw photo.jpg --out run/ --robot ur:192.168.1.10 --board board.toml": "error: board file not found: board.toml",
    "robocodraw draw --camera 0 --out run/": "error: cannot open camera 0",
    "robocodraw serve --robot ur:192.168.1.10 --board board.toml --runs booth-runs/": "error: board file not found: board.toml",
    "robocodraw serve --robot ur:192.168.1.10 --robot ur:192.168.1.11 --board board.toml": "error: board file not found: board.toml",
    "robocodraw calibrate --robot ur:IP --out board.toml": "error: a question needs an answer and the input is not a terminal",
    "robocodraw run run/ --robot ur:IP --board board.toml --out job/ --dry-run": "error: board file not found: board.toml",
    "robocodraw resume job/": "error: job file not found: job/job.json",
    "robocodraw run run/plan.json --robot grbl:/dev/ttyUSB0 --page a4 --out job/": "error: the plotter on /dev/ttyUSB0 would move",
    "robocodraw resume job/ --robot grbl:/dev/ttyUSB0": "error: the plotter on /dev/ttyUSB0 would move",
    "robocodraw train --faces my_photos/ --avatars avatars/ --preset small --out runs/mine": "error: face photo folder not found: my_photos",
    "robocodraw train --faces my_photos/ --avatars avatars/ --cyclegan --steps 3000 --out runs/cyclegan-small":
        "error: face photo folder not found: my_photos",
    "robocodraw train --faces my_photos/ --avatars avatars/ --preset small --out runs/mine --resume":
        "error: checkpoint description not found: runs/mine/checkpoint.json",
    "robocodraw eval-gan --model runs/mine --faces my_photos/ --avatars avatars/": "error: model not found: runs/mine",
    "robocodraw eval-portrait --model runs/mine --faces my_photos/ --avatars avatars/": "error: model not found: runs/mine",
    "robocodraw draw photo.jpg --model runs/mine/model --out run/": "error: model not found: runs/mine/model",
    "robocodraw export-model runs/mine --out my-model/": "error: checkpoint description not found: runs/mine/checkpoint.json",
}


def readme_commands() -> list[str]:
    """The commands of the README's ``sh`` blocks and of its inline code that starts with ``robocodraw``, in order."""
    text = README.read_text()
    found = []
    for match in re.finditer(r"```sh\n(.*?)```|`(robocodraw [^`]+)`", text, re.S):
        if match.group(1) is not None:
            found += [line.strip() for line in match.group(1).splitlines() if line.strip().startswith(("robocodraw ", "vpype "))]
        else:
            found.append(match.group(2))
    commands = []
    for command in found:
        words = shlex.split(command, comments=True)
        if len(words) >= 3 and "..." not in words:  # "robocodraw -q draw ..." and bare command names are not commands
            commands.append(" ".join(shlex.quote(w) for w in words))
    return commands


def test_the_walk_finds_the_readmes_commands():
    commands = readme_commands()
    assert len(commands) >= 25
    assert commands[0].startswith("robocodraw draw photo.jpg --out run/")
    assert any("estimate run/plan.json --plotter axidraw --landscape" in c for c in commands)


def test_every_readme_command_runs_as_written(tmp_path):
    shutil.copy(REPO / "src/robocodraw/data/examples/photo.jpg", tmp_path / "photo.jpg")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}", "OMP_NUM_THREADS": "1"}
    failures = []
    for command in readme_commands():
        if command in NOT_RUN:
            continue
        result = subprocess.run(command, shell=True, cwd=tmp_path, env=env, stdin=subprocess.DEVNULL,
                                capture_output=True, text=True, timeout=300)
        errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
        expected = NEEDS_THE_READERS.get(command)
        if "Traceback" in result.stderr:
            failures.append(f"{command}: a traceback")
        elif expected is None and result.returncode != 0:
            failures.append(f"{command}: exit {result.returncode}: {result.stderr.strip()[-300:]}")
        elif expected is not None and not (result.returncode == 2 and len(errors) == 1 and errors[0].startswith(expected)):
            failures.append(f"{command}: expected exit 2 and {expected!r}, got exit {result.returncode}: {errors}")
    assert failures == []
    assert set(NEEDS_THE_READERS) <= set(readme_commands()), "the table names a command the README no longer has"
    assert (tmp_path / "run" / "report.png").exists() and (tmp_path / "face.svg").exists() and (tmp_path / "out.gcode").exists()
    assert (tmp_path / "plan" / "plan.json").exists() and len(list((tmp_path / "avatars").glob("*.png"))) == 852
