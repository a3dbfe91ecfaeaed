"""What the command line prints: messages at a verbosity level and progress bars."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

ProgressCallback = Callable[[int, int], None]


@dataclass
class Verbosity:
    """Verbosity of this process: 0 quiet, 1 normal, 2 verbose."""

    level: int = 1


VERBOSITY = Verbosity()


def info(message: str) -> None:
    """Print a normal message to stdout unless ``--quiet``."""
    if VERBOSITY.level >= 1:
        print(message, flush=True)


def debug(message: str) -> None:
    """Print a detail to stderr with ``--verbose`` only."""
    if VERBOSITY.level >= 2:
        print(message, file=sys.stderr, flush=True)


def warn(message: str) -> None:
    """Print a ``WARNING:`` line to stderr (always, also with ``--quiet``)."""
    print(f"WARNING: {message}", file=sys.stderr, flush=True)


def error(message: str) -> None:
    """Print a one-line error to stderr (always)."""
    print(f"error: {message}", file=sys.stderr, flush=True)


@contextmanager
def progress_bar(description: str, total: int | None = None) -> Iterator[ProgressCallback]:
    """A progress bar with time remaining; yields ``update(done, total)``.

    Quiet runs and non-terminal outputs get no animated bar (verbose runs get a line per
    10 % on stderr instead), so logs stay readable.
    """
    if VERBOSITY.level == 0:
        yield lambda done, total=0: None
        return
    if not sys.stderr.isatty():
        last = [-1]

        def update_plain(done: int, total_: int = total or 0) -> None:
            if VERBOSITY.level >= 2 and total_:
                tenth = int(10 * done / total_)
                if tenth != last[0]:
                    last[0] = tenth
                    print(f"{description}: {done}/{total_}", file=sys.stderr, flush=True)

        yield update_plain
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with Progress(*columns, transient=False) as bar:
        task = bar.add_task(description, total=total)

        def update(done: int, total_: int | None = None) -> None:
            bar.update(task, completed=done, total=total_ if total_ is not None else total)

        yield update
