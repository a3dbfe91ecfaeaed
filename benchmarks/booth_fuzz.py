"""The booth's API fuzzed longer: tests/test_booth_fuzz.py (schemathesis from the booth's OpenAPI schema) with 300 examples per endpoint.

Every endpoint but the two event streams, with and without the operator token: no 500, no
traceback in a response, nothing written outside the runs folder. ``make test`` runs the same
tests with 15 examples.

Run: ``.venv/bin/python benchmarks/booth_fuzz.py [--examples N] [--no-write]``; writes the
``booth-fuzz`` section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, publish  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=300)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    start = time.time()
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/test_booth_fuzz.py"],
                          cwd=ROOT, capture_output=True, text=True, env=os.environ | {"ROBOCODRAW_FUZZ_EXAMPLES": str(args.examples)})
    summary = (re.findall(r"\d+ (?:passed|failed)[^\n]*", done.stdout) or ["no result"])[-1]
    lines = ["## The booth's API fuzzed (`benchmarks/booth_fuzz.py`)", "",
             f"Machine: {machine()}; git {git_revision()}; {time.time() - start:.0f} s.", "",
             f"schemathesis, {args.examples} examples per endpoint with the operator token and {max(1, args.examples // 2)} "
             f"without (every endpoint but the two event streams): {summary}; "
             + ("no server error, no traceback, nothing written outside the runs folder." if done.returncode == 0
                else "**failures**: see the test output.")]
    publish("booth-fuzz", lines, not args.no_write)
    if done.returncode != 0:
        print(done.stdout[-4000:])
        raise SystemExit(1)


if __name__ == "__main__":
    main()
