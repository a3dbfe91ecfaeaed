"""``robocodraw twin``: the digital twin (a UR5 in MuJoCo) draws a run's program and reports."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from robocodraw.cli.limits import raise_limit_option, safety_limits
from robocodraw.cli.options import FiniteFloat
from robocodraw.cli.output import debug, info
from robocodraw.errors import RobocodrawError


class JointRange(click.ParamType):
    """``NAME=LOW:HIGH``: a joint's range in degrees, as a UR safety configuration sets it."""

    name = "joint=low:high"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> tuple[str, float, float]:
        if isinstance(value, tuple):
            return value
        name, _, span = str(value).partition("=")
        low, _, high = span.partition(":")
        try:
            return name.strip(), float(low), float(high)
        except ValueError:
            raise RobocodrawError(f"--joint-limit takes NAME=LOW:HIGH in degrees (e.g. wrist_2=-180:0), got {value!r}") from None


@click.command("twin")
@click.argument("source", type=click.Path(path_type=Path))
@click.option("--board", "board_file", type=click.Path(path_type=Path),
              help="Board TOML file (default: the run's own board; for a plan, the built-in board).")
@click.option("--tool-length", default=0.12, show_default=True, type=FiniteFloat(0.02, 0.5), help="Pen tip distance from the flange, m.")
@click.option("--table-z", default=-0.005, show_default=True, type=FiniteFloat(-0.5, 0.5),
              help="Height of the table top in the robot base frame, m.")
@click.option("--joint-limit", "joint_limit", multiple=True, type=JointRange(),
              help="Narrow a joint's range as the robot's safety configuration does: NAME=LOW:HIGH in degrees "
                   "(e.g. wrist_2=-180:0; repeatable; default: the URDF's, ±360°, elbow ±180°).")
@click.option("--workspace", is_flag=True,
              help="Instead of drawing, map where on the table the board keeps every margin (twin_workspace.png); "
                   "SOURCE may then also be a board .toml file.")
@click.option("--workspace-step", default=0.05, show_default=True, type=FiniteFloat(0.01, 0.5),
              help="Grid spacing of the board centres for --workspace, m.")
@click.option("--video", type=click.Path(path_type=Path), default=None, help="Render the arm drawing to this .mp4 or .gif (offscreen).")
@raise_limit_option
def twin(source: Path, board_file: Path | None, tool_length: float, table_z: float,
         joint_limit: tuple[tuple[str, float, float], ...], workspace: bool, workspace_step: float, video: Path | None,
         raise_limit: tuple[tuple[str, float], ...]) -> None:
    """Let a simulated UR5 (MuJoCo) draw a run's program (a run folder, or a plan.json / strokes.json) and report.

    Reports reach, joint limits and speeds, singularities, collisions with itself, the table and the
    board, pen contact and the drawing time, one line each; writes them as 'twin' into the run's
    summary.json and the pen's contact into twin_contact.png. With --workspace it maps instead where on
    the table the board keeps every margin (twin_workspace.png). Needs the twin extra:
    pip install 'robocodraw[twin]'.
    """
    from robocodraw.twin.config import TwinConfig, restrict_joints
    from robocodraw.twin.run import TwinOptions, run_twin, run_workspace

    config = restrict_joints(TwinConfig(tool_length_m=tool_length, table_top_m=table_z),
                             {name: (low, high) for name, low, high in joint_limit})
    options = TwinOptions(config, board_file, video, safety_limits(raise_limit))
    if workspace:
        found, picture = run_workspace(source, options, workspace_step)
        info(found.summary())
        debug(f"wrote {picture}")
        if found.current.verdict != "ok":
            raise RobocodrawError(f"the current board's placement fails ({found.current.detail}): see {picture}")
        info(f"twin --workspace: map in {picture}")
        return
    result = run_twin(source, options)
    if result.preflight:
        info(f"note: the program check would refuse this program ({result.preflight}); the twin ran it anyway")
    for line in result.report.lines():
        info(line)
    debug("wrote " + ", ".join(str(f) for f in result.files))
    if not result.report.ok:
        raise RobocodrawError(f"the twin found {len(result.report.failures)} problem(s): do not draw this program on the arm as it is")
    info(f"twin: the arm draws this program; results in {', '.join(str(f) for f in result.files)}")


COMMANDS = (twin,)
