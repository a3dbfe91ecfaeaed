"""Numba kernels of the random-key genetic algorithm (:func:`robocodraw.planning.rkga.rkga`): keys
decoded into tours and tours encoded back, local search of individuals, the next generation.

A module of its own so that importing :mod:`robocodraw.planning` (for the sparse engine or the
RKGA's settings) defines none of these kernels and does not import numba; ``rkga`` imports it
when it runs.
"""

from __future__ import annotations

import numpy as np

from robocodraw.planning._jit import njit
from robocodraw.planning._kernels import local_search, tour_cost
from robocodraw.planning.problem import LK_BREADTH, LK_DEPTH


@njit(cache=True)
def seed_rng(seed):
    """Seed numba's random generator."""
    np.random.seed(seed)


@njit(cache=True)
def decode(keys, keyed_items, fixed_choice, item_start, tour):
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
def encode(tour, keys, key_of_item, item_start, citem, fixed_item):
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
    decode(keys, keyed_items, fixed_choice, item_start, tour)
    if level == 1:
        f = local_search(C, cin, cout, crev, citem, pitem, item_start, nbr, tour, 1, nbr.shape[1], False)
    else:
        f = local_search(C, cin, cout, crev, citem, pitem, item_start, nbr, tour, LK_DEPTH, LK_BREADTH, True)
    encode(tour, keys, key_of_item, item_start, citem, fixed_item)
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
def fill_random(pop, first, keyed_items, item_start):
    for i in range(first, pop.shape[0]):
        pop[i] = _random_keys(pop.shape[1], keyed_items, item_start)


@njit(cache=True)
def evaluate(pop, fit, todo, lo, hi, thr, level2, C, cin, cout, crev, citem, pitem, item_start, nbr,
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
def decode_cost(pop, fit, todo, lo, hi, C, cin, cout, item_start, keyed_items, fixed_choice):
    """Fitness without local search (for individuals left when the time runs out)."""
    tour = np.empty(item_start.size - 1, np.int64)
    for k in range(lo, hi):
        i = todo[k]
        decode(pop[i], keyed_items, fixed_choice, item_start, tour)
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
def offspring(pop, fit, stall, keyed_items, item_start, crev, elite, tsize, p_cx, p_par1, p_rev, p_mut, p_shuf,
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
        for _ in range(tsize):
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
