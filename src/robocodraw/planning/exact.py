"""Exact optima and lower bounds for drawing problems (items of one point or two reversible points).

- :func:`solve_exact`: an integer program on the symmetric-TSP form (each stroke's two ends joined
  by a fixed edge; degree 1 for stroke ends, 2 for home) solved by HiGHS, with subtour-elimination
  cuts added lazily (solve, find the connected components, cut each, solve again), warm-started
  from a heuristic tour and bounded by a time limit.
- :func:`held_karp_bound`: the Held–Karp 1-tree bound (Lagrangian subgradient ascent on the
  degree constraints; the stroke edges are forced into every 1-tree; home is the special node).
"""

from __future__ import annotations

import contextlib
import os
import time

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.planning._jit import njit
from robocodraw.planning.problem import Problem


def stroke_partner(problem: Problem) -> np.ndarray:
    """For every point, the other end of its stroke (-1 for a one-point item such as home).

    Raises
    ------
    RobocodrawError
        If the problem is not a drawing problem (an item with more than two points).
    """
    partner = np.full(problem.cost.shape[0], -1, np.int64)
    for it in range(problem.n_items):
        pts = np.unique(np.concatenate([problem.cin[problem.item_start[it] : problem.item_start[it + 1]],
                                        problem.cout[problem.item_start[it] : problem.item_start[it + 1]]]))
        if pts.size > 2:
            raise RobocodrawError("this solver needs clusters of at most two reversible choices (a drawing)")
        if pts.size == 2:
            partner[pts[0]], partner[pts[1]] = pts[1], pts[0]
    return partner


def tour_from_points(problem: Problem, points: np.ndarray) -> np.ndarray | None:
    """A valid tour from a cyclic sequence of points (each item enters at its first point met), or
    ``None`` when the sequence misses an item or holds a point out of range (e.g. an empty tour
    from a solver stopped before it found one)."""
    seq = [int(v) for v in points]
    n_pts = problem.pitem.size
    if not seq or min(seq) < 0 or max(seq) >= n_pts or np.unique(problem.pitem[seq]).size != problem.n_items:
        return None
    start = problem.fixed_first if problem.fixed_first >= 0 else int(problem.pitem[seq[0]])
    k0 = next(k for k, v in enumerate(seq) if problem.pitem[v] == start)
    seq = seq[k0:] + seq[:k0]
    tour, seen = [], set()
    for v in seq:
        it = int(problem.pitem[v])
        if it in seen:
            continue
        seen.add(it)
        choices = range(problem.item_start[it], problem.item_start[it + 1])
        tour.append(next((c for c in choices if problem.cin[c] == v), problem.item_start[it]))
    return np.asarray(tour, np.int64)


@contextlib.contextmanager
def _quiet_stdout():
    """Silence C-level stdout (HiGHS prints a banner when a model object is made)."""
    try:
        fd = os.dup(1)
    except OSError:
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(fd, 1)
        os.close(fd)


def solve_exact(problem: Problem, start_tour: np.ndarray, time_limit: float = 60.0) -> tuple[np.ndarray, dict]:
    """Optimal tour by MILP with lazy subtour cuts; returns ``(tour, info)``.

    ``info`` holds ``optimal`` (proved), ``lower_bound`` and ``rounds``. When the time runs out
    the better of ``start_tour`` and any cut-feasible MILP solution is returned, unproved.
    """
    import highspy

    t0 = time.perf_counter()
    partner = stroke_partner(problem)
    n_pts = problem.cost.shape[0]
    start_tour = np.asarray(start_tour, np.int64)
    best_cost = problem.tour_cost(start_tour)
    if problem.n_items <= 2:
        return start_tour, {"optimal": True, "lower_bound": best_cost, "rounds": 0}
    iu, ju = np.triu_indices(n_pts, 1)
    keep = (problem.pitem[iu] != problem.pitem[ju])
    iu, ju = iu[keep], ju[keep]
    n_var = iu.size
    h = _degree_model(problem, iu, ju, partner)
    pitem_u, pitem_v = problem.pitem[iu], problem.pitem[ju]
    best_tour = start_tour
    lower = 0.0
    rounds = 0
    optimal = False
    while True:
        left = time_limit - (time.perf_counter() - t0)
        if left <= 0.05:
            break
        h.setOptionValue("time_limit", float(left))
        x0 = _edge_values(problem, best_tour, iu, ju)
        h.setSolution(n_var, np.arange(n_var, dtype=np.int32), x0)
        h.run()
        rounds += 1
        status = h.getModelStatus()
        info = h.getInfo()
        lower = max(lower, float(info.mip_dual_bound)) if np.isfinite(info.mip_dual_bound) else lower
        if status != highspy.HighsModelStatus.kOptimal:
            break
        x = np.asarray(h.getSolution().col_value)
        comps = _item_components(problem.n_items, pitem_u, pitem_v, x)
        if len(comps) == 1:
            tour = _tour_from_edges(problem, iu[x > 0.5], ju[x > 0.5], partner)
            if tour is not None and problem.tour_cost(tour) <= best_cost + 1e-6:
                best_tour, best_cost = tour, problem.tour_cost(tour)
            optimal = True
            lower = best_cost
            break
        _add_subtour_cuts(h, problem.n_items, pitem_u, pitem_v, comps)
    return best_tour, {"optimal": optimal, "lower_bound": min(lower, best_cost), "rounds": rounds}


