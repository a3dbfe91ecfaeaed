"""Library errors name the library's own parameters; the command line turns them into its flags."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import click

import robocodraw
from robocodraw.cli.main import in_flag_words

SOURCE = Path(robocodraw.__file__).parent
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]+")
#: Strings that are another program's command line, not a message: `gwrite --profile NAME` (vpype).
OTHER_PROGRAMS = {("robot/export.py", "--profile")}


def _flags_in_messages(path: Path) -> list[tuple[int, str]]:
    """``--flag`` words in the string constants of a module, leaving out docstrings and list or
    tuple elements (argument vectors for other programs)."""
    tree = ast.parse(path.read_text())
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.List, ast.Tuple)):
            skip.update(id(element) for element in node.elts)
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            skip.add(id(node.value))
    return [(node.lineno, flag) for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in skip
            for flag in FLAG.findall(node.value)]


def test_no_library_message_names_a_command_line_flag():
    found = []
    for path in sorted(SOURCE.rglob("*.py")):
        relative = path.relative_to(SOURCE).as_posix()
        if relative.startswith("cli/") or relative == "vpype_plugin.py":
            continue
        found += [f"{relative}:{line} {flag}" for line, flag in _flags_in_messages(path) if (relative, flag) not in OTHER_PROGRAMS]
    assert found == []


def test_the_scan_finds_a_flag_in_a_message(tmp_path):
    module = tmp_path / "m.py"
    module.write_text('"""Docs may say --yes."""\nARGV = ["gwrite", "--profile"]\ndef f(n):\n    raise ValueError(f"pass --steps above {n}")\n')
    assert _flags_in_messages(module) == [(4, "--steps")]


def test_parameters_in_a_message_become_the_command_flags():
    @click.command()
    @click.option("--speed", type=float)
    @click.option("--resume/--fresh", default=False)
    @click.option("--yes", is_flag=True)
    @click.option("--no-align", is_flag=True)
    @click.option("--robot", default="sim")
    def command(speed, resume, yes, no_align, robot):
        pass

    options = [p for p in command.params if isinstance(p, click.Option)]
    message = "lower `speed`; or start again with `resume=False`; pass `yes=True`, not `yes=False`; `align=False`; `robot=ur5` needs a run folder"
    assert in_flag_words(message, options) == (
        "lower --speed; or start again with --fresh; pass --yes, not no --yes; --no-align; --robot ur5 needs a run folder")
    assert in_flag_words("a `name` this command lacks", options) == "a `name` this command lacks"


def test_a_python_caller_reads_the_parameter_and_the_command_line_the_flag(tmp_path):
    from conftest import SAMPLE_PHOTO, run_cli

    import robocodraw as rcd

    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "summary.json").write_text("{broken")
    photo = SAMPLE_PHOTO
    result = run_cli("draw", photo, "--out", folder, "--resume")
    assert result.returncode == 2 and "Traceback" not in result.stderr and "summary.json" in result.stderr
    line = result.stderr.strip().splitlines()[-1]
    assert "`" not in line, line
    try:
        rcd.draw(photo, folder, resume=True)
    except rcd.RobocodrawError as error:
        assert "--" not in str(error)
