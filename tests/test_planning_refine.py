"""Local search under a full transition-cost matrix: never costlier, and it finds what a point-only price misses."""

from __future__ import annotations

import itertools

import numpy as np

from robocodraw.planning.refine import refine_order, tour_cost


def _random_matrix(k: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    points = rng.uniform(0, 100, (2 * k + 1, 2))
    cost = np.linalg.norm(points[:, None] - points[None], axis=2)
    noise = rng.uniform(-5, 5, cost.shape)
    return cost + (noise + noise.T) / 2


def _best_tour(k: int, cost: np.ndarray) -> float:
    return min(tour_cost(list(order), list(rev), cost) for order in itertools.permutations(range(k))
               for rev in itertools.product((False, True), repeat=k))


def test_refinement_is_never_costlier_and_reaches_the_optimum_of_small_plans() -> None:
    hits, gaps = 0, []
    for seed in range(12):
        cost = _random_matrix(5, seed)
        order, rev = list(np.random.default_rng(seed).permutation(5)), [False] * 5
        better = refine_order(order, rev, cost)
        assert sorted(better[0]) == list(range(5))
        assert tour_cost(*better, cost) <= tour_cost(order, rev, cost) + 1e-9
        best = _best_tour(5, cost)
        hits += tour_cost(*better, cost) <= best + 1e-6
        gaps.append(tour_cost(*better, cost) / best - 1)
    assert hits >= 6 and np.mean(gaps) < 0.1, (hits, gaps)  # a local search from random starts: the optimum of most


def test_moves_stay_within_their_blocks() -> None:
    cost = _random_matrix(8, 3)
    order, rev = list(range(8)), [False] * 8
    better, _ = refine_order(order, rev, cost, blocks=[(0, 4), (4, 8)])
    assert sorted(better[:4]) == [0, 1, 2, 3] and sorted(better[4:]) == [4, 5, 6, 7]


def test_a_cheaper_join_between_two_ends_is_found() -> None:
    """Points on a line, all transitions by distance except one pair made very cheap: it is used."""
    k = 4
    points = np.array([[0.0, 0.0]] + [[x, 0.0] for x in range(1, 2 * k + 1)])
    cost = np.abs(points[:, None, 0] - points[None, :, 0])
    cost[2, 6] = cost[6, 2] = -5.0  # end of stroke 0 (point 2) -> end of stroke 2 (point 6): 2 drawn backwards
    order, rev = refine_order([0, 1, 2, 3], [False] * 4, cost)
    i, j = order.index(0), order.index(2)  # positions on the open path (no wrapping round)
    assert j == i + 1 and rev[j] and not rev[i] or i == j + 1 and rev[i] and not rev[j]
