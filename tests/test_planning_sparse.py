"""The sparse engine and the ``auto`` default: quality against optima and greedy, time limits,
the time objective, progress, and the optional LKH extra."""

from __future__ import annotations

import faulthandler
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from test_planning import brute_force, random_strokes, recompute_cost

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.planning import DEFAULT_SOLVER, PlanConfig, Solver, plan_drawing
from robocodraw.planning.sparse import RadialCost, candidate_lists, radial_cost
from robocodraw.robot.time_plan import time_transition_cost


def dense_drawing(k: int, seed: int) -> Drawing:
    """The benchmark's density: a 256 * sqrt(K / 74) px square."""
    size = 256.0 * np.sqrt(k / 74.0)
    return Drawing(int(np.ceil(size)), int(np.ceil(size)), random_strokes(k, seed, size=size))


def test_default_is_our_own_sparse_engine():
    assert DEFAULT_SOLVER is Solver.AUTO
    plan = plan_drawing(Drawing(256, 256, random_strokes(30, 1)))
    assert plan.solver == "sparse"


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_sparse_reaches_brute_force_optimum_on_six_strokes(seed):
    strokes = random_strokes(6, seed, size=60.0)
    plan = plan_drawing(Drawing(60, 60, strokes), Solver.SPARSE)
    assert plan.cost == pytest.approx(brute_force(strokes, (0.0, 60.0)), rel=1e-9)
    assert recompute_cost(plan) == pytest.approx(plan.cost)


def test_sparse_matches_the_exact_optimum_on_18_strokes():
    drawing = Drawing(120, 120, random_strokes(18, 7, size=120.0))
    exact = plan_drawing(drawing, Solver.EXACT, PlanConfig(time_limit=60))
    assert plan_drawing(drawing, Solver.SPARSE).cost == pytest.approx(exact.cost, rel=1e-6)


def test_sparse_on_large_drawings_beats_greedy_and_local_search_and_keeps_strokes_whole():
    drawing = dense_drawing(1500, 5)
    plan = plan_drawing(drawing, Solver.SPARSE, PlanConfig(time_limit=2.0))
    assert sorted(plan.order) == list(range(1500))
    assert recompute_cost(plan) == pytest.approx(plan.cost)
    greedy = plan_drawing(drawing, Solver.GREEDY).cost
    assert plan.cost < 0.9 * greedy
    assert plan.cost < plan_drawing(drawing, Solver.GREEDY_LK).cost


def test_time_limit_is_honoured_loosely_and_progress_is_reported():
    drawing = dense_drawing(4000, 6)
    seen = []
    t0 = time.perf_counter()
    plan = plan_drawing(drawing, Solver.SPARSE, PlanConfig(time_limit=0.3), progress=lambda f, c: seen.append((f, c)))
    assert time.perf_counter() - t0 < 0.3 + 10.0  # set-up and the first local optimum come on top
    assert sorted(plan.order) == list(range(4000))
    assert seen and all(0.0 <= f <= 1.0 for f, _ in seen)
    assert seen[-1][1] <= seen[0][1]


def test_time_objective_runs_on_the_sparse_engine():
    drawing = Drawing(256, 256, random_strokes(60, 3))
    cost = time_transition_cost(256, 256)
    sparse = plan_drawing(drawing, Solver.AUTO, PlanConfig(objective="time"), transition_cost=cost)
    assert sparse.solver == "sparse"
    dense = plan_drawing(drawing, Solver.RKGA_LK, PlanConfig(objective="time"), transition_cost=cost)
    a, b = sparse.transitions()
    assert sparse.cost == pytest.approx(cost(a, b).sum())
    assert sparse.cost <= dense.cost * 1.005


