"""``robocodraw plan STROKES.json --out DIR``: order and orient the strokes (drawing-path optimisation)."""

from __future__ import annotations

import math
from pathlib import Path

import click

from robocodraw.cli.options import SECONDS, SEED, FiniteFloat
from robocodraw.cli.output import debug, info, progress_bar, warn
from robocodraw.errors import RobocodrawError

SOLVER_NAMES = (  # the values of robocodraw.planning.Solver (kept here so --help needs no numba)
    "auto", "sparse", "greedy", "greedy-2opt", "greedy-lk", "rkga-2opt", "rkga-lk", "lkh", "exact")
DEFAULT_SOLVER_NAME = "auto"
SOLVER_HELP = ("auto: sparse for the pixel and time objectives; sparse: k-d tree candidates, greedy matching, "
               "2-opt/or-opt iterated local search (any size, MIT); greedy: nearest endpoint; -2opt/-lk: with "
               "local search; rkga-*: the paper's genetic algorithm; exact: MILP optimum (small drawings); "
               "lkh: LKH-3, optional (pip install 'robocodraw[lkh]'), its licence allows academic and "
               "non-commercial use only.")


def parse_home(text: str | None) -> tuple[float, float] | None:
    """``"X,Y"`` -> ``(x, y)``; ``None`` stays ``None`` (bottom-left corner)."""
    if text is None:
        return None
    parts = text.replace(" ", "").split(",")
    try:
        x, y = (float(p) for p in parts)
    except ValueError:
        raise RobocodrawError(f"--home must be X,Y (two numbers), got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise RobocodrawError(f"--home must be finite, got {text!r}")
    return x, y


@click.command("plan")
@click.argument("strokes_file", type=click.Path(path_type=Path))
@click.option("--solver", type=click.Choice(SOLVER_NAMES), default=DEFAULT_SOLVER_NAME, show_default=True,
              help=SOLVER_HELP)
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the randomised solvers.")
@click.option("--time-limit", type=SECONDS, default=None,
              help="Seconds for the search [default: by size: 0.08 s at 74 strokes, 3 s at 500, 14 s at 2000, "
                   "9 s at 10^4, 40 s at 10^5]; the construction and first local optimum always finish.")
@click.option("--lift-cost", type=FiniteFloat(0.0, 1e6), default=30.0, show_default=True, help="Cost of a pen lift (pixels).")
@click.option("--lift-threshold", type=FiniteFloat(0.0, 1e6), default=3.0, show_default=True,
              help="Gaps up to this many pixels are drawn without a lift.")
@click.option("--home", type=str, default=None, help="Pen start/end point X,Y in pixels [default: bottom-left 0,H].")
@click.option("--objective", type=click.Choice(("pixels", "time")), default="pixels", show_default=True,
              help="pixels: travel + lift cost (the paper); time: robot seconds from the motion model.")
@click.option("--plotter", type=click.Choice(("grbl", "axidraw")), default=None,
              help="With --objective time: seconds on this pen plotter (drawing fitted to an A4 page) instead of the UR arm.")
@click.option("--board", "board_file", type=click.Path(path_type=Path), default=None,
              help="With --objective time: the UR arm's board.toml (default: the built-in board).")
@click.option("--layer-order", default=None, help="Layers in drawing order, e.g. 2,1 (default ascending: contours, then shading).")
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=Path), help="Folder for plan.json and plan.svg.")
def plan(strokes_file: Path, solver: str, seed: int, time_limit: float | None, lift_cost: float,
         lift_threshold: float, home: str | None, objective: str, plotter: str | None, board_file: Path | None,
         layer_order: str | None, out_dir: Path) -> None:
    """Plan the drawing order and direction of every stroke of STROKES_FILE (strokes.json).

    Each layer (contours, shading) is planned on its own and the layers are drawn one after
    another. Writes DIR/plan.json (order, directions, cost, lifts, pen-up travel and the input
    strokes) and DIR/plan.svg (strokes in layer colours, with pen-up travel dashed and numbered).
    """
    from robocodraw.drawing import Drawing
    from robocodraw.planning import PlanConfig, Solver, save_plan
    from robocodraw.planning.layers import parse_layer_order
    from robocodraw.robot.board import load_board
    from robocodraw.robot.time_plan import plan_for_objective

    if objective != "time" and (plotter is not None or board_file is not None):
        raise RobocodrawError("--plotter and --board price the robot's seconds: add --objective time")
    if plotter is not None and board_file is not None:
        raise RobocodrawError("--board is the UR arm's, --plotter a pen plotter's: give one of them")
    drawing = Drawing.load(strokes_file)
    board = load_board(board_file) if board_file is not None else None
    config = PlanConfig(lift_cost=lift_cost, lift_threshold=lift_threshold, home=parse_home(home), seed=seed,
                        time_limit=time_limit, objective=objective)
    debug(f"planning {len(drawing)} strokes with {solver}")
    with progress_bar("planning (% of the time limit)", 100) as update:
        result = plan_for_objective(drawing, Solver(solver), config, board=board, plotter=plotter,
                                    layer_order=parse_layer_order(layer_order),
                                    progress=lambda used, cost: update(int(100 * used), 100))
    path = save_plan(result, out_dir)
    unit = "s" if objective == "time" else "px"
    if result.solver != solver and solver != "auto":
        warn(f"{solver} found no tour within the time limit; the plan is {result.solver}'s (give it a longer --time-limit)")
    info(f"{result.solver}: {len(drawing)} strokes, cost {result.cost:.2f} {unit}, {result.lifts} lifts, "
         f"{result.travel_px:.0f} px pen-up travel, in {result.seconds:.2f} s")
    info(f"wrote {path} and {path.with_name('plan.svg')}")
