"""The vpype plug-in: ``vpype robocodraw photo.jpg ...`` and ``vpype robocodraw-sketch image.png ...``.

Registered through the ``vpype.plugins`` entry point, so that every vpype command applies to the
result, e.g. ``vpype robocodraw photo.jpg linemerge layout a4 gwrite --profile gcode out.gcode``.
Each command adds the planned drawing to the pipeline's document as new layers, one per pen
(``contours``, ``shading``), each in its drawing order. The module imports only click and vpype;
robocodraw's stages load when a command runs (vpype loads every plug-in at start-up).
"""

from __future__ import annotations

import click
import vpype
import vpype_cli

SIZE_HELP = "Longer side of the drawing (vpype units: 15cm, 6in, 400, ...)."
SOLVER_HELP = "Path planner (see 'robocodraw plan --help'); default: robocodraw's best."


def add_plan(document: vpype.Document, plan, size_px: float) -> vpype.Document:
    """Add a plan's layers to ``document``, the drawing's longer side ``size_px`` (vpype's CSS pixels).

    Each pen's strokes (a run of drawn strokes on one layer) go to a new layer (the first free
    layer numbers), named and coloured as in robocodraw's exports.
    """
    from robocodraw.robot.export import MM, PageLayout, plan_document
    from robocodraw.robot.plan import PlanStrokes

    strokes = PlanStrokes.from_plan(plan)
    size_mm = size_px / MM
    scale = size_mm / max(strokes.width, strokes.height)
    page = f"{strokes.width * scale:.9g}x{strokes.height * scale:.9g}"
    drawn = plan_document(strokes, PageLayout(page, size_mm=size_mm * (1 - 1e-9), margin_mm=0.0))
    for layer_id in sorted(drawn.layers):
        target = document.free_id()
        document.add(drawn.layers[layer_id], target, with_metadata=True)
    return document


def _plan(drawing, solver: str | None):
    from robocodraw.planning import Solver
    from robocodraw.planning.layers import plan_layers

    try:
        chosen = Solver(solver) if solver else None
    except ValueError:
        raise click.BadParameter(f"unknown solver '{solver}': use one of {', '.join(s.value for s in Solver)}", param_hint="--solver") from None
    return plan_layers(drawing, chosen)


def _one_line(call):
    """Run ``call()``; a robocodraw error becomes click's one-line ``Error:`` message."""
    from robocodraw.errors import RobocodrawError

    try:
        return call()
    except RobocodrawError as exc:
        raise click.ClickException(" ".join(str(exc).split())) from None


@click.command("robocodraw")
@click.argument("photo", type=click.Path(dir_okay=False))
@click.option("-s", "--size", type=vpype_cli.LengthType(), default="15cm", show_default=True, help=SIZE_HELP)
@click.option("--shading/--no-shading", default=False, show_default=True, help="Hatch dark regions (hair) on a layer of their own.")
@click.option("--no-align", is_flag=True, help="Use the whole photo instead of detecting and aligning the face.")
@click.option("--solver", default=None, help=SOLVER_HELP)
@vpype_cli.global_processor
def robocodraw_command(document: vpype.Document, photo: str, size: float, shading: bool, no_align: bool, solver: str | None) -> vpype.Document:
    """Photo -> cartoon avatar (AvatarGAN) -> FDoG contours -> strokes -> planned drawing, as new layers."""

    def run():
        from robocodraw.images import load_rgb
        from robocodraw.pipeline.draw import DrawConfig, draw_photo

        result = draw_photo(load_rgb(photo), config=DrawConfig(solver=solver, shading=shading, align=not no_align))
        return add_plan(document, result.plan if solver is None else _plan(result.drawing, solver), size)

    return _one_line(run)


@click.command("robocodraw-sketch")
@click.argument("image", type=click.Path(dir_okay=False))
@click.option("-s", "--size", type=vpype_cli.LengthType(), default="15cm", show_default=True, help=SIZE_HELP)
@click.option("--shading/--no-shading", default=False, show_default=True, help="Hatch dark regions on a layer of their own.")
@click.option("--edges", type=click.Choice(("fdog", "xdog")), default="fdog", show_default=True, help="Line filter.")
@click.option("--solver", default=None, help=SOLVER_HELP)
@vpype_cli.global_processor
def sketch_command(document: vpype.Document, image: str, size: float, shading: bool, edges: str, solver: str | None) -> vpype.Document:
    """Any image -> contours (FDoG or XDoG) -> strokes -> planned drawing, as new layers."""

    def run():
        from robocodraw.images import load_gray
        from robocodraw.pipeline.sketch import sketch_image

        _, drawing = sketch_image(load_gray(image), edges=edges, shading=shading, source=image)
        return add_plan(document, _plan(drawing, solver), size)

    return _one_line(run)


robocodraw_command.help_group = "Plugins"
sketch_command.help_group = "Plugins"
