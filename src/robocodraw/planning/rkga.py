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
from numba import njit

from robocodraw.planning._kernels import local_search, tour_cost
from robocodraw.planning.problem import Problem

LK_DEPTH = 30  # Lin–Kernighan: longest chain of moves
LK_BREADTH = 5  # first moves tried from each edge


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


@njit(cache=True)
def _seed(seed):
    np.random.seed(seed)


@njit(cache=True)
def _decode(keys, keyed_items, fixed_choice, item_start, tour):
    frac = keys - np.floor(keys)
    order = np.argsort(frac, kind="mergesort")
    p = 0
    if fixed_choice >= 0:
        tour[0] = fixed_choice
        p = 1
    for idx in order:
        it = keyed_items[idx]
        m = item_start[it + 1] - item_start[it]
        j = int(np.floor(keys[idx]))
        if j < 0:
            j = 0
        if j >= m:
            j = m - 1
        tour[p] = item_start[it] + j
        p += 1


@njit(cache=True)
def _encode(tour, keys, key_of_item, item_start, citem, fixed_item):
    """Write a tour back into keys: integer part = choice, fractional part = evenly spaced ranks in tour
    order (distinct, so that decoding gives back exactly this tour)."""
    n = tour.size
    nk = keys.size
    p0 = 0
    if fixed_item >= 0:
        for p in range(n):
            if citem[tour[p]] == fixed_item:
                p0 = p
                break
    r = 0
    for k in range(n):
        c = tour[(p0 + k) % n]
        it = citem[c]
        if it == fixed_item:
            continue
        keys[key_of_item[it]] = (c - item_start[it]) + (r + 0.5) / nk
        r += 1


@njit(cache=True)
def _improve(keys, C, cin, cout, crev, citem, pitem, item_start, nbr, keyed_items, key_of_item,
             fixed_choice, fixed_item, tour, level):
    _decode(keys, keyed_items, fixed_choice, item_start, tour)
    if level == 1:
        f = local_search(C, cin, cout, crev, citem, pitem, item_start, nbr, tour, 1, nbr.shape[1], False)
    else:
        f = local_search(C, cin, cout, crev, citem, pitem, item_start, nbr, tour, LK_DEPTH, LK_BREADTH, True)
    _encode(tour, keys, key_of_item, item_start, citem, fixed_item)
    return f


@njit(cache=True)
def _random_keys(n_keys, keyed_items, item_start):
    keys = np.empty(n_keys)
    for g in range(n_keys):
        it = keyed_items[g]
        m = item_start[it + 1] - item_start[it]
        keys[g] = np.random.randint(0, m) + np.random.random()
    return keys


@njit(cache=True)
def _fill_random(pop, first, keyed_items, item_start):
    for i in range(first, pop.shape[0]):
        pop[i] = _random_keys(pop.shape[1], keyed_items, item_start)


@njit(cache=True)
def _evaluate(pop, fit, todo, lo, hi, thr, level2, C, cin, cout, crev, citem, pitem, item_start, nbr,
              keyed_items, key_of_item, fixed_choice, fixed_item):
    """Level-one search (and level two below ``thr``) on individuals ``todo[lo:hi]``, written back."""
    tour = np.empty(item_start.size - 1, np.int64)
    for k in range(lo, hi):
        i = todo[k]
        f = _improve(pop[i], C, cin, cout, crev, citem, pitem, item_start, nbr, keyed_items, key_of_item,
                     fixed_choice, fixed_item, tour, 1)
        if level2 and f < thr:
            f = _improve(pop[i], C, cin, cout, crev, citem, pitem, item_start, nbr, keyed_items, key_of_item,
                         fixed_choice, fixed_item, tour, 2)
        fit[i] = f


@njit(cache=True)
def _decode_cost(pop, fit, todo, lo, hi, C, cin, cout, item_start, keyed_items, fixed_choice):
    """Fitness without local search (for individuals left when the time runs out)."""
    tour = np.empty(item_start.size - 1, np.int64)
    for k in range(lo, hi):
        i = todo[k]
        _decode(pop[i], keyed_items, fixed_choice, item_start, tour)
        fit[i] = tour_cost(C, cin, cout, tour)


@njit(cache=True)
def _reverse_keys(keys, keyed_items, item_start, crev):
    """Encode the reversed tour: order reversed, every choice reversed."""
    for g in range(keys.size):
        it = keyed_items[g]
        j = int(np.floor(keys[g]))
        f = keys[g] - j
        jr = crev[item_start[it] + j] - item_start[it]
        keys[g] = jr + (1.0 - f) * 0.999999999