def _degree_model(problem: Problem, iu: np.ndarray, ju: np.ndarray, partner: np.ndarray):
    """A HiGHS model with one binary column per inter-item edge ``(iu, ju)`` and the degree rows."""
    import highspy

    n_pts = problem.cost.shape[0]
    n_var = iu.size
    cost = problem.cost[iu, ju]
    with _quiet_stdout():
        h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", 1)
    h.setOptionValue("mip_rel_gap", 1e-9)
    h.addCols(n_var, cost, np.zeros(n_var), np.ones(n_var), 0, np.zeros(0, np.int32), np.zeros(0, np.int32),
              np.zeros(0))
    h.changeColsIntegrality(n_var, np.arange(n_var, dtype=np.int32),
                            np.full(n_var, highspy.HighsVarType.kInteger))
    # degree rows
    inc = np.concatenate([iu, ju])
    var = np.concatenate([np.arange(n_var), np.arange(n_var)])
    order = np.argsort(inc, kind="stable")
    inc, var = inc[order], var[order]
    starts = np.searchsorted(inc, np.arange(n_pts)).astype(np.int32)
    deg = np.where(partner >= 0, 1.0, 2.0)
    h.addRows(n_pts, deg, deg, var.size, starts, var.astype(np.int32), np.ones(var.size))
    return h


def _edge_values(problem: Problem, tour: np.ndarray, iu: np.ndarray, ju: np.ndarray) -> np.ndarray:
    """The MILP column values of ``tour`` (1 on each edge it uses, columns ``(iu, ju)``)."""
    n_pts = problem.cost.shape[0]
    a = problem.cout[tour]
    b = problem.cin[np.roll(tour, -1)]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo * n_pts + hi
    ekey = iu * n_pts + ju
    x = np.zeros(iu.size)
    idx = np.searchsorted(ekey, key)
    np.add.at(x, idx, 1.0)
    return x


def _item_components(n_items: int, pitem_u: np.ndarray, pitem_v: np.ndarray, x: np.ndarray) -> list[np.ndarray]:
    """The items of each connected component of the edges chosen in ``x`` (union-find)."""
    parent = np.arange(n_items)

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for e in np.flatnonzero(x > 0.5):
        ra, rb = find(int(pitem_u[e])), find(int(pitem_v[e]))
        if ra != rb:
            parent[ra] = rb
    roots = np.array([find(i) for i in range(n_items)])
    return [np.flatnonzero(roots == r) for r in np.unique(roots)]


def _add_subtour_cuts(h, n_items: int, pitem_u: np.ndarray, pitem_v: np.ndarray, comps: list[np.ndarray]) -> None:
    """Add one subtour-elimination row per component: at least two chosen edges leave it."""
    in_set = np.zeros(n_items, bool)
    rows_idx, rows_start = [], []
    nnz = 0
    for comp in comps:
        in_set[:] = False
        in_set[comp] = True
        cut = np.flatnonzero(in_set[pitem_u] != in_set[pitem_v]).astype(np.int32)
        rows_start.append(nnz)
        rows_idx.append(cut)
        nnz += cut.size
    idx = np.concatenate(rows_idx)
    h.addRows(len(comps), np.full(len(comps), 2.0), np.full(len(comps), np.inf), idx.size,
              np.asarray(rows_start, np.int32), idx, np.ones(idx.size))


def _tour_from_edges(problem: Problem, eu: np.ndarray, ev: np.ndarray, partner: np.ndarray) -> np.ndarray:
    """Walk the Hamiltonian cycle formed by the chosen inter-item edges and the stroke edges."""
    n_pts = problem.cost.shape[0]
    adj = [[] for _ in range(n_pts)]
    for a, b in zip(eu.tolist(), ev.tolist()):
        adj[a].append(b)
        adj[b].append(a)
    for v in range(n_pts):
        if partner[v] >= 0:
            adj[v].append(int(partner[v]))
    home = int(np.flatnonzero(problem.pitem == max(problem.fixed_first, 0))[0])
    seq, prev, cur = [home], -1, home
    while len(seq) < n_pts:
        nxt = adj[cur][0] if adj[cur][0] != prev else adj[cur][1]
        seq.append(nxt)
        prev, cur = cur, nxt
    return tour_from_points(problem, np.asarray(seq))


