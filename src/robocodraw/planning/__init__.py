"""Drawing-path optimisation: the paper's GTSP (a stroke's two directions form a cluster) solved by
greedy search, 2-opt / Lin–Kernighan local search, the paper's random-key GA, LKH-3 and an exact
MILP, with a Held–Karp lower bound; plus general GTSPs from GTSPLIB files.

Public API: :class:`Solver`, :data:`DEFAULT_SOLVER`, :class:`PlanConfig`, :class:`Plan`,
:func:`plan_drawing`, :func:`save_plan`, :func:`load_plan`, :func:`plan_to_svg`,
:func:`solve_gtsp`, :func:`read_gtsp`. The robot's seconds as an objective (the board's prices) are
:func:`robocodraw.robot.time_plan.plan_for_time`: the planner itself knows no robot.
"""

from robocodraw.drawing import Plan, plan_to_svg
from robocodraw.planning.gtsp import GTSPResult, solve_gtsp
from robocodraw.planning.gtsplib import GTSPInstance, parse_gtsp, read_gtsp
from robocodraw.planning.plan import PlanConfig, load_plan, plan_drawing, save_plan
from robocodraw.planning.problem import Problem, TransitionCost, drawing_problem, gtsp_problem, pixel_cost
from robocodraw.planning.rkga import RKGAConfig
from robocodraw.planning.solvers import DEFAULT_SOLVER, Solver, SolveResult, solve

__all__ = [
    "DEFAULT_SOLVER",
    "GTSPInstance",
    "GTSPResult",
    "Plan",
    "PlanConfig",
    "Problem",
    "RKGAConfig",
    "SolveResult",
    "Solver",
    "TransitionCost",
    "drawing_problem",
    "gtsp_problem",
    "load_plan",
    "parse_gtsp",
    "pixel_cost",
    "plan_drawing",
    "plan_to_svg",
    "read_gtsp",
    "save_plan",
    "solve",
    "solve_gtsp",
]
