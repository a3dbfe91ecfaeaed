"""Plans for the fewest robot seconds (the ``time`` objective), on the board the caller draws on.

The planner (:mod:`robocodraw.planning`) knows strokes and costs, not robots; this module gives it
the robot's prices: :func:`time_transition_cost` (lift, travel and lower by the pen-up distance on
a board) and :func:`plan_for_time`, which refines the plan under
:func:`~robocodraw.robot.time_prices.time_cost_matrix` (pen-down joins priced by their corners).
:func:`plan_for_objective` is what ``robocodraw plan`` runs: the paper's pixel objective, or the
seconds of a UR arm on its board or of a pen plotter.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from robocodraw.drawing import Drawing, Plan
from robocodraw.planning import DEFAULT_SOLVER, PlanConfig, Solver, TransitionCost
from robocodraw.planning.layers import plan_layers
from robocodraw.planning.plan import measure_plan
from robocodraw.planning.refine import MAX_REFINE_STROKES, refine_order, tour_cost
from robocodraw.planning.solvers import default_time_limit
from robocodraw.planning.sparse import Progress
from robocodraw.robot.board import BoardConfig, default_board
from robocodraw.robot.time_prices import time_cost_matrix, transition_prices


def time_transition_cost(width: int, height: int, board: BoardConfig | None = None) -> TransitionCost:
    """Robot seconds per transition (lift, travel, lower) on a board.

    Parameters
    ----------
    width, height : int
        The drawing's size in pixels (it is fitted to the board's layout).
    board : BoardConfig, optional
        The board, layout, pen and motion (default: :func:`~robocodraw.robot.board.default_board`).

    Returns
    -------
    callable
        ``cost(a, b)`` -> seconds from each point of ``a`` ``(n, 2)`` to each of ``b`` (smooth
        motion: blended lifts).
    """
    board = board or default_board()

    def cost(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return transition_prices(a, b, width, height, board)

    return cost


def plan_for_time(drawing: Drawing, solver: Solver = DEFAULT_SOLVER, *, board: BoardConfig | None = None,
                  config: PlanConfig | None = None, layer_order: list[int] | None = None,
                  progress: Progress | None = None) -> Plan:
    """Plan for the fewest robot seconds on a board (the ``time`` objective).

    The solver prices each transition with :func:`time_transition_cost`; the plan is then refined
    by :func:`~robocodraw.planning.refine.refine_order` under
    :func:`~robocodraw.robot.time_prices.time_cost_matrix`, which also prices each pen-down join by
    the corner the arm runs through there (drawings of up to
    :data:`~robocodraw.planning.refine.MAX_REFINE_STROKES` strokes).

    Parameters
    ----------
    drawing : Drawing
    solver : Solver
    board : BoardConfig, optional
        Where and how the arm draws (default: :func:`~robocodraw.robot.board.default_board`): a
        larger board, a slower pen or another lift height changes the prices, and so the plan.
    config : PlanConfig, optional
        Its ``objective`` is set to ``"time"``.
    layer_order, progress
        As for :func:`~robocodraw.planning.layers.plan_layers`.

    Returns
    -------
    Plan
        ``cost`` in seconds of transitions (joins: what they add to the drawing time);
        ``seconds`` includes the refinement. Without a ``config.time_limit``, the default engine on
        a drawing of one layer gets its default limit less the seconds spent pricing the joins (at
        least half of it).
    """
    board = board or default_board()
    config = replace(config or PlanConfig(), objective="time")
    refine = 0 < len(drawing) <= MAX_REFINE_STROKES
    t0 = time.perf_counter()
    if refine:
        home = config.home if config.home is not None else (0.0, float(drawing.height))
        cost = time_cost_matrix(drawing.strokes, drawing.width, drawing.height, home, board)
        one_sparse_solve = Solver(solver) in (Solver.AUTO, Solver.SPARSE) and len(drawing.layer_ids()) <= 1
        if config.time_limit is None and one_sparse_solve:  # the solver and the refinement share the default budget
            budget = default_time_limit(len(drawing) + 1) - (time.perf_counter() - t0)
            config = replace(config, time_limit=max(budget, 0.5 * default_time_limit(len(drawing) + 1)))
    matrix_seconds = time.perf_counter() - t0
    plan = plan_layers(drawing, solver, config=config, transition_cost=time_transition_cost(drawing.width, drawing.height, board),
                       layer_order=layer_order, progress=progress)
    if not refine:
        return plan
    t0 = time.perf_counter()
    layers = [drawing.layers[s] for s in plan.order]
    starts = [i for i in range(len(layers)) if i == 0 or layers[i] != layers[i - 1]]
    blocks = list(zip(starts, starts[1:] + [len(layers)]))
    plan.order, plan.reversed = refine_order(plan.order, plan.reversed, cost, blocks)
    plan.cost = tour_cost(plan.order, plan.reversed, cost)
    measure_plan(plan, config.lift_threshold)
    plan.seconds += matrix_seconds + time.perf_counter() - t0
    return plan


def plan_for_objective(drawing: Drawing, solver: Solver = DEFAULT_SOLVER, config: PlanConfig | None = None, *,
                       board: BoardConfig | None = None, plotter: str | None = None,
                       layer_order: list[int] | None = None, progress: Progress | None = None) -> Plan:
    """Plan a drawing for ``config.objective``: pixels (travel + lifts, the paper), or seconds.

    Parameters
    ----------
    drawing : Drawing
    solver : Solver
    config : PlanConfig, optional
        ``objective`` ``"pixels"`` or ``"time"``.
    board : BoardConfig, optional
        With the time objective: the UR arm's board (:func:`plan_for_time`).
    plotter : str, optional
        With the time objective: a pen plotter preset (``grbl``, ``axidraw``) instead of the arm,
        the drawing fitted to an A4 page.
    layer_order, progress
        As for :func:`~robocodraw.planning.layers.plan_layers`.

    Returns
    -------
    Plan
    """
    config = config or PlanConfig()
    if config.objective != "time":
        return plan_layers(drawing, solver, config=config, layer_order=layer_order, progress=progress)
    if plotter is None:
        return plan_for_time(drawing, solver, board=board, config=config, layer_order=layer_order, progress=progress)
    from robocodraw.robot.export import PageLayout
    from robocodraw.robot.plotter import PlotterModel, plotter_transition_cost

    cost = plotter_transition_cost(PlotterModel.preset(plotter), PageLayout().scale(drawing.width, drawing.height))
    return plan_layers(drawing, solver, config=config, transition_cost=cost, layer_order=layer_order, progress=progress)
