"""Layers through planning: each layer (pen) of a drawing planned on its own, layers in a chosen order.

A plotter draws one layer, then pauses for a pen change, then draws the next; so the strokes of a
layer are drawn together and the planner orders them within their layer. :func:`plan_layers`
calls :func:`robocodraw.planning.plan_drawing` once per layer (each layer's tour starts and ends
at home) and joins the tours in ``layer_order``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from robocodraw.drawing import Drawing, Plan
from robocodraw.errors import RobocodrawError


def parse_layer_order(text: str | None) -> list[int] | None:
    """``"2,1"`` -> ``[2, 1]``; ``None`` stays ``None`` (ascending)."""
    if text is None:
        return None
    try:
        return [int(part) for part in text.replace(" ", "").split(",")]
    except ValueError:
        raise RobocodrawError(f"the `layer_order` must be layer numbers separated by commas, e.g. 1,2; got {text!r}") from None


def plan_layers(drawing: Drawing, solver=None, *, config=None, transition_cost=None, layer_order: Sequence[int] | None = None,
                progress=None) -> Plan:
    """Plan every layer of a drawing on its own and draw the layers one after another.

    Parameters
    ----------
    drawing : Drawing or path-like
        Strokes with their layers (a drawing with one layer is planned as by ``plan_drawing``), or
        the ``strokes.json`` file that :meth:`Drawing.save` writes.
    solver : Solver, optional
        Algorithm (default: :data:`robocodraw.planning.DEFAULT_SOLVER`).
    config : PlanConfig, optional
        Lift cost and threshold, home, seed, time limit (the same for every layer).
    transition_cost : callable, optional
        As for :func:`robocodraw.planning.plan_drawing`.
    layer_order : sequence of int, optional
        The drawing's layers in drawing order (default: ascending).
    progress : callable, optional
        As for :func:`robocodraw.planning.plan_drawing` (each layer reports from 0 to 1).

    Returns
    -------
    Plan
        ``order`` draws the layers in ``layer_order``; ``cost`` and ``seconds`` are the sums over
        the layers, ``lifts`` and ``travel_px`` are measured on the joined plan.

    Raises
    ------
    RobocodrawError
        If ``layer_order`` does not list each of the drawing's layers once, or ``drawing`` is
        neither a :class:`Drawing` nor a readable strokes file.
    """
    from robocodraw.planning.plan import PlanConfig, measure_plan, plan_drawing
    from robocodraw.planning.solvers import DEFAULT_SOLVER

    if isinstance(drawing, (str, os.PathLike)):
        drawing = Drawing.load(drawing)
    if not isinstance(drawing, Drawing):
        raise RobocodrawError(f"expected a Drawing or the path of a strokes file, got {type(drawing).__name__}")

    config = config or PlanConfig()
    solver = DEFAULT_SOLVER if solver is None else solver
    present = drawing.layer_ids()
    order_of_layers = list(layer_order) if layer_order is not None else present
    if sorted(order_of_layers) != present:
        raise RobocodrawError(f"the `layer_order` {','.join(map(str, order_of_layers))} must list each of the drawing's layers "
                              f"{','.join(map(str, present))} once")
    if len(present) <= 1:
        plan = plan_drawing(drawing, solver, config, transition_cost, progress)
        plan.layer_order = order_of_layers
        return plan
    order: list[int] = []
    rev: list[bool] = []
    cost = seconds = 0.0
    parts = []
    for layer in order_of_layers:
        sub, index = drawing.layer(layer)
        part = plan_drawing(sub, solver, config, transition_cost, progress)
        order += [index[i] for i in part.order]
        rev += part.reversed
        cost += part.cost
        seconds += part.seconds
        parts.append(part)
    first = parts[0]
    plan = Plan(drawing, order, rev, cost, 0, 0.0, seconds, first.solver, first.seed, first.home, first.objective, order_of_layers)
    measure_plan(plan, config.lift_threshold)
    return plan
