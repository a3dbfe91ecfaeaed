"""Numba kernels of the sparse engine (:mod:`robocodraw.planning.sparse`): no cost matrix.

The drawing is a symmetric TSP on points: home (point 0) and each stroke's two ends, joined by a
*fixed* edge that every tour keeps (the stroke itself). A tour is an array ``t`` of points with
``pos[t[p]] = p``; a move never removes a fixed edge. Costs come from the points' coordinates:
``g(d)`` of the distance ``d``, either the paper's ``d + lift * (d > threshold)`` (empty
``table``) or a table of ``g`` sampled every ``1 / inv_step`` (linear in between).

Moves: 2-opt, or-opt (1..``or_length`` strokes moved to a candidate edge, either way round; a
stroke flipped in place) and Lin–Kernighan chains of 2-opt moves, all as reversals of the shorter
side, over candidate lists (the ``m`` nearest points of every point) with a work queue of points to
look at (don't-look bits). Iterated local search: a random segment swap (double bridge) inside a
short window, local search from its six ends, kept when the tour costs less than before plus a
slack, else undone from the log of reversals.
"""

from __future__ import annotations

import numpy as np
from numba import njit

EPS = 1e-9


@njit(cache=True, inline="always")
def edge_cost(P, i, j, lift, thr, table, inv_step):
    """Cost between points ``i`` and ``j``."""
    dx = P[i, 0] - P[j, 0]
    dy = P[i, 1] - P[j, 1]
    d = np.sqrt(dx * dx + dy * dy)
    if table.size == 0:
        return d + lift if d > thr else d
    x = d * inv_step
    k = int(x)
    if k >= table.size - 1:
        k = table.size - 2
    return table[k] + (x - k) * (table[k + 1] - table[k])


@njit(cache=True)
def tour_cost(P, partner, lift, thr, table, inv_step, t):
    """Cost of the cyclic tour ``t``, its fixed edges (the strokes) left out."""
    n = t.size
    s = 0.0
    for p in range(n):
        a = t[p]
        b = t[(p + 1) % n]
        if partner[a] != b:
            s += edge_cost(P, a, b, lift, thr, table, inv_step)
    return s


@njit(cache=True)
def _find(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True)
def _walk(v, partner, link, visited, tour, count, record):
    """Follow a fragment (stroke and matching edges) from its free end ``v`` to the other end;
    with ``record`` the points are appended to ``tour`` and marked visited. Returns (end, count)."""
    prev = -1
    while True:
        if record:
            visited[v] = True
            tour[count] = v
            count += 1
        nxt = -1
        for w in (partner[v], link[v, 0], link[v, 1]):
            if w >= 0 and w != prev and not visited[w]:
                nxt = w
                break
        if nxt < 0:
            return v, count
        prev = v
        v = nxt


@njit(cache=True)
def greedy_matching(P, partner, nbr, order, eu, ev, lift, thr, table, inv_step):
    """Greedy edge construction, then a nearest-free-end walk joining the fragments.

    Candidate edges ``(eu[k], ev[k])`` are taken in ``order`` (cheapest first) when both ends have
    room (a stroke end takes one edge besides its stroke, home two) and no cycle closes. The
    fragments are then chained from home's: from the current free end to the nearest free end of
    an unvisited fragment (candidate lists first, else a scan). Returns the tour."""
    n = P.shape[0]
    link = np.full((n, 2), -1, np.int64)
    deg = np.zeros(n, np.int64)
    cap = np.ones(n, np.int64)
    for v in range(n):
        if partner[v] < 0:
            cap[v] = 2
    parent = np.arange(n)
    for v in range(n):
        if partner[v] > v:
            parent[_find(parent, partner[v])] = _find(parent, v)
    for k in order:
        a = eu[k]
        b = ev[k]
        if deg[a] >= cap[a] or deg[b] >= cap[b]:
            continue
        ra = _find(parent, a)
        rb = _find(parent, b)
        if ra == rb:
            continue
        parent[ra] = rb
        link[a, deg[a]] = b
        deg[a] += 1
        link[b, deg[b]] = a
        deg[b] += 1
    ends = np.flatnonzero(deg < cap)
    visited = np.zeros(n, np.bool_)
    tour = np.empty(n, np.int64)
    count = 0
    # home's fragment first, walked from one of its free ends
    cur = 0
    if deg[0] == 2:
        # home inside a path: one of its fragment's free ends
        cur, _ = _walk(0, partner, link, visited, tour, 0, False)
    start = cur
    while True:
        cur, count = _walk(start, partner, link, visited, tour, count, True)
        if count >= n:
            break
        best = -1
        for k in range(nbr.shape[1]):
            w = nbr[cur, k]
            if w >= 0 and not visited[w] and deg[w] < cap[w]:
                best = w
                break
        if best < 0:
            bv = np.inf
            for w in ends:
                if not visited[w]:
                    c = edge_cost(P, cur, w, lift, thr, table, inv_step)
                    if c < bv:
                        bv = c
                        best = w
        start = best
    return tour