def test_radial_costs_are_detected_and_tabulated_exactly_enough():
    pts = np.random.default_rng(0).uniform(0, 200, (50, 2))
    cost = time_transition_cost(256, 256)
    table = radial_cost(cost, pts)
    assert table is not None and table.table.size > 0
    d = np.linspace(0, 250, 1000)
    real = cost(np.zeros((1000, 2)), np.column_stack([d, np.zeros(1000)]))
    assert np.abs(table.of_distance(d) - real).max() < 1e-3 * real.max()

    def manhattan(a, b):
        return np.abs(a - b).sum(axis=1)

    assert radial_cost(manhattan, pts) is None
    with pytest.raises(RobocodrawError, match="distance only"):
        plan_drawing(Drawing(64, 64, random_strokes(5, 0, size=60.0)), Solver.SPARSE, transition_cost=manhattan)
    # auto falls back to the matrix solvers for such costs
    assert plan_drawing(Drawing(64, 64, random_strokes(5, 0, size=60.0)), transition_cost=manhattan).solver == "rkga-lk"


def test_candidate_lists_exclude_self_and_stroke_partner():
    pts = np.random.default_rng(1).uniform(0, 10, (21, 2))
    partner = np.full(21, -1)
    partner[1::2], partner[2::2] = np.arange(2, 21, 2), np.arange(1, 21, 2)
    nbr = candidate_lists(pts, partner, 5, RadialCost(30.0, 3.0))
    for v in range(21):
        assert v not in nbr[v] and partner[v] not in nbr[v]
        d = np.hypot(*(pts[nbr[v]] - pts[v]).T)
        assert np.all(np.diff(d) >= -1e-12)


def test_degenerate_inputs_on_the_sparse_engine():
    for strokes in ([], [np.array([[3.0, 4.0]])], [np.array([[1.0, 1.0], [9.0, 9.0]])] * 9,
                    [np.array([[5.0, 5.0]])] * 20):
        plan = plan_drawing(Drawing(64, 64, strokes), Solver.SPARSE)
        assert sorted(plan.order) == list(range(len(strokes)))


def test_a_plan_process_starts_without_numba(tmp_path):
    # the default engine is compiled C: a cold `plan` must not wait for numba to load its kernels
    strokes = tmp_path / "s.json"
    Drawing(256, 256, random_strokes(74, 0, size=256.0)).save(strokes)
    code = ("import sys, runpy; sys.argv = ['robocodraw', '-q', 'plan', sys.argv[1], '--out', sys.argv[2]]\n"
            "try:\n    runpy.run_module('robocodraw', run_name='__main__')\nexcept SystemExit as e:\n    assert not e.code\n"
            "print('numba' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code, str(strokes), str(tmp_path / "o")], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "False"
    assert (tmp_path / "o" / "plan.json").exists()


def test_the_c_kernels_check_their_arrays():
    from robocodraw.planning._sparse_c import SparseProblem

    points = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 1.0], [4.0, 1.0]])
    partner = np.array([-1, 2, 1, 4, 3])
    nbr = np.array([[1, 3], [3, 4], [3, 0], [1, 0], [2, 0]])
    problem = SparseProblem(points, partner, nbr, 30.0, 3.0, np.zeros(0), 1.0)
    # 0-1 (1 px), stroke 1-2 left out, 2-3 (1.4 px), stroke 3-4 left out, 4-0 (4.1 px: a pen lift)
    assert problem.tour_cost(np.array([0, 1, 2, 3, 4])) == pytest.approx(1.0 + np.hypot(1, 1) + np.hypot(4, 1) + 30.0)
    with pytest.raises(TypeError):
        problem.tour_cost(np.array([0, 1, 2, 3, 4], np.int32))
    with pytest.raises(ValueError):
        problem.tour_cost(np.array([0, 1, 2], np.int64))
    with pytest.raises(ValueError):
        SparseProblem(points[:4], partner, nbr, 30.0, 3.0, np.zeros(0), 1.0)


