"""Entry point of the ``robocodraw`` command: global options, error handling and the commands.

A command's module (and whatever it imports at the top) loads only when that command runs or
``--help`` lists it: :data:`LAZY_COMMANDS`.
"""

from __future__ import annotations

import re
import sys

import click

from robocodraw.cli.output import VERBOSITY, error
from robocodraw.errors import RobocodrawError
from robocodraw.files import os_reason


class _Group(click.Group):
    """A click group that turns :class:`RobocodrawError` (and Ctrl-C) into one line and exit status 2.

    An ``OSError`` that no stage turned into a message (a full disk, a vanished folder) and
    running out of memory end the same way: one line naming the file, never a traceback.
    Its commands are those of :data:`LAZY_COMMANDS`, added when first asked for.
    """

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(LAZY_COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name in LAZY_COMMANDS and cmd_name not in self.commands:
            for command in LAZY_COMMANDS[cmd_name]():
                self.add_command(command)
        return self.commands.get(cmd_name)

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except RobocodrawError as exc:
            error(in_flag_words(" ".join(str(exc).split()), self._options(ctx)))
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

    def _options(self, ctx: click.Context) -> list[click.Option]:
        """The options of the command being run (of every subcommand, for a group such as ``bench``)."""
        command = self.get_command(ctx, ctx.invoked_subcommand) if ctx.invoked_subcommand else None
        if command is None:
            return []
        commands = list(command.commands.values()) if isinstance(command, click.Group) else [command]
        return [p for c in commands for p in c.params if isinstance(p, click.Option)]


def in_flag_words(message: str, options: list[click.Option]) -> str:
    """A library message with the parameters it names written as the command's flags.

    Library messages name a parameter in backticks, as Python callers write it: `` `speed` ``,
    `` `resume=False` ``, `` `robot=sim` ``. For each option of the command, `` `name` `` becomes
    its flag (``--speed``), `` `name=True` `` the flag, `` `name=False` `` its off form
    (``--no-align``, or ``no --resume``) and `` `name=VALUE` `` the flag and the value.
    """
    for option in options:
        name = re.escape(option.name or "")
        flag = max(option.opts, key=len)
        if option.is_flag and option.name and option.name.startswith("no_"):  # --no-align for `align=False`
            message = message.replace(f"`{option.name[3:]}=False`", flag)
        if option.is_flag:
            off = max(option.secondary_opts, key=len) if option.secondary_opts else f"no {flag}"
            message = re.sub(rf"`{name}=True`", flag, message)
            message = re.sub(rf"`{name}=False`", off, message)
        message = re.sub(rf"`{name}=([^`]*)`", lambda m, flag=flag: f"{flag} {m.group(1)}", message)
        message = message.replace(f"`{option.name}`", flag)
    return message


def _show_version(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    """``--version``: print the version and exit (the package metadata is read only then)."""
    if value and not ctx.resilient_parsing:
        from robocodraw import __version__

        click.echo(f"robocodraw, version {__version__}")
        ctx.exit()


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--version", is_flag=True, expose_value=False, is_eager=True, callback=_show_version,
              help="Show the version and exit.")
@click.option("-v", "--verbose", is_flag=True, help="Print details of each stage.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")
def cli(verbose: bool, quiet: bool) -> None:
    """Turn a face photo into a portrait (or the paper's cartoon avatar) and draw it with a robot arm or pen plotter."""
    VERBOSITY.level = 0 if quiet else 2 if verbose else 1


def _sketch_commands() -> list[click.Command]:
    from robocodraw.cli.sketch import sketch

    return [sketch]


def _style_commands() -> list[click.Command]:
    from robocodraw.cli.style import avatar_command, eval_gan_command, export_model_command, make_avatars_command, train_command

    return [make_avatars_command, train_command, eval_gan_command, avatar_command, export_model_command]


def _robot_commands() -> list[click.Command]:
    from robocodraw.cli.robot import COMMANDS

    return list(COMMANDS)


def _portrait_commands() -> list[click.Command]:
    from robocodraw.cli.portrait import eval_portrait_command, score_sheet_command

    return [eval_portrait_command, score_sheet_command]


def _plan_commands() -> list[click.Command]:
    from robocodraw.cli.plan import plan

    return [plan]


def _gtsp_commands() -> list[click.Command]:
    from robocodraw.cli.gtsp import gtsp

    return [gtsp]


def _draw_commands() -> list[click.Command]:
    from robocodraw.cli.draw import draw

    return [draw]


def _bench_commands() -> list[click.Command]:
    from robocodraw.cli.bench import bench

    return [bench]


def _twin_commands() -> list[click.Command]:
    from robocodraw.cli.twin import COMMANDS

    return list(COMMANDS)


def _serve_commands() -> list[click.Command]:
    from robocodraw.cli.serve import serve

    return [serve]


#: Command name -> a function that imports the module defining it and returns that module's commands.
LAZY_COMMANDS = {
    "sketch": _sketch_commands,
    "make-avatars": _style_commands,
    "train": _style_commands,
    "eval-gan": _style_commands,
    "avatar": _style_commands,
    "export-model": _style_commands,
    "run": _robot_commands,
    "resume": _robot_commands,
    "estimate": _robot_commands,
    "calibrate": _robot_commands,
    "export": _robot_commands,
    "eval-portrait": _portrait_commands,
    "score-sheet": _portrait_commands,
    "plan": _plan_commands,
    "gtsp": _gtsp_commands,
    "draw": _draw_commands,
    "bench": _bench_commands,
    "serve": _serve_commands,
    "twin": _twin_commands,
}


def main() -> None:
    """Run the command line (console script ``robocodraw``).

    A usage error (an unknown option, a missing argument, a value out of range) is one line,
    ``error: ... (see 'robocodraw CMD --help')``, and exit status 2, like every other bad input.
    """
    try:
        code = cli.main(prog_name="robocodraw", standalone_mode=False)
    except click.exceptions.NoArgsIsHelpError as exc:  # bare ``robocodraw``: the help, as before
        click.echo(exc.ctx.get_help() if exc.ctx else "", err=True)
        sys.exit(2)
    except click.UsageError as exc:
        where = exc.ctx.command_path if exc.ctx else "robocodraw"
        error(f"{' '.join(exc.format_message().split())} (see '{where} --help')")
        sys.exit(2)
    except click.ClickException as exc:
        error(" ".join(exc.format_message().split()))
        sys.exit(2)
    except click.Abort:
        if not sys.stdin.isatty():  # a question met a closed or piped input (click raises Abort on EOF too)
            error("a question needs an answer and the input is not a terminal: "
                  "run the command in a terminal, or answer it with --yes where the command has it")
            sys.exit(2)
        error("interrupted")
        sys.exit(130)
    sys.exit(code if isinstance(code, int) else 0)