@njit(cache=True)
def _one_tree(C, pi, partner, root, deg):
    """Value of the minimum 1-tree under penalties ``pi`` (stroke edges forced); fills ``deg``."""
    n = C.shape[0]
    in_tree = np.zeros(n, np.bool_)
    key = np.full(n, np.inf)
    parent = np.full(n, -1, np.int64)
    deg[:] = 0
    in_tree[root] = True
    total = 0.0
    start = 1 if root == 0 else 0
    key[start] = 0.0
    added = 1
    while added < n:
        u = -1
        bk = np.inf
        for v in range(n):
            if not in_tree[v] and key[v] < bk:
                bk = key[v]
                u = v
        if u < 0:
            break
        pending = np.empty(2, np.int64)
        npend = 0
        in_tree[u] = True
        added += 1
        if parent[u] >= 0:
            total += bk
            deg[u] += 1
            deg[parent[u]] += 1
        pending[npend] = u
        npend += 1
        w = partner[u]
        if w >= 0 and not in_tree[w]:
            in_tree[w] = True
            added += 1
            total += pi[u] + pi[w]  # a stroke edge costs nothing
            deg[u] += 1
            deg[w] += 1
            pending[npend] = w
            npend += 1
        for k in range(npend):
            a = pending[k]
            for v in range(n):
                if not in_tree[v]:
                    c = C[a, v] + pi[a] + pi[v]
                    if c < key[v]:
                        key[v] = c
                        parent[v] = a
    # two cheapest edges at the root
    b1 = np.inf
    b2 = np.inf
    i1 = -1
    i2 = -1
    for v in range(n):
        if v == root:
            continue
        c = C[root, v] + pi[root] + pi[v]
        if c < b1:
            b2, i2 = b1, i1
            b1, i1 = c, v
        elif c < b2:
            b2, i2 = c, v
    total += b1 + b2
    deg[root] += 2
    deg[i1] += 1
    deg[i2] += 1
    return total - 2.0 * pi.sum()


@njit(cache=True)
def _ascent(C, partner, root, upper, pi, state, iterations, patience):
    """``iterations`` steps of subgradient ascent (Polyak steps towards ``upper``, step factor halved
    after 15 steps without improvement). ``state`` = [best bound, step factor, stall]."""
    n = C.shape[0]
    deg = np.zeros(n, np.int64)
    best_pi = pi.copy()
    for _ in range(iterations):
        val = _one_tree(C, pi, partner, root, deg)
        if val > state[0] + 1e-9:
            state[0] = val
            best_pi[:] = pi
            state[2] = 0
        else:
            state[2] += 1
            if state[2] >= patience:
                state[1] *= 0.5
                state[2] = 0
        norm = 0.0
        for v in range(n):
            norm += (deg[v] - 2) ** 2
        if norm == 0:
            state[0] = val
            state[1] = 0.0
            return best_pi
        step = state[1] * (upper - val) / norm
        if step <= 0:
            step = state[1] * 1e-3 * abs(val) / norm
        for v in range(n):
            pi[v] += step * (deg[v] - 2)
        if state[1] < 1e-5:
            break
    return best_pi


def held_karp_bound(problem: Problem, upper: float, time_limit: float = 30.0, max_iterations: int = 5000,
                    patience: int = 30) -> float:
    """Held–Karp 1-tree lower bound on the optimal drawing cost.

    Parameters
    ----------
    problem : Problem
        A drawing problem.
    upper : float
        Cost of a known tour (drives the Polyak step sizes; the bound never exceeds it).
    time_limit : float
        Seconds, checked every 20 iterations.
    max_iterations : int
        Subgradient steps at most.
    """
    partner = stroke_partner(problem)
    n = problem.cost.shape[0]
    if n <= 3:
        return float(upper)
    root = int(np.flatnonzero(partner < 0)[0]) if (partner < 0).any() else 0
    pi = np.zeros(n)
    state = np.array([-np.inf, 2.0, 0.0])
    t0 = time.perf_counter()
    done = 0
    while done < max_iterations and state[1] >= 1e-5 and time.perf_counter() - t0 < time_limit:
        _ascent(problem.cost, partner, root, float(upper), pi, state, 20, patience)
        done += 20
    return float(min(state[0], upper))