def test_lkh_without_elkai_is_one_line_error(tmp_path):
    (tmp_path / "elkai").mkdir()
    (tmp_path / "elkai" / "__init__.py").write_text("raise ImportError('hidden for the test')\n")
    strokes = tmp_path / "s.json"
    strokes.write_text('{"width": 64, "height": 64, "strokes": [[[1, 1], [9, 9]], [[20, 20], [30, 30]], '
                       '[[40, 1], [50, 9]], [[5, 50], [9, 60]], [[30, 50], [40, 60]]]}')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), *sys.path]))
    proc = subprocess.run([sys.executable, "-m", "robocodraw", "plan", str(strokes), "--solver", "lkh", "--out",
                           str(tmp_path / "o")], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.startswith("error: solver lkh needs the optional elkai package")
    assert "robocodraw[lkh]" in proc.stderr and "non-commercial" in proc.stderr


def test_sparse_at_74_strokes_reaches_the_optimum_of_the_benchmark_instances():
    # optima proved by the MILP (docs/benchmarks.md)
    for seed, optimum in ((0, 3429.5), (2, 3432.3)):
        rng = np.random.default_rng(seed)
        strokes = []
        for _ in range(74):
            n = rng.integers(2, 21)
            start = rng.uniform(0, 256, 2)
            strokes.append(np.clip(np.vstack([start, start + np.cumsum(rng.normal(0.0, 6.0, (n - 1, 2)), axis=0)]),
                                   0, 256))
        # a second of search (the default is 0.08 s, which the benchmark times on a quiet machine):
        # a loaded test machine must not make a quality test fail
        plan = plan_drawing(Drawing(256, 256, strokes), config=PlanConfig(home=(0.0, 0.0), time_limit=1.0))
        assert plan.cost <= optimum * 1.001


def test_the_engine_s_own_costs_match_its_tours_after_thousands_of_kicks():
    # LK chains are searched on a virtual walk and replayed as reversals only when they gain: the
    # gains the engine books must be the tour's real changes, kick after kick
    from robocodraw.planning._sparse_c import SparseProblem, random_state
    from robocodraw.planning.problem import pixel_cost
    from robocodraw.planning.sparse import SparseConfig

    drawing = dense_drawing(600, 3)
    points = np.vstack([[0.0, 0.0]] + [np.vstack([s[0], s[-1]]) for s in drawing.strokes])
    n = len(points)
    partner = np.full(n, -1, np.int64)
    partner[1::2], partner[2::2] = np.arange(2, n, 2), np.arange(1, n, 2)
    cost = radial_cost(pixel_cost(), points)
    config = SparseConfig()
    problem = SparseProblem(points, partner, candidate_lists(points, partner, config.neighbours, cost), cost.lift,
                            cost.threshold, cost.table, cost.inv_step)
    tour = np.concatenate([[0], np.random.default_rng(4).permutation(600) * 2 + 1])
    tour = np.column_stack([tour[1:], tour[1:] + 1]).reshape(-1)
    tour = np.concatenate([[0], tour]).astype(np.int64)
    pos = np.empty(n, np.int64)
    pos[tour] = np.arange(n)
    start = problem.tour_cost(tour)
    faulthandler.dump_traceback_later(120, exit=True)  # wrong bookkeeping loops without end: end the run instead
    try:
        gain, _, count = problem.local_search(tour, pos, tour.copy(), np.ones(n, np.bool_), 0, n, 1 << 40,
                                              config.or_length, config.lk_depth)
        assert count == 0 and problem.tour_cost(tour) == pytest.approx(start - gain, rel=1e-9)
        assert np.array_equal(pos[tour], np.arange(n))
        current = problem.tour_cost(tour)
        best_tour = tour.copy()
        current, best = problem.iterate(tour, pos, 3000, config.window, config.or_length, config.lk_depth,
                                        np.zeros((1 << 16, 2), np.int64), current, 0.2 * current / n, best_tour,
                                        current, random_state(0))
    finally:
        faulthandler.cancel_dump_traceback_later()
    assert problem.tour_cost(tour) == pytest.approx(current, rel=1e-9)
    assert problem.tour_cost(best_tour) == pytest.approx(best, rel=1e-9)
    assert best < 0.99 * (start - gain)
    for t in (tour, best_tour):
        assert sorted(t) == list(range(n))
        at = np.empty(n, np.int64)
        at[t] = np.arange(n)
        assert np.all(np.abs(at[1::2] - at[2::2]) % (n - 2) == 1)  # each stroke's ends stay adjacent
