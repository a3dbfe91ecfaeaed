# Over 450 lines: numba kernels that call each other stay in one module, so that its cache sees their edits together.
"""Numba kernels shared by every solver: tour cost, greedy, 2-opt / Lin–Kernighan, or-opt, choice DP.

A *problem* is a set of items (a drawing's home and strokes, or a GTSP's clusters). Each item has
one or more *choices* (a stroke's two directions, a cluster's nodes); choice ``c`` enters at point
``cin[c]``, leaves at point ``cout[c]``, belongs to item ``citem[c]`` and ``crev[c]`` is the same
choice traversed backwards (``cin``/``cout`` swapped; a GTSP node is its own reverse). A tour is a
cyclic array of choice indices, one per item; its cost is ``sum C[cout[t[p]], cin[t[p + 1]]]``
over a symmetric point-to-point cost matrix ``C``. Reversing a tour segment replaces every choice
in it by its reverse, which keeps the segment's inner costs (``C`` is symmetric), so 2-opt and
Lin–Kernighan moves have O(1) gains.

Numba caches compiled code per module (``cache=True``) and does not notice when a kernel here
changes under a cached caller in another module (``_rkga_kernels.py``): after editing this file,
run ``make clean-kernels`` (it deletes the package's ``__pycache__/*.nbi`` and ``*.nbc``).
"""

from __future__ import annotations

import numpy as np

from robocodraw.planning._jit import njit

EPS = 1e-9


@njit(cache=True)
def tour_cost(C, cin, cout, tour):
    """Cost of the cyclic tour ``tour`` (choice indices)."""
    n = tour.size
    s = 0.0
    for p in range(n):
        s += C[cout[tour[p]], cin[tour[(p + 1) % n]]]
    return s


@njit(cache=True)
def greedy_tour(C, cin, cout, citem, item_start, start_item):
    """Nearest free endpoint: from the start item's first choice, repeatedly enter the cheapest choice
    of an unvisited item."""
    n = item_start.size - 1
    nc = cin.size
    tour = np.empty(n, np.int64)
    visited = np.zeros(n, np.bool_)
    c = item_start[start_item]
    tour[0] = c
    visited[start_item] = True
    cur = cout[c]
    for k in range(1, n):
        best = np.inf
        bc = -1
        for c in range(nc):
            if visited[citem[c]]:
                continue
            v = C[cur, cin[c]]
            if v < best:
                best = v
                bc = c
        tour[k] = bc
        visited[citem[bc]] = True
        cur = cout[bc]
    return tour


@njit(cache=True)
def positions(tour, citem, n_items):
    """Position of every item in ``tour``."""
    pos = np.empty(n_items, np.int64)
    for p in range(tour.size):
        pos[citem[tour[p]]] = p
    return pos


