"""Shared test fixtures: paths to ../shared and a command-line runner."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SHARED = REPO.parent / "shared"
#: The portrait shipped in the package (what `make demo` draws): tests that need any face use it,
#: so that a fresh clone runs them without ../shared.
SAMPLE_PHOTO = REPO / "src/robocodraw/data/examples/photo.jpg"


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The read-only ``../shared`` folder; tests that need it are skipped without it."""
    if not SHARED.exists():
        pytest.skip("needs ../shared: the labelled photo sets (hand-placed landmarks, several people) or the GTSPLIB "
                    "instances, which this repository does not ship (docs/develop.md)")
    return SHARED


def run_cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``python -m robocodraw ARGS`` in a subprocess and return the completed process."""
    return subprocess.run(
        [sys.executable, "-m", "robocodraw", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
