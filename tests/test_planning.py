"""Drawing-path optimisation: optimality on small instances, local search, plans, lifts, bounds."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.planning import (
    Plan,
    PlanConfig,
    Solver,
    drawing_problem,
    load_plan,
    pixel_cost,
    plan_drawing,
    plan_to_svg,
    save_plan,
    solve,
)
from robocodraw.planning.exact import held_karp_bound
from robocodraw.planning.solvers import greedy, improve


def random_strokes(k: int, seed: int, size: float = 256.0) -> list[np.ndarray]:
    """Polylines of 2-20 points, 6 px random-walk steps, clipped to the image (the benchmark's instances)."""
    rng = np.random.default_rng(seed)
    strokes = []
    for _ in range(k):
        n = rng.integers(2, 21)
        steps = rng.normal(0.0, 6.0, (n - 1, 2))
        start = rng.uniform(0, size, 2)
        strokes.append(np.clip(np.vstack([start, start + np.cumsum(steps, axis=0)]), 0, size))
    return strokes


def brute_force(strokes: list[np.ndarray], home, lift_cost=30.0, lift_threshold=3.0) -> float:
    """Optimal cost by enumerating every order and every direction."""
    cost = pixel_cost(lift_cost, lift_threshold)
    starts = np.array([s[0] for s in strokes])
    ends = np.array([s[-1] for s in strokes])
    home = np.asarray(home, float)
    best = np.inf
    k = len(strokes)
    dirs = np.array(list(itertools.product([0, 1], repeat=k)), bool)
    for perm in itertools.permutations(range(k)):
        perm = np.array(perm)
        entry = np.where(dirs[:, :, None], ends[perm][None], starts[perm][None])  # (D, k, 2)
        exit_ = np.where(dirs[:, :, None], starts[perm][None], ends[perm][None])
        a = np.concatenate([np.broadcast_to(home, (len(dirs), 1, 2)), exit_], axis=1).reshape(-1, 2)
        b = np.concatenate([entry, np.broadcast_to(home, (len(dirs), 1, 2))], axis=1).reshape(-1, 2)
        total = cost(a, b).reshape(len(dirs), k + 1).sum(axis=1)
        best = min(best, float(total.min()))
    return best


def recompute_cost(plan: Plan, lift_cost=30.0, lift_threshold=3.0) -> float:
    a, b = plan.transitions()
    return float(pixel_cost(lift_cost, lift_threshold)(a, b).sum())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_solvers_reach_brute_force_optimum_on_six_strokes(seed):
    strokes = random_strokes(6, seed, size=60.0)
    drawing = Drawing(60, 60, strokes)
    optimum = brute_force(strokes, (0.0, 60.0))
    for solver in (Solver.EXACT, Solver.RKGA_LK, Solver.RKGA_2OPT, Solver.LKH):
        plan = plan_drawing(drawing, solver)
        assert plan.cost == pytest.approx(optimum, rel=1e-9), solver
        assert recompute_cost(plan) == pytest.approx(plan.cost)
    for solver in (Solver.GREEDY, Solver.GREEDY_2OPT, Solver.GREEDY_LK):
        assert plan_drawing(drawing, solver).cost >= optimum - 1e-9


def test_exact_milp_matches_metaheuristics_and_bounds_hold_on_18_strokes():
    strokes = random_strokes(18, 7, size=120.0)
    drawing = Drawing(120, 120, strokes)
    exact = plan_drawing(drawing, Solver.EXACT, PlanConfig(time_limit=60))
    rkga = plan_drawing(drawing, Solver.RKGA_LK)
    greedy_plan = plan_drawing(drawing, Solver.GREEDY)
    assert rkga.cost == pytest.approx(exact.cost, rel=1e-6)
    assert exact.cost < greedy_plan.cost
    problem = drawing_problem([s[0] for s in strokes], [s[-1] for s in strokes], (0.0, 120.0), pixel_cost())
    bound = held_karp_bound(problem, upper=greedy_plan.cost)
    assert 0.9 * exact.cost <= bound <= exact.cost + 1e-6


@pytest.mark.parametrize("lin_kernighan", [False, True])
def test_local_search_never_worsens_and_keeps_valid_tours(lin_kernighan):
    strokes = random_strokes(40, 3)
    problem = drawing_problem([s[0] for s in strokes], [s[-1] for s in strokes], (0.0, 256.0), pixel_cost())
    rng = np.random.default_rng(0)
    for _ in range(5):
        order = np.concatenate([[0], 1 + rng.permutation(40)])
        tour = problem.item_start[order] + np.concatenate([[0], rng.integers(0, 2, 40)])
        before = problem.tour_cost(tour)
        after_tour = improve(problem, tour, lin_kernighan)
        problem.check_tour(after_tour)
        assert problem.tour_cost(after_tour) <= before + 1e-9
        # a local optimum stays where it is
        again = improve(problem, after_tour, lin_kernighan)
        assert problem.tour_cost(again) == pytest.approx(problem.tour_cost(after_tour))
    g = greedy(problem)
    assert problem.tour_cost(improve(problem, g, True)) <= problem.tour_cost(g)


def test_better_solvers_are_not_worse_than_greedy():
    drawing = Drawing(256, 256, random_strokes(60, 11))
    costs = {s: plan_drawing(drawing, s).cost for s in (Solver.GREEDY, Solver.GREEDY_2OPT, Solver.GREEDY_LK,
                                                        Solver.RKGA_LK)}
    assert costs[Solver.GREEDY_2OPT] <= costs[Solver.GREEDY] + 1e-9
    assert costs[Solver.GREEDY_LK] <= costs[Solver.GREEDY] + 1e-9
    assert costs[Solver.RKGA_LK] <= min(costs.values()) + 1e-9
    assert costs[Solver.RKGA_LK] < 0.95 * costs[Solver.GREEDY]


def test_plan_is_a_permutation_with_directions_and_oriented_strokes():
    strokes = random_strokes(25, 5)
    drawing = Drawing(256, 256, strokes)
    plan = plan_drawing(drawing, Solver.GREEDY_LK)
    assert sorted(plan.order) == list(range(25))
    assert len(plan.reversed) == 25 and all(isinstance(r, bool) for r in plan.reversed)
    for drawn, i, r in zip(plan.ordered_strokes(), plan.order, plan.reversed):
        expected = strokes[i][::-1] if r else strokes[i]
        np.testing.assert_array_equal(drawn, expected)
    assert plan.home == (0.0, 256.0)
    assert recompute_cost(plan) == pytest.approx(plan.cost)
    a, b = plan.transitions()
    np.testing.assert_array_equal(a[0], [0.0, 256.0])
    np.testing.assert_array_equal(b[-1], [0.0, 256.0])


def test_lift_counting_uses_the_threshold():
    # three horizontal strokes on one row, gaps 2 px then 5 px; home right next to the first
    strokes = [np.array([[10.0, 50.0], [20.0, 50.0]]), np.array([[22.0, 50.0], [30.0, 50.0]]),
               np.array([[35.0, 50.0], [40.0, 50.0]])]
    drawing = Drawing(100, 100, strokes)
    plan = plan_drawing(drawing, Solver.EXACT, PlanConfig(home=(8.0, 50.0), lift_cost=30.0, lift_threshold=3.0))
    # legs: home->10 (2 px, no lift), 20->22 (2, no lift), 30->35 (5, lift), 40->home (32, lift)
    assert plan.lifts == 2
    assert plan.travel_px == pytest.approx(2 + 2 + 5 + 32)
    assert plan.cost == pytest.approx(41 + 2 * 30)
    wide = plan_drawing(drawing, Solver.EXACT, PlanConfig(home=(8.0, 50.0), lift_threshold=6.0))
    assert wide.lifts == 1
    none = plan_drawing(drawing, Solver.EXACT, PlanConfig(home=(8.0, 50.0), lift_cost=0.0))
    assert none.cost == pytest.approx(none.travel_px)


def test_custom_transition_cost_is_used_and_must_be_symmetric():
    strokes = random_strokes(12, 2)
    drawing = Drawing(256, 256, strokes)

    def manhattan(a, b):
        return np.abs(a - b).sum(axis=1)

    plan = plan_drawing(drawing, Solver.EXACT, transition_cost=manhattan)
    a, b = plan.transitions()
    assert plan.cost == pytest.approx(manhattan(a, b).sum())
    other = plan_drawing(drawing, Solver.EXACT)
    assert manhattan(*other.transitions()).sum() >= plan.cost - 1e-9

    def asymmetric(a, b):
        return np.abs(a - b).sum(axis=1) + (a[:, 0] > b[:, 0])

    with pytest.raises(RobocodrawError, match="symmetric"):
        plan_drawing(drawing, Solver.GREEDY, transition_cost=asymmetric)


def test_same_seed_same_plan_and_seed_recorded():
    drawing = Drawing(256, 256, random_strokes(50, 9))
    one = plan_drawing(drawing, Solver.RKGA_2OPT, PlanConfig(seed=4))
    two = plan_drawing(drawing, Solver.RKGA_2OPT, PlanConfig(seed=4))
    assert one.order == two.order and one.reversed == two.reversed and one.cost == two.cost
    assert one.seed == 4 and one.solver == "rkga-2opt"


def test_time_limit_stops_the_search_with_a_valid_plan():
    drawing = Drawing(256, 256, random_strokes(150, 4))
    plan = plan_drawing(drawing, Solver.RKGA_LK, PlanConfig(time_limit=0.05))
    assert sorted(plan.order) == list(range(150))
    assert plan.cost <= plan_drawing(drawing, Solver.GREEDY).cost + 1e-9


def test_degenerate_drawings_give_valid_plans():
    empty = plan_drawing(Drawing(64, 64, []), Solver.RKGA_LK)
    assert empty.order == [] and empty.cost == 0.0 and empty.lifts == 0
    one = plan_drawing(Drawing(64, 64, [np.array([[10.0, 10.0], [20.0, 10.0]])]), Solver.EXACT)
    assert one.order == [0] and one.lifts == 2
    points = [np.array([[5.0, 5.0]]), np.array([[5.0, 5.0]]), np.array([[30.0, 40.0]])]
    for solver in Solver:
        plan = plan_drawing(Drawing(64, 64, points), solver)
        assert sorted(plan.order) == [0, 1, 2]
        assert recompute_cost(plan) == pytest.approx(plan.cost)
    dup = [np.array([[1.0, 1.0], [9.0, 9.0]])] * 5
    plan = plan_drawing(Drawing(64, 64, dup), Solver.RKGA_LK)
    assert sorted(plan.order) == list(range(5))
    with pytest.raises(RobocodrawError, match="NaN"):
        plan_drawing(Drawing(64, 64, [np.array([[np.nan, 1.0], [2.0, 2.0]])]))
    with pytest.raises(RobocodrawError):
        PlanConfig(time_limit=-1)
    with pytest.raises(RobocodrawError):
        PlanConfig(home=(np.inf, 0))


def test_save_and_load_round_trip_and_validation(tmp_path):
    drawing = Drawing(128, 96, random_strokes(10, 1, size=90.0))
    plan = plan_drawing(drawing, Solver.GREEDY_LK, PlanConfig(home=(3.0, 4.0)))
    path = save_plan(plan, tmp_path / "out")
    assert path.name == "plan.json" and (tmp_path / "out" / "plan.svg").is_file()
    back = load_plan(tmp_path / "out")
    assert back.order == plan.order and back.reversed == plan.reversed and back.home == (3.0, 4.0)
    assert back.cost == pytest.approx(plan.cost) and back.lifts == plan.lifts
    assert (back.drawing.width, back.drawing.height) == (128, 96)
    data = plan.to_dict()
    for key in ("solver", "seed", "seconds", "cost", "lifts", "travel_px", "home", "order", "reversed", "width",
                "height", "strokes"):
        assert key in data
    import json

    bad = dict(data, order=data["order"][:-1] + [data["order"][0]])
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    with pytest.raises(RobocodrawError, match="exactly once"):
        load_plan(tmp_path / "bad.json")
    bad = dict(data, reversed=[1] * 10)
    (tmp_path / "bad2.json").write_text(json.dumps(bad))
    with pytest.raises(RobocodrawError, match="booleans"):
        load_plan(tmp_path / "bad2.json")
    (tmp_path / "bad3.json").write_text("{not json")
    with pytest.raises(RobocodrawError, match="not valid JSON"):
        load_plan(tmp_path / "bad3.json")


def test_svg_shows_dashed_numbered_travel():
    drawing = Drawing(64, 64, random_strokes(4, 0, size=60.0))
    svg = plan_to_svg(plan_drawing(drawing, Solver.GREEDY))
    assert svg.startswith("<svg") and svg.count("<polyline") == 4
    assert "stroke-dasharray" in svg and svg.count("<line ") == 5
    assert ">4</text>" in svg


def test_solve_on_problem_directly_reports_cost_of_its_tour():
    strokes = random_strokes(20, 8)
    problem = drawing_problem([s[0] for s in strokes], [s[-1] for s in strokes], (0, 0), pixel_cost())
    result = solve(problem, Solver.GREEDY_LK)
    assert result.tour[0] == 0
    assert result.cost == pytest.approx(problem.tour_cost(result.tour))


def test_only_what_memory_cannot_hold_is_refused(monkeypatch):
    import robocodraw.machine

    drawing = Drawing(100, 100, [np.array([[float(i % 100), float(i // 100)]]) for i in range(5000)])
    monkeypatch.setattr(robocodraw.machine, "available_memory", lambda: 200 * 2**20)
    with pytest.raises(RobocodrawError, match=r"need about .* GB with solver rkga-lk, 0.2 GB is available"):
        plan_drawing(drawing, Solver.RKGA_LK)
    # the default (sparse) engine needs a few hundred bytes per stroke: 5000 strokes fit
    plan = plan_drawing(drawing, config=PlanConfig(time_limit=0.5))
    assert plan.solver == "sparse" and sorted(plan.order) == list(range(5000))


def test_lkh_without_a_tour_in_time_falls_back_instead_of_crashing(monkeypatch, tmp_path):
    from robocodraw.planning import lkh
    from robocodraw.planning.exact import tour_from_points

    strokes = random_strokes(30, 6)
    problem = drawing_problem([s[0] for s in strokes], [s[-1] for s in strokes], (0.0, 0.0), pixel_cost())
    assert tour_from_points(problem, np.zeros(0, np.int64)) is None
    assert tour_from_points(problem, np.arange(5)) is None

    class EmptyLKH:
        @staticmethod
        def solve_problem(params, text):
            return []

    monkeypatch.setattr(lkh, "load_elkai", lambda: EmptyLKH)
    result = solve(problem, Solver.LKH, time_limit=1.0)
    problem.check_tour(result.tour)
    assert result.info["lkh_tour"] is False
    assert result.cost <= problem.tour_cost(improve(problem, greedy(problem), True)) + 1e-9
    # the plan names what made it, and the command says so in one line
    plan = plan_drawing(Drawing(256, 256, strokes), Solver.LKH, PlanConfig(home=(0.0, 0.0), time_limit=1.0))
    assert plan.solver == "greedy-lk" and sorted(plan.order) == list(range(30))
    from click.testing import CliRunner

    from robocodraw.cli.main import cli

    source = tmp_path / "strokes.json"
    Drawing(256, 256, strokes).save(source)
    run = CliRunner().invoke(cli, ["plan", str(source), "--solver", "lkh", "--time-limit", "1", "--out", str(tmp_path / "out")],
                             catch_exceptions=False)
    assert run.exit_code == 0, run.output
    assert "lkh found no tour within the time limit; the plan is greedy-lk's" in run.output
    assert "greedy-lk: 30 strokes" in run.output
