"""``robocodraw gtsp FILE.gtsp --solver S``: solve a GTSPLIB instance, print one JSON line."""

from __future__ import annotations

import json
from pathlib import Path

import click

from robocodraw.cli.options import SECONDS, SEED

GTSP_SOLVER_NAMES = ("auto", "greedy", "greedy-2opt", "greedy-lk", "rkga-2opt", "rkga-lk")


@click.command("gtsp")
@click.argument("gtsp_file", type=click.Path(path_type=Path))
@click.option("--solver", type=click.Choice(GTSP_SOLVER_NAMES), default="auto", show_default=True,
              help="Solver (clusters of any size; auto: rkga-lk).")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the randomised solvers.")
@click.option("--time-limit", type=SECONDS, default=None, help="Seconds for the solver [default: by size].")
def gtsp(gtsp_file: Path, solver: str, seed: int, time_limit: float | None) -> None:
    """Solve the Generalized TSP in GTSP_FILE (GTSPLIB format) and print
    {"instance", "cost", "seconds", "tour"} as one JSON line (tour: 1-based node numbers)."""
    from robocodraw.planning import Solver, read_gtsp, solve_gtsp

    result = solve_gtsp(read_gtsp(gtsp_file), Solver(solver), seed=seed, time_limit=time_limit)
    click.echo(json.dumps(result.to_dict()))
