"""``robocodraw sketch IMAGE --out DIR``: contours and ordered strokes of an image."""

from __future__ import annotations

import time
from pathlib import Path

import click

from robocodraw.cli.options import FiniteFloat, WholeNumber
from robocodraw.cli.output import debug, info
from robocodraw.cli.plan import SOLVER_NAMES
from robocodraw.pipeline.sketch import sketch_image, write_sketch_outputs

EDGE_CHOICES = ("fdog", "xdog")


@click.command()
@click.argument("image", type=click.Path(path_type=Path))
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=Path), help="Folder for the outputs.")
@click.option("--edges", type=click.Choice(EDGE_CHOICES), default="fdog", show_default=True,
              help="Line filter: flow-based DoG (smooth, coherent) or XDoG (fast).")
@click.option("--shading/--no-shading", default=False, show_default=True, help="Hatch dark filled regions (hair).")
@click.option("--sigma-c", type=FiniteFloat(0.0, 50.0), default=1.0, show_default=True, help="FDoG: σ_c of the DoG across the flow.")
@click.option("--sigma-m", type=FiniteFloat(0.0, 100.0), default=3.0, show_default=True, help="FDoG: σ_m along the flow.")
@click.option("--rho", type=FiniteFloat(), default=0.99, show_default=True, help="FDoG: weight ρ of the surround Gaussian.")
@click.option("--tau", type=FiniteFloat(), default=0.7, show_default=True,
              help="FDoG: threshold τ (line where H < 0 and 1 + tanh(H) < τ, H on the 0-255 scale).")
@click.option("--iterations", type=WholeNumber(1, 20), default=2, show_default=True, help="FDoG: passes of iterated FDoG.")
@click.option("--etf-radius", type=WholeNumber(1, 50), default=5, show_default=True, help="ETF: kernel radius μ.")
@click.option("--etf-passes", type=WholeNumber(0, 20), default=3, show_default=True, help="ETF: refinement passes.")
@click.option("--xdog-epsilon", type=FiniteFloat(), default=0.2, show_default=True, help="XDoG: darkness threshold ε.")
@click.option("--hatch-spacing", type=FiniteFloat(0.0, 1000.0), default=8.0, show_default=True, help="Shading: px between hatch lines.")
@click.option("--hatch-threshold", type=FiniteFloat(0.0, 255.0), default=64.0, show_default=True,
              help="Shading: regions darker than this (0-255) are hatched.")
@click.option("--min-length", type=FiniteFloat(0.0, 1e6), default=3.0, show_default=True, help="Drop strokes shorter than this (px).")
@click.option("--spur-length", type=WholeNumber(0, 10000), default=2, show_default=True, help="Prune side branches shorter than this (px).")
@click.option("--join-distance", type=FiniteFloat(0.0, 1e4), default=3.0, show_default=True, help="Join stroke ends this close (px).")
@click.option("--centre-width", type=WholeNumber(0, 1000), default=5, show_default=True,
              help="Dark lines at most this wide (px) are drawn once along their centre, not round both sides (0: off).")
@click.option("--smooth", "smoothing", type=FiniteFloat(0.0, 100.0), default=1.5, show_default=True,
              help="Smooth the pixel staircase of each stroke (Gaussian σ in points; 0 = follow every pixel).")
@click.option("--plan", "plan_solver", type=click.Choice(SOLVER_NAMES), default=None,
              help="Also plan the drawing path with this solver: DIR/plan.json, DIR/plan.svg.")
@click.option("--simplify", "simplify_tolerance", type=FiniteFloat(0.0, 1e4), default=0.25, show_default=True,
              help="Ramer-Douglas-Peucker tolerance (px); 0 keeps every pixel.")
def sketch(image: Path, out_dir: Path, edges: str, shading: bool, sigma_c: float, sigma_m: float, rho: float,
           tau: float, iterations: int, etf_radius: int, etf_passes: int, xdog_epsilon: float, hatch_spacing: float,
           hatch_threshold: float, min_length: float, spur_length: int, join_distance: float, centre_width: int,
           smoothing: float, simplify_tolerance: float, plan_solver: str | None) -> None:
    """Trace IMAGE into contours and ordered strokes.

    Writes DIR/contours.png (binary line image), DIR/strokes.json (polylines in pixels),
    DIR/sketch.svg (one polyline per stroke) and DIR/preview.png (strokes in colour over the
    faded input, and over the contours).
    """
    from robocodraw.contours import CentreLineConfig, ETFConfig, FDoGConfig, HatchConfig, XDoGConfig
    from robocodraw.images import load_gray
    from robocodraw.strokes import StrokeConfig

    start = time.perf_counter()
    fdog_config = FDoGConfig(sigma_c=sigma_c, sigma_m=sigma_m, rho=rho, tau=tau, iterations=iterations,
                             etf=ETFConfig(radius=etf_radius, passes=etf_passes))
    xdog_config = XDoGConfig(epsilon=xdog_epsilon)
    hatch_config = HatchConfig(spacing=hatch_spacing, dark_threshold=hatch_threshold)
    stroke_config = StrokeConfig(min_length=min_length, spur_length=spur_length, join_distance=join_distance,
                                 smoothing=smoothing, simplify_tolerance=simplify_tolerance)
    gray = load_gray(image)
    debug(f"loaded {image}: {gray.shape[1]}x{gray.shape[0]} in {time.perf_counter() - start:.2f} s")
    timings: dict[str, float] = {}
    lines, drawing = sketch_image(gray, edges=edges, shading=shading, fdog_config=fdog_config, xdog_config=xdog_config,
                                  hatch_config=hatch_config, stroke_config=stroke_config,
                                  centre_config=CentreLineConfig(max_width=centre_width), source=str(image),
                                  timings=timings)
    info(f"contours ({edges}{', shading' if shading else ''}): {int(lines.sum())} line pixels in {timings['contours']:.2f} s")
    info(f"strokes: {len(drawing)} strokes, {drawing.n_points} points, {drawing.length():.0f} px of pen-down "
         f"in {timings['strokes']:.3f} s")
    paths = write_sketch_outputs(out_dir, gray, lines, drawing)
    for path in paths.values():
        debug(f"wrote {path}")
    if plan_solver is not None:
        from robocodraw.planning import Solver, save_plan
        from robocodraw.planning.layers import plan_layers

        plan = plan_layers(drawing, Solver(plan_solver))
        paths["plan"] = save_plan(plan, out_dir)
        info(f"plan ({plan.solver}): cost {plan.cost:.0f} px, {plan.lifts} lifts, {plan.travel_px:.0f} px pen-up travel "
             f"in {plan.seconds:.2f} s")
    info(f"wrote {', '.join(p.name for p in paths.values())} to {out_dir} ({time.perf_counter() - start:.2f} s in all)")
