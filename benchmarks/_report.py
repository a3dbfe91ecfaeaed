"""Shared by the benchmark scripts: machine description, a section of docs/benchmarks.md, a free local port."""

from __future__ import annotations

import re
import socket
from pathlib import Path

from robocodraw.machine import git_revision, machine

__all__ = ["REPORT", "free_port", "git_revision", "machine", "write_section"]

REPORT = Path(__file__).resolve().parent.parent / "docs" / "benchmarks.md"
HEADER = "# Benchmarks\n\nEach section is written by the script named in it; rerun the script to refresh it.\n"


def write_section(name: str, body: str) -> Path:
    """Replace (or append) the section ``name`` of docs/benchmarks.md with ``body`` (markdown)."""
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    text = REPORT.read_text() if REPORT.exists() else HEADER
    begin, end = f"<!-- BEGIN {name} -->", f"<!-- END {name} -->"
    block = f"{begin}\n{body.rstrip()}\n{end}"
    pattern = re.compile(re.escape(begin) + ".*?" + re.escape(end), re.S)
    text = pattern.sub(lambda _: block, text) if pattern.search(text) else text.rstrip() + "\n\n" + block + "\n"
    tmp = REPORT.with_suffix(".tmp")
    tmp.write_text(text)
    tmp.replace(REPORT)
    return REPORT


def publish(name: str, lines: list[str], write: bool) -> None:
    """Print a report and, when ``write``, put it into section ``name`` of docs/benchmarks.md."""
    text = "\n".join(lines)
    if write:
        write_section(name, text)
    print(text)


def table(columns: list[str], rows: list[str]) -> list[str]:
    """A markdown table: the header of ``columns``, its rule, then the ``rows`` (already formatted)."""
    return ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns), *rows]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free now (for a benchmark's own server)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
