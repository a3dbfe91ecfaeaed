"""Entry point of the ``robocodraw`` command: global options and error handling."""

from __future__ import annotations

import sys

import click

from robocodraw import __version__
from robocodraw.cli.output import VERBOSITY, error
from robocodraw.errors import RobocodrawError
from robocodraw.files import os_reason


class _Group(click.Group):
    """A click group that turns :class:`RobocodrawError` (and Ctrl-C) into one line and exit status 2.

    An ``OSError`` that no stage turned into a message (a full disk, a vanished folder) and
    running out of memory end the same way: one line naming the file, never a traceback.
    """

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except RobocodrawError as exc:
            error(" ".join(str(exc).split()))
            sys.exit(2)
        except OSError as exc:
            where = f" {exc.filename}" if exc.filename else ""
            error(f"cannot access{where}: {os_reason(exc)}")
            sys.exit(2)
        except MemoryError:
            error("out of memory: the input is too large for this machine")
            sys.exit(2)
        except KeyboardInterrupt:
            error("interrupted")
            sys.exit(130)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="robocodraw")
@click.option("-v", "--verbose", is_flag=True, help="Print details of each stage.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")
def cli(verbose: bool, quiet: bool) -> None:
    """Turn a face photo into a cartoon avatar and draw it with a robot arm or pen plotter."""
    VERBOSITY.level = 0 if quiet else 2 if verbose else 1


def _register() -> None:
    from robocodraw.cli.sketch import sketch

    cli.add_command(sketch)
    from robocodraw.cli.style import avatar_command, eval_gan_command, make_avatars_command, train_command

    for command in (make_avatars_command, train_command, eval_gan_command, avatar_command):
        cli.add_command(command)
    from robocodraw.cli.robot import COMMANDS as robot_commands

    for command in robot_commands:
        cli.add_command(command)
    from robocodraw.cli.portrait import eval_portrait_command

    cli.add_command(eval_portrait_command)
    from robocodraw.cli.gtsp import gtsp
    from robocodraw.cli.plan import plan

    cli.add_command(plan)
    cli.add_command(gtsp)
    from robocodraw.cli.draw import draw

    cli.add_command(draw)
    from robocodraw.cli.bench import bench

    cli.add_command(bench)
    from robocodraw.cli.serve import serve

    cli.add_command(serve)


_register()


def main() -> None:
    """Run the command line (console script ``robocodraw``)."""
    cli(prog_name="robocodraw")