@njit(cache=True)
def _reverse(tour, pos, crev, citem, i, j):
    """Reverse the cyclic segment of positions ``i..j`` (inclusive), reversing every choice in it."""
    n = tour.size
    length = (j - i) % n + 1
    for k in range(length // 2):
        a = (i + k) % n
        b = (j - k) % n
        ta = tour[a]
        tb = tour[b]
        tour[a] = crev[tb]
        tour[b] = crev[ta]
        pos[citem[tb]] = a
        pos[citem[ta]] = b
    if length % 2 == 1:
        m = (i + length // 2) % n
        tour[m] = crev[tour[m]]


@njit(cache=True)
def _is_tabu(a, b, edges, n_edges):
    for k in range(n_edges):
        if (edges[k, 0] == a and edges[k, 1] == b) or (edges[k, 0] == b and edges[k, 1] == a):
            return True
    return False


@njit(cache=True)
def _move_ends(tour, cin, cout, fwd, e, p):
    """For the chain step that reaches candidate position ``p`` from edge ``e``: (t3, t4, seg_i, seg_j)."""
    n = tour.size
    if fwd:
        t3 = cin[tour[p]]
        t4 = cout[tour[(p - 1) % n]]
        return t3, t4, (e + 1) % n, (p - 1) % n
    t3 = cout[tour[p]]
    t4 = cin[tour[(p + 1) % n]]
    return t3, t4, (p + 1) % n, e


@njit(cache=True)
def _valid_candidate(fwd, e, p, n):
    """Whether position ``p`` gives a proper segment (at least one item, not the fixed one)."""
    if fwd:
        return p != (e + 1) % n and p != e
    return p != e and p != (e + 1) % n


@njit(cache=True)
def _lk_from(C, cin, cout, crev, citem, pitem, nbr, tour, pos, e, fwd, max_depth, breadth, touched,
             cand_p, cand_v, steps_i, steps_j, added, removed):
    """Variable-depth Lin–Kernighan chain of sequential 2-opt moves that starts by removing the edge
    between positions ``e`` and ``e + 1``. ``fwd`` keeps the item at ``e`` fixed (t1 = its exit),
    otherwise the item at ``e + 1`` (t1 = its entry). Up to ``breadth`` first moves are tried (from
    the neighbour list), then the best next move at each level, with the LK gain criterion and tabu
    rules (an added edge is never removed, a removed edge never added back); the chain is cut back to
    its best closing point. With ``max_depth = 1`` this is neighbour-list 2-opt. Returns the gain and
    records the touched points in ``touched`` (count in ``touched[0]``)."""
    n = tour.size
    if n < 3:
        return 0.0
    m = nbr.shape[1]
    if fwd:
        t1 = cout[tour[e]]
        t2_0 = cin[tour[(e + 1) % n]]
    else:
        t1 = cin[tour[(e + 1) % n]]
        t2_0 = cout[tour[e]]
    g0 = C[t1, t2_0]
    # level-1 candidates sorted by |x2| - |y1|
    nc = 0
    for k in range(m):
        v = nbr[t2_0, k]
        if v < 0:
            break
        p = pos[pitem[v]]
        if not _valid_candidate(fwd, e, p, n):
            continue
        dup = False
        for q in range(nc):
            if cand_p[q] == p:
                dup = True
                break
        if dup:
            continue
        t3, t4, si, sj = _move_ends(tour, cin, cout, fwd, e, p)
        g1 = g0 - C[t2_0, t3]
        if g1 <= EPS:
            continue
        cand_p[nc] = p
        cand_v[nc] = g1 + C[t4, t3]
        nc += 1
    if max_depth == 1:
        # plain 2-opt: best closing move, no trial reversals; reverse the shorter side
        best_gain = EPS
        bp = -1
        for q in range(nc):
            t3, t4, si, sj = _move_ends(tour, cin, cout, fwd, e, cand_p[q])
            close = cand_v[q] - C[t1, t4]
            if close > best_gain:
                best_gain = close
                bp = q
        if bp < 0:
            return 0.0
        t3, t4, si, sj = _move_ends(tour, cin, cout, fwd, e, cand_p[bp])
        if (sj - si) % n + 1 <= n // 2:
            _reverse(tour, pos, crev, citem, si, sj)
        else:
            _reverse(tour, pos, crev, citem, (sj + 1) % n, (si - 1) % n)
        cnt = touched[0]
        touched[cnt + 1] = t1
        touched[cnt + 2] = t2_0
        touched[cnt + 3] = t3
        touched[cnt + 4] = t4
        touched[0] = cnt + 4
        return best_gain
    # insertion sort, descending
    for a in range(1, nc):
        vp = cand_p[a]
        vv = cand_v[a]
        b = a - 1
        while b >= 0 and cand_v[b] < vv:
            cand_p[b + 1] = cand_p[b]
            cand_v[b + 1] = cand_v[b]
            b -= 1
        cand_p[b + 1] = vp
        cand_v[b + 1] = vv
    for b in range(min(breadth, nc)):
        p = cand_p[b]
        t2 = t2_0
        g = g0
        n_add = 0
        n_rem = 1
        removed[0, 0] = t1
        removed[0, 1] = t2_0
        best_gain = EPS
        best_depth = 0
        depth = 0
        while True:
            t3, t4, si, sj = _move_ends(tour, cin, cout, fwd, e, p)
            g = g - C[t2, t3] + C[t4, t3]
            added[n_add, 0] = t2
            added[n_add, 1] = t3
            n_add += 1
            removed[n_rem, 0] = t4
            removed[n_rem, 1] = t3
            n_rem += 1
            _reverse(tour, pos, crev, citem, si, sj)
            steps_i[depth] = si
            steps_j[depth] = sj
            depth += 1
            t2 = t4
            close = g - C[t1, t2]
            if close > best_gain:
                best_gain = close
                best_depth = depth
            if depth >= max_depth:
                break
            # best next step from t2
            bestv = -np.inf
            bp = -1
            for k in range(m):
                v = nbr[t2, k]
                if v < 0:
                    break
                pp = pos[pitem[v]]
                if not _valid_candidate(fwd, e, pp, n):
                    continue
                u3, u4, ui, uj = _move_ends(tour, cin, cout, fwd, e, pp)
                g1 = g - C[t2, u3]
                if g1 <= EPS:
                    continue
                if _is_tabu(u4, u3, added, n_add) or _is_tabu(t2, u3, removed, n_rem):
                    continue
                val = g1 + C[u4, u3]
                if val > bestv:
                    bestv = val
                    bp = pp
            if bp < 0:
                break
            p = bp
        for d in range(depth - 1, best_depth - 1, -1):
            _reverse(tour, pos, crev, citem, steps_i[d], steps_j[d])
        if best_depth > 0:
            cnt = touched[0]
            for d in range(n_add if n_add < best_depth else best_depth):
                if cnt + 4 < touched.size:
                    touched[cnt + 1] = added[d, 0]
                    touched[cnt + 2] = added[d, 1]
                    touched[cnt + 3] = removed[d, 0]
                    touched[cnt + 4] = removed[d, 1]
                    cnt += 4
            touched[0] = cnt
            return best_gain
    return 0.0


@njit(cache=True)
def lk_optimize(C, cin, cout, crev, citem, pitem, nbr, tour, max_depth, breadth):
    """Run Lin–Kernighan (or 2-opt with ``max_depth = 1``) with don't-look bits to a local optimum.

    Returns the total gain; ``tour`` is changed in place."""
    pos = positions(tour, citem, tour.size)
    return lk_from_items(C, cin, cout, crev, citem, pitem, nbr, tour, pos, max_depth, breadth, citem[tour])


@njit(cache=True)
def lk_from_items(C, cin, cout, crev, citem, pitem, nbr, tour, pos, max_depth, breadth, start_items):
    """:func:`lk_optimize` with only ``start_items`` active at first (``pos`` kept up to date)."""
    n = tour.size
    n_items = n
    queue = np.empty(n_items, np.int64)
    inq = np.zeros(n_items, np.bool_)
    count = 0
    for it in start_items:
        if not inq[it]:
            inq[it] = True
            queue[count] = it
            count += 1
    head = 0
    touched = np.zeros(4 * max_depth + 8, np.int64)
    m = nbr.shape[1]
    cand_p = np.empty(m, np.int64)
    cand_v = np.empty(m)
    steps_i = np.empty(max_depth, np.int64)
    steps_j = np.empty(max_depth, np.int64)
    added = np.empty((max_depth + 1, 2), np.int64)
    removed = np.empty((max_depth + 2, 2), np.int64)
    total = 0.0
    while count > 0:
        q = queue[head]
        head = (head + 1) % n_items
        count -= 1
        inq[q] = False
        improved = True
        while improved:
            improved = False
            # the item's own two ends as t2: its entry (edge before it, forwards) and its exit
            # (edge after it, backwards); moves from the other ends come from their own items
            for side in range(2):
                e = (pos[q] - 1 + side) % n
                touched[0] = 0
                gain = _lk_from(C, cin, cout, crev, citem, pitem, nbr, tour, pos, e, side == 0,
                                max_depth, breadth, touched, cand_p, cand_v, steps_i, steps_j, added,
                                removed)
                if gain > EPS:
                    total += gain
                    improved = True
                    for k in range(1, touched[0] + 1):
                        it = pitem[touched[k]]
                        if not inq[it]:
                            inq[it] = True
                            queue[(head + count) % n_items] = it
                            count += 1
    return total


@njit(cache=True)
def flip_pass(C, cin, cout, citem, item_start, tour):
    """Re-choose each item's choice alone given its neighbours (a stroke's direction flip; a GTSP
    cluster's best node), repeated until nothing improves. Returns the gain."""
    n = tour.size
    total = 0.0
    improved = True
    while improved:
        improved = False
        for p in range(n):
            a = cout[tour[(p - 1) % n]]
            b = cin[tour[(p + 1) % n]]
            if n == 1:
                break
            cur = tour[p]
            base = C[a, cin[cur]] + C[cout[cur], b]
            it = citem[cur]
            best = base
            bc = cur
            for c in range(item_start[it], item_start[it + 1]):
                v = C[a, cin[c]] + C[cout[c], b]
                if v < best - EPS:
                    best = v
                    bc = c
            if bc != cur:
                tour[p] = bc
                total += base - best
                improved = True
    return total


@njit(cache=True)
def optimize_choices(C, cin, cout, citem, item_start, tour):
    """Best choice for every item with the visiting order fixed (exact, by dynamic programming over
    the cycle opened at the item with the fewest choices). Returns the gain."""
    n = tour.size
    if n < 2:
        return 0.0
    old = tour_cost(C, cin, cout, tour)
    p0 = 0
    fewest = 1 << 60
    mmax = 0
    for p in range(n):
        it = citem[tour[p]]
        k = item_start[it + 1] - item_start[it]
        if k < fewest:
            fewest = k
            p0 = p
        if k > mmax:
            mmax = k
    back = np.empty((n, mmax), np.int64)
    best_total = np.inf
    best_tour = tour.copy()
    it0 = citem[tour[p0]]
    prev = np.empty(mmax)
    cur = np.empty(mmax)
    for c0 in range(item_start[it0], item_start[it0 + 1]):
        # layer 0: only c0
        prev_start = c0
        prev_count = 1
        prev[0] = 0.0
        for k in range(1, n):
            it = citem[tour[(p0 + k) % n]]
            s = item_start[it]
            cnt = item_start[it + 1] - s
            for j in range(cnt):
                c = s + j
                bv = np.inf
                bi = 0
                for i in range(prev_count):
                    v = prev[i] + C[cout[prev_start + i], cin[c]]
                    if v < bv:
                        bv = v
                        bi = i
                cur[j] = bv
                back[k, j] = bi
            for j in range(cnt):
                prev[j] = cur[j]
            prev_start = s
            prev_count = cnt
        bv = np.inf
        bj = 0
        for j in range(prev_count):
            v = prev[j] + C[cout[prev_start + j], cin[c0]]
            if v < bv:
                bv = v
                bj = j
        if bv < best_total:
            best_total = bv
            j = bj
            for k in range(n - 1, 0, -1):
                it = citem[tour[(p0 + k) % n]]
                best_tour[(p0 + k) % n] = item_start[it] + j
                j = back[k, j]
            best_tour[p0] = c0
    if best_total < old - EPS:
        for p in range(n):
            tour[p] = best_tour[p]
        return old - best_total
    return 0.0


@njit(cache=True)
def or_opt_pass(C, cin, cout, crev, citem, pitem, nbr, tour, max_len):
    """Or-opt: move a run of 1..``max_len`` consecutive items next to a neighbour-list candidate,
    forwards or reversed, while that improves. Returns the gain."""
    n = tour.size
    total = 0.0
    if n < 5:
        return 0.0
    m = nbr.shape[1]
    pos = positions(tour, citem, n)
    improved = True
    while improved:
        improved = False
        for length in range(1, max_len + 1):
            if length > n - 3:
                break
            for s in range(n):
                e = (s + length - 1) % n
                a = (s - 1) % n
                b = (s + length) % n
                f = tour[s]
                last = tour[e]
                ua = cout[tour[a]]
                wb = cin[tour[b]]
                rem = C[ua, cin[f]] + C[cout[last], wb] - C[ua, wb]
                if rem <= EPS:
                    continue
                best = EPS
                bpp = -1
                brev = False
                for end in range(2):
                    x = cin[f] if end == 0 else cout[last]
                    for k in range(m):
                        v = nbr[x, k]
                        if v < 0:
                            break
                        p = pos[pitem[v]]
                        # only the insertions that create the edge (x, v): after the item when v is
                        # its exit, before it when v is its entry (both for a GTSP node)
                        for d in range(2):
                            if d == 0 and cout[tour[p]] != v:
                                continue
                            if d == 1 and cin[tour[p]] != v:
                                continue
                            pp = (p - d) % n
                            if (pp - s) % n < length or pp == a:
                                continue
                            u = cout[tour[pp]]
                            w = cin[tour[(pp + 1) % n]]
                            old = C[u, w]
                            # d == 0: v = u precedes the segment; x enters it (forward) or leaves it
                            # (reversed) ... x = in(f) -> forward, x = out(last) -> reversed; d == 1 mirrors
                            rev = (end == 1) if d == 0 else (end == 0)
                            if rev:
                                g = rem + old - (C[u, cout[last]] + C[cin[f], w])
                            else:
                                g = rem + old - (C[u, cin[f]] + C[cout[last], w])
                            if g > best:
                                best = g
                                bpp = pp
                                brev = rev
                if bpp >= 0:
                    seg = np.empty(length, np.int64)
                    for k in range(length):
                        seg[k] = tour[(s + k) % n]
                    rest = np.empty(n - length, np.int64)
                    r = 0
                    ins = -1
                    for k in range(n - length):
                        q = (s + length + k) % n
                        rest[r] = tour[q]
                        if q == bpp:
                            ins = r
                        r += 1
                    w = 0
                    for k in range(n - length):
                        tour[w] = rest[k]
                        w += 1
                        if k == ins:
                            for t in range(length):
                                tour[w] = crev[seg[length - 1 - t]] if brev else seg[t]
                                w += 1
                    for p in range(n):
                        pos[citem[tour[p]]] = p
                    total += best
                    improved = True
    return total


@njit(cache=True)
def local_search(C, cin, cout, crev, citem, pitem, item_start, nbr, tour, max_depth, breadth, strong):
    """Local optimum of ``tour`` (in place), repeated until no move improves: LK/2-opt moves, single
    choice re-selection (a stroke's direction flip) and or-opt; with ``strong`` also the exact
    choice DP. Returns the cost."""
    n = tour.size
    if n >= 3:
        for _ in range(1000):
            lk_optimize(C, cin, cout, crev, citem, pitem, nbr, tour, max_depth, breadth)
            g = flip_pass(C, cin, cout, citem, item_start, tour)
            if strong:
                g += optimize_choices(C, cin, cout, citem, item_start, tour)
            g += or_opt_pass(C, cin, cout, crev, citem, pitem, nbr, tour, 3)
            if g <= EPS:
                break
    else:
        optimize_choices(C, cin, cout, citem, item_start, tour)
    return tour_cost(C, cin, cout, tour)

