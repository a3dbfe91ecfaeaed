"""The paper's random-key genetic algorithm (RKGA) with two-level local improvement.

Encoding (Bean 1994; Snyder & Daskin 2006 for clusters of any size): one key per item (home, which
always comes first, has none); the fractional part orders the items, the integer part picks the
choice (for a stroke 1 = drawn forwards, 0 = reversed, keys in [0, 2)). Per generation: the best
``elite`` individuals are cloned; the other ``population - elite`` come from tournament selection
(size 3), then crossover with probability ``p_crossover`` (uniform, each key from the first parent
with ``p_parent1``, the first parent's tour reversed beforehand with probability 0.5) and mutation
with probability ``p_mutation`` (fractional parts shuffled with index probability 0.05, integer
parts flipped with index probability 0.05). Every new individual gets level-one local search
(2-opt with direction-flipping reversals, single flips and or-opt), written back into its keys
(Lamarckian); those then better than the ``v_thres`` percentile of the parents, with
``v_thres = min(0.05 + 0.01 c, 0.10)`` and ``c`` the generations without improvement, also get
level two (Lin–Kernighan with the exact choice DP).

Stopping rule: after ``patience`` consecutive generations without improvement of the best cost
(default 5; the authors' code waits at least 10, which here costs time without finding better
tours on the benchmark instances), after ``max_generations``, or when the time limit is
reached (checked after the initial population and after every generation). A run that stops by
its own rule is deterministic for a seed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from robocodraw.planning.problem import Problem


@dataclass
class RKGAConfig:
    """Parameters of the RKGA (defaults are the paper's)."""

    population: int = 100
    elite: int = 3
    tournament: int = 3
    p_crossover: float = 0.8
    p_parent1: float = 0.7
    p_reverse: float = 0.5
    p_mutation: float = 0.5
    p_shuffle: float = 0.05
    p_flip: float = 0.05
    level2: bool = True
    patience: int = 5
    max_generations: int = 1000
    seed_with_greedy: bool = True
    """Put the greedy tour (after the solver's local search) into the initial population; the
    paper does not say how the population starts, the other individuals are random keys."""


def rkga(
    problem: Problem,
    config: RKGAConfig,
    seed: int = 0,
    time_limit: float | None = None,
    start_tour: np.ndarray | None = None,
    progress=None,
) -> tuple[np.ndarray, dict]:
    """Run the RKGA; returns the best tour (choice indices) and statistics.

    Parameters
    ----------
    problem : Problem
        The instance.
    config : RKGAConfig
        Parameters.
    seed : int
        Random seed (numba's generator).
    time_limit : float, optional
        Seconds; checked after the initial population and after every generation.
    start_tour : ndarray, optional
        A tour placed in the initial population (after level-one search), e.g. greedy's.
    progress : callable, optional
        ``progress(fraction of the time limit used, best cost)`` after every generation.
    """
    from robocodraw.planning import _rkga_kernels as kern
    from robocodraw.planning._kernels import tour_cost

    t0 = time.perf_counter()
    p = problem
    keyed = np.array([i for i in range(p.n_items) if i != p.fixed_first], dtype=np.int64)
    key_of_item = np.full(p.n_items, -1, np.int64)
    key_of_item[keyed] = np.arange(keyed.size)
    fixed_choice = int(p.item_start[p.fixed_first]) if p.fixed_first >= 0 else -1
    args = (p.cost, p.cin, p.cout, p.crev, p.citem, p.pitem, p.item_start, p.neighbours, keyed, key_of_item,
            fixed_choice, p.fixed_first)
    pop, fit = _initial_population(p, config, seed, start_tour, keyed, key_of_item)
    npop = pop.shape[0]
    deadline = None if time_limit is None else t0 + time_limit

    def evaluate(todo: np.ndarray, thr: float) -> bool:
        """Evaluate in batches; on the deadline, give the rest their decoded cost. True if finished."""
        batch = 16 if p.n_items < 300 else 1
        for lo in range(0, todo.size, batch):
            if deadline is not None and time.perf_counter() >= deadline and lo > 0:
                kern.decode_cost(pop, fit, todo, lo, todo.size, p.cost, p.cin, p.cout, p.item_start, keyed, fixed_choice)
                return False
            kern.evaluate(pop, fit, todo, lo, min(todo.size, lo + batch), thr, config.level2, *args)
        return True

    finished = evaluate(np.arange(npop), -np.inf)
    best = float(fit.min())
    stall = 0
    generations = 0
    while finished and generations < config.max_generations and stall < config.patience and keyed.size > 1:
        if deadline is not None and time.perf_counter() >= deadline:
            break
        thr, todo = kern.offspring(pop, fit, stall, keyed, p.item_start, p.crev, config.elite, config.tournament,
                                   config.p_crossover, config.p_parent1, config.p_reverse, config.p_mutation,
                                   config.p_shuffle, config.p_flip)
        finished = evaluate(todo, thr if config.level2 else -np.inf)
        generations += 1
        new = float(fit.min())
        if progress is not None and time_limit:
            progress(min(1.0, (time.perf_counter() - t0) / time_limit), new)
        if new < best - 1e-9:
            best = new
            stall = 0
        else:
            stall += 1
    tour = np.empty(p.n_items, np.int64)
    kern.decode(pop[int(np.argmin(fit))], keyed, fixed_choice, p.item_start, tour)
    cost = float(tour_cost(p.cost, p.cin, p.cout, tour))
    return tour, {"generations": generations, "cost": cost}


def _initial_population(p: Problem, config: RKGAConfig, seed: int, start_tour: np.ndarray | None, keyed: np.ndarray,
                        key_of_item: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Seed numba's generator; random keys (``start_tour`` encoded first, if given) and infinite fitness."""
    from robocodraw.planning import _rkga_kernels as kern

    npop = max(config.population, config.elite + 2)
    pop = np.zeros((npop, keyed.size))
    fit = np.full(npop, np.inf)
    kern.seed_rng(int(seed) % (2**32))
    first = 0
    if start_tour is not None and keyed.size:
        pop[0] = np.sort(np.random.default_rng(seed).random(keyed.size))
        kern.encode(np.asarray(start_tour, np.int64), pop[0], key_of_item, p.item_start, p.citem, p.fixed_first)
        first = 1
    kern.fill_random(pop, first, keyed, p.item_start)
    return pop, fit