@njit(cache=True)
def _reverse(t, pos, i, j, log, nlog):
    """Reverse the cyclic positions ``i..j``, or the complement when shorter (the same cycle); logs
    ``(i, j)`` (the same call undoes it). Returns the new log length."""
    n = t.size
    length = (j - i) % n + 1
    if 2 * length > n:
        i, j = (j + 1) % n, (i - 1) % n
        length = n - length
    for k in range(length // 2):
        a = (i + k) % n
        b = (j - k) % n
        ta = t[a]
        t[a] = t[b]
        t[b] = ta
        pos[t[a]] = a
        pos[t[b]] = b
    if nlog >= 0 and nlog < log.shape[0]:
        log[nlog, 0] = i
        log[nlog, 1] = j
        return nlog + 1
    return -1 if nlog >= 0 else nlog


@njit(cache=True)
def _move(t, pos, a, b, c, d, log, nlog):
    """2-opt on tour edges a-b and c-d (b after a and d after c, the same way round): adds a-c, b-d."""
    n = t.size
    if t[(pos[a] + 1) % n] == b:
        return _reverse(t, pos, pos[b], pos[c], log, nlog)
    return _reverse(t, pos, pos[a], pos[d], log, nlog)


@njit(cache=True, inline="always")
def _step(t, pos, v, forward):
    n = t.size
    return t[(pos[v] + 1) % n] if forward else t[(pos[v] - 1) % n]


@njit(cache=True)
def _push(queue, inq, head, count, v):
    n = queue.size
    if not inq[v]:
        inq[v] = True
        queue[(head + count) % n] = v
        count += 1
    return count


@njit(cache=True)
def _two_opt(P, partner, nbr, t, pos, a, lift, thr, table, inv_step, log, nlog, touched):
    """Best improving 2-opt move removing an edge at ``a``; applied. Returns (gain, nlog)."""
    m = nbr.shape[1]
    best = EPS
    bb = -1
    bc = -1
    bd = -1
    for side in range(2):
        fwd = side == 0
        b = _step(t, pos, a, fwd)
        if partner[a] == b:
            continue
        g1 = edge_cost(P, a, b, lift, thr, table, inv_step)
        for k in range(m):
            c = nbr[a, k]
            if c < 0:
                break
            g = g1 - edge_cost(P, a, c, lift, thr, table, inv_step)
            if g <= EPS:
                break
            d = _step(t, pos, c, fwd)
            if c == b or d == a or partner[c] == d:
                continue
            delta = g + edge_cost(P, c, d, lift, thr, table, inv_step) - edge_cost(P, b, d, lift, thr, table, inv_step)
            if delta > best:
                best = delta
                bb = b
                bc = c
                bd = d
    if bb < 0:
        return 0.0, nlog
    nlog = _move(t, pos, a, bb, bc, bd, log, nlog)
    touched[0] = a
    touched[1] = bb
    touched[2] = bc
    touched[3] = bd
    touched[4:] = -1
    return best, nlog


@njit(cache=True)
def _or_opt(P, partner, nbr, t, pos, s, or_length, lift, thr, table, inv_step, log, nlog, touched):
    """Best improving or-opt move of 1..``or_length`` strokes starting at ``s`` (either way along the
    tour), or a flip of the stroke at ``s`` in place; applied. Returns (gain, nlog)."""
    n = t.size
    m = nbr.shape[1]
    best = EPS
    bkind = 0
    bp = bs = be = bn = bc = bd = -1
    for side in range(2):
        fwd = side == 0
        p = _step(t, pos, s, not fwd)
        if partner[p] == s:
            continue
        e = s
        length = 0
        for units in range(or_length):
            # extend the segment by one unit (a stroke, or home alone)
            if units > 0:
                nx = _step(t, pos, e, fwd)
                if nx == p:
                    break
                e = nx
                length += 1
            if partner[e] >= 0 and _step(t, pos, e, fwd) == partner[e]:
                e = partner[e]
                length += 1
            length_nodes = length + 1
            nn = _step(t, pos, e, fwd)
            if nn == p or length_nodes + 3 > n:
                break
            c_ps = edge_cost(P, p, s, lift, thr, table, inv_step)
            c_en = edge_cost(P, e, nn, lift, thr, table, inv_step)
            removed = c_ps + c_en - edge_cost(P, p, nn, lift, thr, table, inv_step)
            if units == 0 and partner[s] == e:
                flip = c_ps + c_en - edge_cost(P, p, e, lift, thr, table, inv_step) - edge_cost(P, s, nn, lift, thr, table, inv_step)
                if flip > best:
                    best = flip
                    bkind = 1
                    bp, bs, be, bn = p, s, e, nn
            if removed <= EPS:
                continue
            ps = pos[s]
            for endk in range(2):
                x = s if endk == 0 else e
                other = e if endk == 0 else s
                for k in range(m):
                    c = nbr[x, k]
                    if c < 0:
                        break
                    cx = edge_cost(P, x, c, lift, thr, table, inv_step)
                    if cx >= removed - EPS:
                        break
                    off = (pos[c] - ps) % n if fwd else (ps - pos[c]) % n
                    if off < length_nodes or c == p or c == nn:
                        continue
                    for dside in range(2):
                        d = _step(t, pos, c, dside == 0)
                        if partner[c] == d or d == p or d == nn:
                            continue
                        offd = (pos[d] - ps) % n if fwd else (ps - pos[d]) % n
                        if offd < length_nodes:
                            continue
                        g = removed + edge_cost(P, c, d, lift, thr, table, inv_step) - cx - edge_cost(P, other, d, lift, thr, table, inv_step)
                        if g > best:
                            best = g
                            bkind = 2
                            bp, bs, be, bn = p, s, e, nn
                            # (c', d'): the insertion edge in the segment's direction; x meets c
                            if _step(t, pos, c, fwd) == d:
                                bc, bd = c, d
                                bkind = 2 if x == e else 3  # c' meets e: reversed; c' meets s: same way
                            else:
                                bc, bd = d, c
                                bkind = 2 if x == s else 3
    if bkind == 0:
        return 0.0, nlog
    if bkind == 1:
        nlog = _move(t, pos, bp, bs, be, bn, log, nlog)
        bc = bd = -1
    else:
        nlog = _move(t, pos, bp, bs, bc, bd, log, nlog)
        nlog = _move(t, pos, bp, bc, bn, be, log, nlog)
        if bkind == 3:
            nlog = _move(t, pos, bc, be, bs, bd, log, nlog)
    touched[0] = bp
    touched[1] = bs
    touched[2] = be
    touched[3] = bn
    touched[4] = bc
    touched[5] = bd
    return best, nlog


@njit(cache=True)
def _lk(P, partner, nbr, t, pos, t1, depth_max, breadth, lift, thr, table, inv_step, log, nlog, touched):
    """Lin–Kernighan chain of up to ``depth_max`` sequential 2-opt moves from the edges at ``t1``
    (``breadth`` first steps tried, then the best next step; an added edge is never removed), cut
    back to its best closing point; applied when that gains. Returns (gain, nlog)."""
    m = nbr.shape[1]
    chain = np.empty((depth_max, 2), np.int64)
    added = np.empty((depth_max, 2), np.int64)
    firsts = np.empty(breadth, np.int64)
    first_v = np.empty(breadth)
    for side in range(2):
        t2 = _step(t, pos, t1, side == 0)
        if partner[t1] == t2:
            continue
        g_open = edge_cost(P, t1, t2, lift, thr, table, inv_step)
        # the best `breadth` first steps
        nf = 0
        fwd = t[(pos[t1] + 1) % t.size] == t2
        for k in range(m):
            t3 = nbr[t2, k]
            if t3 < 0:
                break
            g1 = g_open - edge_cost(P, t2, t3, lift, thr, table, inv_step)
            if g1 <= EPS:
                break
            t4 = _step(t, pos, t3, not fwd)
            if t3 == t1 or t4 == t2 or partner[t3] == t4:
                continue
            v = g1 + edge_cost(P, t3, t4, lift, thr, table, inv_step)
            q = nf if nf < breadth else breadth - 1
            if nf == breadth and v <= first_v[q]:
                continue
            while q > 0 and first_v[q - 1] < v:
                firsts[q] = firsts[q - 1]
                first_v[q] = first_v[q - 1]
                q -= 1
            firsts[q] = t3
            first_v[q] = v
            if nf < breadth:
                nf += 1
        for b in range(nf):
            cur = t2
            g = g_open
            depth = 0
            best = EPS
            best_depth = 0
            nchain = 0
            t3 = firsts[b]
            while True:
                fwd = t[(pos[t1] + 1) % t.size] == cur
                t4 = _step(t, pos, t3, not fwd)
                g = g - edge_cost(P, cur, t3, lift, thr, table, inv_step) + edge_cost(P, t3, t4, lift, thr, table, inv_step)
                nchain = _move(t, pos, t1, cur, t4, t3, chain, nchain)
                added[depth, 0] = cur
                added[depth, 1] = t3
                depth += 1
                closed = g - edge_cost(P, t4, t1, lift, thr, table, inv_step)
                if closed > best:
                    best = closed
                    best_depth = depth
                cur = t4
                if depth >= depth_max:
                    break
                fwd = t[(pos[t1] + 1) % t.size] == cur
                bv = -np.inf
                t3 = -1
                for k in range(m):
                    u3 = nbr[cur, k]
                    if u3 < 0:
                        break
                    g1 = g - edge_cost(P, cur, u3, lift, thr, table, inv_step)
                    if g1 <= EPS:
                        break
                    u4 = _step(t, pos, u3, not fwd)
                    if u3 == t1 or u4 == cur or partner[u3] == u4:
                        continue
                    tabu = False
                    for q in range(depth):
                        if (added[q, 0] == u3 and added[q, 1] == u4) or (added[q, 0] == u4 and added[q, 1] == u3):
                            tabu = True
                            break
                    if tabu:
                        continue
                    v = g1 + edge_cost(P, u3, u4, lift, thr, table, inv_step)
                    if v > bv:
                        bv = v
                        t3 = u3
                if t3 < 0:
                    break
            for q in range(nchain - 1, best_depth - 1, -1):
                _reverse(t, pos, chain[q, 0], chain[q, 1], chain, -2)
            if best_depth > 0:
                touched[:] = -1
                touched[0] = t1
                touched[1] = t2
                for q in range(best_depth):
                    if 3 + 2 * q < touched.size:
                        touched[2 + 2 * q] = added[q, 0]
                        touched[3 + 2 * q] = added[q, 1]
                    if nlog >= 0:
                        if nlog < log.shape[0]:
                            log[nlog, 0] = chain[q, 0]
                            log[nlog, 1] = chain[q, 1]
                            nlog += 1
                        else:
                            nlog = -1
                return best, nlog
    return 0.0, nlog


@njit(cache=True)
def local_search(P, partner, nbr, t, pos, queue, inq, head, count, budget, or_length, lk_depth, lift, thr, table,
                 inv_step, log, nlog):
    """Improve ``t`` with 2-opt, or-opt and (``lk_depth`` > 1) Lin–Kernighan chains from the points in
    the work queue until it is empty or ``budget`` points were looked at. Returns (gain, head, count, nlog)."""
    n = t.size
    total = 0.0
    touched = np.empty(max(6, 2 + 2 * lk_depth), np.int64)
    done = 0
    while count > 0 and done < budget:
        a = queue[head]
        head = (head + 1) % n
        count -= 1
        inq[a] = False
        done += 1
        while True:
            g, nlog = _two_opt(P, partner, nbr, t, pos, a, lift, thr, table, inv_step, log, nlog, touched)
            if g <= EPS:
                touched[:] = -1
                g, nlog = _or_opt(P, partner, nbr, t, pos, a, or_length, lift, thr, table, inv_step, log, nlog,
                                  touched)
            if g <= EPS and lk_depth > 1:
                g, nlog = _lk(P, partner, nbr, t, pos, a, lk_depth, 3, lift, thr, table, inv_step, log, nlog, touched)
            if g <= EPS:
                break
            total += g
            for k in range(touched.size):
                v = touched[k]
                if v >= 0:
                    count = _push(queue, inq, head, count, v)
                    if partner[v] >= 0:
                        count = _push(queue, inq, head, count, partner[v])
    return total, head, count, nlog


@njit(cache=True)
def seed_rng(seed):
    """Seed numba's random generator."""
    np.random.seed(seed)


@njit(cache=True)
def _free_cut(t, partner, p):
    """Position ``p`` or the next one, so that the edge after it is not a stroke."""
    n = t.size
    if partner[t[p % n]] == t[(p + 1) % n]:
        return (p + 1) % n
    return p % n


@njit(cache=True)
def iterate(P, partner, nbr, t, pos, kicks, window, or_length, lk_depth, lift, thr, table, inv_step, log, current,
            slack, best_t, best):
    """``kicks`` rounds of iterated local search: a segment swap in a random window (2 to
    ``window`` positions per side), local search from its ends, kept when it costs less than
    ``current + slack``, else undone. With ``slack > 0`` the cheapest tour met is copied to
    ``best_t``. Returns (current, best) costs."""
    n = t.size
    if n < 8:
        return current, best
    queue = np.empty(n, np.int64)
    inq = np.zeros(n, np.bool_)
    w = max(2, min(window, (n - 2) // 3))
    for _ in range(kicks):
        wi = 2 + np.random.randint(0, w - 1)
        i = _free_cut(t, partner, np.random.randint(0, n))
        j = _free_cut(t, partner, i + 1 + np.random.randint(0, wi))
        k = _free_cut(t, partner, j + 1 + np.random.randint(0, wi))
        if (j - i) % n >= (k - i) % n or (k - i) % n == 0 or (j - i) % n == 0 or (k - i) % n + 2 > n:
            continue
        a = t[i]
        b1 = t[(i + 1) % n]
        b2 = t[j]
        c1 = t[(j + 1) % n]
        c2 = t[k]
        d = t[(k + 1) % n]
        delta = (edge_cost(P, a, c1, lift, thr, table, inv_step) + edge_cost(P, c2, b1, lift, thr, table, inv_step)
                 + edge_cost(P, b2, d, lift, thr, table, inv_step) - edge_cost(P, a, b1, lift, thr, table, inv_step)
                 - edge_cost(P, b2, c1, lift, thr, table, inv_step) - edge_cost(P, c2, d, lift, thr, table, inv_step))
        nlog = 0
        # a b1..b2 c1..c2 d -> a c1..c2 b1..b2 d by three 2-opt moves
        nlog = _move(t, pos, a, b1, c2, d, log, nlog)
        nlog = _move(t, pos, a, c2, c1, b2, log, nlog)
        nlog = _move(t, pos, c2, b2, b1, d, log, nlog)
        head = 0
        count = 0
        for v in (a, b1, b2, c1, c2, d):
            count = _push(queue, inq, head, count, v)
        gain, head, count, nlog = local_search(P, partner, nbr, t, pos, queue, inq, head, count, 1 << 40,
                                               or_length, lk_depth, lift, thr, table, inv_step, log, nlog)
        new = current + delta - gain
        if new < current - EPS or (slack > 0 and new < current + slack) or nlog < 0:
            current = new
            if new < best - EPS:
                best = new
                if slack > 0:
                    best_t[:] = t
        else:
            for q in range(nlog - 1, -1, -1):
                _reverse(t, pos, log[q, 0], log[q, 1], log, -2)
    return current, best