@njit(cache=True)
def _offspring(pop, fit, stall, keyed_items, item_start, crev, elite, tsize, p_cx, p_par1, p_rev, p_mut, p_shuf,
               p_flip):
    """Next generation's keys (elites, tournament, crossover, mutation); returns the level-two threshold
    and the indices of the new individuals, still to be evaluated."""
    npop, nk = pop.shape
    order = np.argsort(fit, kind="mergesort")
    newpop = np.empty_like(pop)
    newfit = np.empty(npop)
    for r in range(elite):
        newpop[r] = pop[order[r]]
        newfit[r] = fit[order[r]]
    v_thres = min(0.05 + 0.01 * stall, 0.10)
    thr = fit[order[int(v_thres * (npop - 1))]]
    m = npop - elite
    changed = np.zeros(m, np.bool_)
    for i in range(m):
        best = -1
        for t in range(tsize):
            c = np.random.randint(0, npop)
            if best < 0 or fit[c] < fit[best]:
                best = c
        newpop[elite + i] = pop[best]
        newfit[elite + i] = fit[best]
    for i in range(0, m - 1, 2):
        if np.random.random() < p_cx:
            a = newpop[elite + i]
            b = newpop[elite + i + 1]
            if np.random.random() < p_rev:
                _reverse_keys(a, keyed_items, item_start, crev)
            for g in range(nk):
                if np.random.random() >= p_par1:
                    tmp = a[g]
                    a[g] = b[g]
                    b[g] = tmp
            changed[i] = True
            changed[i + 1] = True
    for i in range(m):
        if np.random.random() < p_mut:
            x = newpop[elite + i]
            frac = x - np.floor(x)
            ints = np.floor(x)
            for g in range(nk):
                if nk > 1 and np.random.random() < p_shuf:
                    h = np.random.randint(0, nk - 1)
                    if h >= g:
                        h += 1
                    tmp = frac[g]
                    frac[g] = frac[h]
                    frac[h] = tmp
            for g in range(nk):
                if np.random.random() < p_flip:
                    it = keyed_items[g]
                    mm = item_start[it + 1] - item_start[it]
                    if mm > 1:
                        j = np.random.randint(0, mm - 1)
                        if j >= ints[g]:
                            j += 1
                        ints[g] = j
            for g in range(nk):
                x[g] = ints[g] + frac[g]
            changed[i] = True
    pop[:] = newpop
    fit[:] = newfit
    return thr, np.flatnonzero(changed) + elite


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
    t0 = time.perf_counter()
    p = problem
    keyed = np.array([i for i in range(p.n_items) if i != p.fixed_first], dtype=np.int64)
    key_of_item = np.full(p.n_items, -1, np.int64)
    key_of_item[keyed] = np.arange(keyed.size)
    fixed_choice = int(p.item_start[p.fixed_first]) if p.fixed_first >= 0 else -1
    args = (p.cost, p.cin, p.cout, p.crev, p.citem, p.pitem, p.item_start, p.neighbours, keyed, key_of_item,
            fixed_choice, p.fixed_first)
    npop = max(config.population, config.elite + 2)
    pop = np.zeros((npop, keyed.size))
    fit = np.full(npop, np.inf)
    _seed(int(seed) % (2**32))
    first = 0
    if start_tour is not None and keyed.size:
        pop[0] = np.sort(np.random.default_rng(seed).random(keyed.size))
        _encode(np.asarray(start_tour, np.int64), pop[0], key_of_item, p.item_start, p.citem, p.fixed_first)
        first = 1
    _fill_random(pop, first, keyed, p.item_start)
    deadline = None if time_limit is None else t0 + time_limit

    def evaluate(todo: np.ndarray, thr: float) -> bool:
        """Evaluate in batches; on the deadline, give the rest their decoded cost. True if finished."""
        batch = 16 if p.n_items < 300 else 1
        for lo in range(0, todo.size, batch):
            if deadline is not None and time.perf_counter() >= deadline and lo > 0:
                _decode_cost(pop, fit, todo, lo, todo.size, p.cost, p.cin, p.cout, p.item_start, keyed, fixed_choice)
                return False
            _evaluate(pop, fit, todo, lo, min(todo.size, lo + batch), thr, config.level2, *args)
        return True

    finished = evaluate(np.arange(npop), -np.inf)
    best = float(fit.min())
    stall = 0
    generations = 0
    while finished and generations < config.max_generations and stall < config.patience and keyed.size > 1:
        if deadline is not None and time.perf_counter() >= deadline:
            break
        thr, todo = _offspring(pop, fit, stall, keyed, p.item_start, p.crev, config.elite, config.tournament,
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
    _decode(pop[int(np.argmin(fit))], keyed, fixed_choice, p.item_start, tour)
    cost = float(tour_cost(p.cost, p.cin, p.cout, tour))
    return tour, {"generations": generations, "cost": cost}
