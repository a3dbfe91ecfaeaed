/* Kernels of the sparse engine (robocodraw.planning.sparse), in C: no cost matrix.

The drawing is a symmetric TSP on points: home (point 0) and each stroke's two ends, joined by a
*fixed* edge that every tour keeps (the stroke itself). A tour is an array t of points with
pos[t[p]] = p; a move never removes a fixed edge. Costs come from the points' coordinates: g(d) of
the distance d, either the paper's d + lift * (d > threshold) (no table) or a table of g sampled
every 1 / inv_step (linear in between).

Moves: 2-opt, or-opt (1..or_length strokes moved to a candidate edge, either way round; a stroke
flipped in place) and Lin-Kernighan chains of 2-opt moves, all as reversals of the shorter side,
over candidate lists (the m nearest points of every point) with a work queue of points to look at
(don't-look bits). An LK chain is searched on a virtual walk (a few segments of the tour it started
from, no array changed) and reversed into the tour only when it closes with a gain. Iterated local
search: a random segment swap (double bridge) inside a short window, local search from its six
ends, kept when the tour costs less than before plus a slack, else undone from the log of reversals.

Loaded with ctypes (robocodraw/planning/_sparse_c.py); plain C, no Python API. Compiled, the
engine starts in milliseconds, where numba's cached kernels took 0.5 s to load in a fresh process.
Every array is owned by the caller (numpy); the functions allocate only their own scratch and
return -1 when that fails. Indices follow Python's modulo (md), as the numba original did. */

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef int64_t i64;

#define EPS 1e-9

/* The drawing and its cost, shared by every call (the layout of SparseProblem in _sparse_c.py). */
typedef struct {
    const double *P;      /* n x 2 coordinates */
    const i64 *partner;   /* the other end of each point's stroke, -1 for home */
    const i64 *nbr;       /* n x m candidate lists, -1 padded */
    i64 n;
    i64 m;
    double lift;
    double thr;
    const double *table;  /* tsize samples of the cost, or none (tsize 0) */
    i64 tsize;
    double inv_step;
} Problem;

/* A tour and its work queue. */
typedef struct {
    i64 *t;
    i64 *pos;
    i64 *queue;
    uint8_t *inq;
    i64 head;
    i64 count;
} Tour;

/* A log of reversals (pairs of positions); nlog = -1 once it overflowed, -2 when not logging. */
typedef struct {
    i64 *pairs;
    i64 capacity;
} Log;

static inline i64 md(i64 a, i64 n) {
    a %= n;
    return a < 0 ? a + n : a;
}

/* The point after (forward) or before v along the tour. */
static inline i64 step(const i64 *t, const i64 *pos, i64 n, i64 v, int forward) {
    i64 p = pos[v];
    if (forward) return t[p + 1 == n ? 0 : p + 1];
    return t[p == 0 ? n - 1 : p - 1];
}

static inline double edge_cost(const Problem *q, i64 i, i64 j) {
    double dx = q->P[2 * i] - q->P[2 * j];
    double dy = q->P[2 * i + 1] - q->P[2 * j + 1];
    double d = sqrt(dx * dx + dy * dy);
    if (q->tsize == 0) return d > q->thr ? d + q->lift : d;
    double x = d * q->inv_step;
    i64 k = (i64)x;
    if (k >= q->tsize - 1) k = q->tsize - 2;
    return q->table[k] + (x - (double)k) * (q->table[k + 1] - q->table[k]);
}

/* Cost of the cyclic tour t, its fixed edges (the strokes) left out. */
double rc_tour_cost(const Problem *q, const i64 *t) {
    i64 n = q->n;
    double s = 0.0;
    for (i64 p = 0; p < n; p++) {
        i64 a = t[p], b = t[(p + 1) % n];
        if (q->partner[a] != b) s += edge_cost(q, a, b);
    }
    return s;
}

static i64 find_root(i64 *parent, i64 a) {
    while (parent[a] != a) {
        parent[a] = parent[parent[a]];
        a = parent[a];
    }
    return a;
}

/* Follow a fragment (stroke and matching edges) from its free end v to the other end; with record
   the points are appended to tour and marked visited. Returns the end; *count is updated. */
static i64 walk(i64 v, const i64 *partner, const i64 *link, uint8_t *visited, i64 *tour, i64 *count, int record) {
    i64 prev = -1;
    for (;;) {
        if (record) {
            visited[v] = 1;
            tour[(*count)++] = v;
        }
        i64 next = -1;
        i64 options[3] = {partner[v], link[2 * v], link[2 * v + 1]};
        for (int k = 0; k < 3; k++) {
            i64 w = options[k];
            if (w >= 0 && w != prev && !visited[w]) {
                next = w;
                break;
            }
        }
        if (next < 0) return v;
        prev = v;
        v = next;
    }
}

/* Greedy edge construction, then a nearest-free-end walk joining the fragments.

   Candidate edges (eu[k], ev[k]) are taken in order (cheapest first) when both ends have room (a
   stroke end takes one edge besides its stroke, home two) and no cycle closes. The fragments are
   then chained from home's: from the current free end to the nearest free end of an unvisited
   fragment (candidate lists first, else a scan). Writes the tour; returns 0, or -1 without memory. */
int rc_greedy_matching(const Problem *q, const i64 *order, i64 n_edges, const i64 *eu, const i64 *ev, i64 *tour) {
    i64 n = q->n, m = q->m;
    const i64 *partner = q->partner;
    i64 *link = malloc(sizeof(i64) * 2 * n);
    i64 *deg = calloc(n, sizeof(i64));
    i64 *cap = malloc(sizeof(i64) * n);
    i64 *parent = malloc(sizeof(i64) * n);
    i64 *ends = malloc(sizeof(i64) * n);
    uint8_t *visited = calloc(n, 1);
    int status = 0;
    if (!link || !deg || !cap || !parent || !ends || !visited) {
        status = -1;
        goto done;
    }
    for (i64 v = 0; v < n; v++) {
        link[2 * v] = link[2 * v + 1] = -1;
        cap[v] = partner[v] < 0 ? 2 : 1;
        parent[v] = v;
    }
    for (i64 v = 0; v < n; v++)
        if (partner[v] > v) parent[find_root(parent, partner[v])] = find_root(parent, v);
    for (i64 e = 0; e < n_edges; e++) {
        i64 k = order[e], a = eu[k], b = ev[k];
        if (deg[a] >= cap[a] || deg[b] >= cap[b]) continue;
        i64 ra = find_root(parent, a), rb = find_root(parent, b);
        if (ra == rb) continue;
        parent[ra] = rb;
        link[2 * a + deg[a]++] = b;
        link[2 * b + deg[b]++] = a;
    }
    i64 n_ends = 0;
    for (i64 v = 0; v < n; v++)
        if (deg[v] < cap[v]) ends[n_ends++] = v;
    i64 count = 0, cur = 0;
    if (deg[0] == 2) { /* home inside a path: one of its fragment's free ends */
        i64 ignored = 0;
        cur = walk(0, partner, link, visited, tour, &ignored, 0);
    }
    i64 start = cur;
    for (;;) {
        cur = walk(start, partner, link, visited, tour, &count, 1);
        if (count >= n) break;
        i64 best = -1;
        for (i64 k = 0; k < m; k++) {
            i64 w = q->nbr[cur * m + k];
            if (w >= 0 && !visited[w] && deg[w] < cap[w]) {
                best = w;
                break;
            }
        }
        if (best < 0) {
            double bv = INFINITY;
            for (i64 e = 0; e < n_ends; e++) {
                i64 w = ends[e];
                if (!visited[w]) {
                    double c = edge_cost(q, cur, w);
                    if (c < bv) {
                        bv = c;
                        best = w;
                    }
                }
            }
        }
        start = best;
    }
done:
    free(link);
    free(deg);
    free(cap);
    free(parent);
    free(ends);
    free(visited);
    return status;
}

/* Reverse the cyclic positions i..j, or the complement when shorter (the same cycle); logs (i, j)
   (the same call undoes it). Returns the new log length. */
static i64 reverse(i64 *t, i64 *pos, i64 n, i64 i, i64 j, const Log *log, i64 nlog) {
    i64 length = md(j - i, n) + 1;
    if (2 * length > n) {
        i64 i2 = md(j + 1, n), j2 = md(i - 1, n);
        i = i2;
        j = j2;
        length = n - length;
    }
    i64 a = i, b = j; /* a walks forward from i, b backward from j, both wrapping */
    for (i64 k = 0; k < length / 2; k++) {
        i64 ta = t[a];
        t[a] = t[b];
        t[b] = ta;
        pos[t[a]] = a;
        pos[t[b]] = b;
        if (++a == n) a = 0;
        if (--b < 0) b = n - 1;
    }
    if (nlog >= 0 && nlog < log->capacity) {
        log->pairs[2 * nlog] = i;
        log->pairs[2 * nlog + 1] = j;
        return nlog + 1;
    }
    return nlog >= 0 ? -1 : nlog;
}

/* 2-opt on tour edges a-b and c-d (b after a and d after c, the same way round): adds a-c, b-d. */
static i64 move(i64 *t, i64 *pos, i64 n, i64 a, i64 b, i64 c, i64 d, const Log *log, i64 nlog) {
    if (step(t, pos, n, a, 1) == b) return reverse(t, pos, n, pos[b], pos[c], log, nlog);
    return reverse(t, pos, n, pos[a], pos[d], log, nlog);
}

static void push(Tour *tour, i64 n, i64 v) {
    if (!tour->inq[v]) {
        tour->inq[v] = 1;
        tour->queue[(tour->head + tour->count) % n] = v;
        tour->count++;
    }
}

/* Best improving 2-opt move removing an edge at a; applied. Returns the gain. */
static double two_opt(const Problem *q, i64 *t, i64 *pos, i64 a, const Log *log, i64 *nlog, i64 *touched, i64 n_touched) {
    i64 n = q->n, m = q->m;
    const i64 *partner = q->partner;
    double best = EPS;
    i64 bb = -1, bc = -1, bd = -1;
    for (int side = 0; side < 2; side++) {
        int fwd = side == 0;
        i64 b = step(t, pos, n, a, fwd);
        if (partner[a] == b) continue;
        double g1 = edge_cost(q, a, b);
        for (i64 k = 0; k < m; k++) {
            i64 c = q->nbr[a * m + k];
            if (c < 0) break;
            double g = g1 - edge_cost(q, a, c);
            if (g <= EPS) break;
            i64 d = step(t, pos, n, c, fwd);
            if (c == b || d == a || partner[c] == d) continue;
            double delta = g + edge_cost(q, c, d) - edge_cost(q, b, d);
            if (delta > best) {
                best = delta;
                bb = b;
                bc = c;
                bd = d;
            }
        }
    }
    if (bb < 0) return 0.0;
    *nlog = move(t, pos, n, a, bb, bc, bd, log, *nlog);
    touched[0] = a;
    touched[1] = bb;
    touched[2] = bc;
    touched[3] = bd;
    for (i64 k = 4; k < n_touched; k++) touched[k] = -1;
    return best;
}

/* Best improving or-opt move of 1..or_length strokes starting at s (either way along the tour), or
   a flip of the stroke at s in place; applied. Returns the gain. */
static double or_opt(const Problem *q, i64 *t, i64 *pos, i64 s, i64 or_length, const Log *log, i64 *nlog, i64 *touched) {
    i64 n = q->n, m = q->m;
    const i64 *partner = q->partner;
    double best = EPS;
    int bkind = 0;
    i64 bp = -1, bs = -1, be = -1, bn = -1, bc = -1, bd = -1;
    for (int side = 0; side < 2; side++) {
        int fwd = side == 0;
        i64 p = step(t, pos, n, s, !fwd);
        if (partner[p] == s) continue;
        i64 e = s, length = 0;
        for (i64 units = 0; units < or_length; units++) {
            /* extend the segment by one unit (a stroke, or home alone) */
            if (units > 0) {
                i64 nx = step(t, pos, n, e, fwd);
                if (nx == p) break;
                e = nx;
                length++;
            }
            if (partner[e] >= 0 && step(t, pos, n, e, fwd) == partner[e]) {
                e = partner[e];
                length++;
            }
            i64 length_nodes = length + 1;
            i64 nn = step(t, pos, n, e, fwd);
            if (nn == p || length_nodes + 3 > n) break;
            double c_ps = edge_cost(q, p, s), c_en = edge_cost(q, e, nn);
            double removed = c_ps + c_en - edge_cost(q, p, nn);
            if (units == 0 && partner[s] == e) {
                double flip = c_ps + c_en - edge_cost(q, p, e) - edge_cost(q, s, nn);
                if (flip > best) {
                    best = flip;
                    bkind = 1;
                    bp = p;
                    bs = s;
                    be = e;
                    bn = nn;
                }
            }
            if (removed <= EPS) continue;
            i64 ps = pos[s];
            for (int endk = 0; endk < 2; endk++) {
                i64 x = endk == 0 ? s : e, other = endk == 0 ? e : s;
                for (i64 k = 0; k < m; k++) {
                    i64 c = q->nbr[x * m + k];
                    if (c < 0) break;
                    double cx = edge_cost(q, x, c);
                    if (cx >= removed - EPS) break;
                    i64 off = fwd ? md(pos[c] - ps, n) : md(ps - pos[c], n);
                    if (off < length_nodes || c == p || c == nn) continue;
                    for (int dside = 0; dside < 2; dside++) {
                        i64 d = step(t, pos, n, c, dside == 0);
                        if (partner[c] == d || d == p || d == nn) continue;
                        i64 offd = fwd ? md(pos[d] - ps, n) : md(ps - pos[d], n);
                        if (offd < length_nodes) continue;
                        double g = removed + edge_cost(q, c, d) - cx - edge_cost(q, other, d);
                        if (g > best) {
                            best = g;
                            bp = p;
                            bs = s;
                            be = e;
                            bn = nn;
                            /* (c', d'): the insertion edge in the segment's direction; x meets c */
                            if (step(t, pos, n, c, fwd) == d) {
                                bc = c;
                                bd = d;
                                bkind = x == e ? 2 : 3; /* c' meets e: reversed; c' meets s: same way */
                            } else {
                                bc = d;
                                bd = c;
                                bkind = x == s ? 2 : 3;
                            }
                        }
                    }
                }
            }
        }
    }
    if (bkind == 0) return 0.0;
    if (bkind == 1) {
        *nlog = move(t, pos, n, bp, bs, be, bn, log, *nlog);
        bc = bd = -1;
    } else {
        *nlog = move(t, pos, n, bp, bs, bc, bd, log, *nlog);
        *nlog = move(t, pos, n, bp, bc, bn, be, log, *nlog);
        if (bkind == 3) *nlog = move(t, pos, n, bc, be, bs, bd, log, *nlog);
    }
    touched[0] = bp;
    touched[1] = bs;
    touched[2] = be;
    touched[3] = bn;
    touched[4] = bc;
    touched[5] = bd;
    return best;
}

/* Candidate steps tried at each chain depth, best first, before the chain gives up there (deeper
   than listed: 1). */
static const int LK_BREADTH[] = {5, 3, 2};
#define LK_BREADTH_LEVELS ((i64)(sizeof LK_BREADTH / sizeof LK_BREADTH[0]))
#define LK_MAX_BREADTH 5

/* A segment of a chain's walk: the walk indices first..last of the tour the chain started from
   (its walk from t1 through t2), walked from first to last (descending when first > last). */
typedef struct {
    i64 first, last;
} Segment;

/* The tour as a chain's moves so far leave it, without changing the arrays: the walk from t1 through
   the chain's open end, as nseg segments of the starting walk (segment 0 is t1 alone). */
typedef struct {
    Segment *seg;
    i64 nseg;
} Walk;

/* A Lin-Kernighan chain under construction: sequential 2-opt moves, all with t1 fixed, kept virtual
   (one Walk per depth) until the chain closes with a gain; then applied, as reversals. */
typedef struct {
    const Problem *q;
    const i64 *t, *pos;
    i64 t1, depth_max;
    int forward;      /* the starting walk from t1 through t2 runs forward along the array */
    Segment *segs;    /* (depth_max + 1) walks of depth_max + 2 segments */
    i64 nchain;       /* moves of the closed chain */
    i64 *added;       /* the edge added at each depth, as a pair (cur, t3) */
    i64 *removed_end; /* t4 at each depth */
} Chain;

/* A chain step: add cur-t3, remove t3-t4; gain is the chain's gain after it, with t4's edge to t1 open. */
typedef struct {
    i64 t3, t4;
    double gain;
} Step;

/* x's place on the starting walk (t1: 0, t2: 1, ...). */
static inline i64 walk_index(const Chain *c, i64 x) {
    i64 n = c->q->n, d = c->forward ? c->pos[x] - c->pos[c->t1] : c->pos[c->t1] - c->pos[x];
    return d < 0 ? d + n : d;
}

/* The point at place r of the starting walk. */
static inline i64 walk_point(const Chain *c, i64 r) {
    i64 n = c->q->n, p = c->forward ? c->pos[c->t1] + r : c->pos[c->t1] - r;
    return c->t[p >= n ? p - n : p < 0 ? p + n : p];
}

/* The segment of w that holds place r of the starting walk (the segments cover every place once). */
static inline i64 segment_of(const Walk *w, i64 r) {
    for (i64 s = 0; s < w->nseg - 1; s++) {
        i64 lo = w->seg[s].first, hi = w->seg[s].last;
        if (lo > hi) {
            i64 x = lo;
            lo = hi;
            hi = x;
        }
        if (lo <= r && r <= hi) return s;
    }
    return w->nseg - 1;
}

/* The point before x on the walk w. */
static i64 walk_before(const Chain *c, const Walk *w, i64 x) {
    if (w->seg == c->segs) return step(c->t, c->pos, c->q->n, x, !c->forward); /* the starting walk */
    i64 r = walk_index(c, x), s = segment_of(w, r);
    const Segment *g = &w->seg[s];
    if (r == g->first) return walk_point(c, w->seg[s == 0 ? w->nseg - 1 : s - 1].last);
    return walk_point(c, g->first < g->last ? r - 1 : r + 1);
}

/* into out: the walk after the step that makes t4 the open end (t1, t4, ..., cur, t3, ...: the walk
   from cur to t4 reversed). */
static void walk_step(const Chain *c, const Walk *w, i64 t4, Walk *out) {
    i64 r = walk_index(c, t4), s = segment_of(w, r);
    memcpy(out->seg, w->seg, sizeof(Segment) * w->nseg);
    out->nseg = w->nseg;
    Segment g = w->seg[s];
    if (r != g.last) { /* split after t4 */
        memmove(out->seg + s + 2, out->seg + s + 1, sizeof(Segment) * (w->nseg - s - 1));
        out->seg[s + 1] = (Segment){g.first < g.last ? r + 1 : r - 1, g.last};
        out->seg[s].last = r;
        out->nseg++;
    }
    for (i64 i = 1, j = s; i <= j; i++, j--) {
        Segment x = out->seg[i], y = out->seg[j];
        out->seg[i] = (Segment){y.last, y.first};
        out->seg[j] = (Segment){x.last, x.first};
    }
}

/* The best `breadth` steps from the chain end cur (gain g so far) on the walk w, never removing an
   edge the chain added; into out, best first. Returns how many. */
static int chain_candidates(const Chain *c, const Walk *w, i64 cur, double g, i64 depth, int breadth, Step *out) {
    const Problem *q = c->q;
    i64 m = q->m;
    int nf = 0;
    for (i64 k = 0; k < m; k++) {
        i64 u3 = q->nbr[cur * m + k];
        if (u3 < 0) break;
        double g1 = g - edge_cost(q, cur, u3);
        if (g1 <= EPS) break; /* the lists are sorted by cost: no later candidate gains */
        if (u3 == c->t1) continue;
        i64 u4 = walk_before(c, w, u3);
        if (u4 == cur || q->partner[u3] == u4) continue;
        double v = g1 + edge_cost(q, u3, u4);
        int tabu = 0;
        for (i64 r = 0; r < depth && !tabu; r++)
            tabu = (c->added[2 * r] == u3 && c->added[2 * r + 1] == u4) ||
                   (c->added[2 * r] == u4 && c->added[2 * r + 1] == u3);
        if (tabu) continue;
        int slot = nf < breadth ? nf : breadth - 1;
        if (nf == breadth && v <= out[slot].gain) continue;
        while (slot > 0 && out[slot - 1].gain < v) {
            out[slot] = out[slot - 1];
            slot--;
        }
        out[slot] = (Step){u3, u4, v};
        if (nf < breadth) nf++;
    }
    return nf;
}

/* Extend the chain (depth moves, the walk w, cur its open end, g its gain with the edge t1-cur
   open) depth first, LK_BREADTH candidates per depth. Returns the gain of an improving tour, with
   c->nchain its moves (the chain cut back to its best closing point), or 0. */
static double chain_extend(Chain *c, const Walk *w, i64 cur, double g, i64 depth) {
    if (depth >= c->depth_max) return 0.0;
    const Problem *q = c->q;
    Step cand[LK_MAX_BREADTH];
    int nc = chain_candidates(c, w, cur, g, depth, depth < LK_BREADTH_LEVELS ? LK_BREADTH[depth] : 1, cand);
    Walk next = {c->segs + (depth + 1) * (c->depth_max + 2), 0};
    for (int b = 0; b < nc; b++) {
        i64 t3 = cand[b].t3, t4 = cand[b].t4;
        double g2 = cand[b].gain;
        c->added[2 * depth] = cur;
        c->added[2 * depth + 1] = t3;
        c->removed_end[depth] = t4;
        double closed = g2 - edge_cost(q, t4, c->t1), deeper = 0.0;
        if (depth + 1 < c->depth_max) {
            walk_step(c, w, t4, &next);
            deeper = chain_extend(c, &next, t4, g2, depth + 1);
        }
        if (deeper > EPS && deeper > closed) return deeper;
        if (closed > EPS) {
            c->nchain = depth + 1;
            return closed;
        }
    }
    return 0.0;
}

/* Lin-Kernighan chain of up to depth_max sequential 2-opt moves from the edges at t1
   (chain_extend), applied when it gains. added and removed_end hold depth_max pairs and points,
   segs (depth_max + 1) * (depth_max + 2) segments. Returns the gain. */
static double lin_kernighan(const Problem *q, i64 *t, i64 *pos, i64 t1, i64 depth_max, const Log *log, i64 *nlog,
                            i64 *touched, i64 n_touched, i64 *added, i64 *removed_end, Segment *segs) {
    for (int side = 0; side < 2; side++) {
        i64 t2 = step(t, pos, q->n, t1, side == 0);
        if (q->partner[t1] == t2) continue;
        Chain c = {q, t, pos, t1, depth_max, side == 0, segs, 0, added, removed_end};
        segs[0] = (Segment){0, 0};
        segs[1] = (Segment){1, q->n - 1};
        Walk start = {segs, 2};
        double gain = chain_extend(&c, &start, t2, edge_cost(q, t1, t2), 0);
        if (gain <= EPS) continue;
        for (i64 k = 0; k < n_touched; k++) touched[k] = -1;
        touched[0] = t1;
        touched[1] = t2;
        for (i64 r = 0; r < c.nchain; r++) {
            if (3 + 2 * r < n_touched) {
                touched[2 + 2 * r] = added[2 * r];
                touched[3 + 2 * r] = added[2 * r + 1];
            }
            *nlog = move(t, pos, q->n, t1, added[2 * r], removed_end[r], added[2 * r + 1], log, *nlog);
        }
        return gain;
    }
    return 0.0;
}

/* Scratch of local_search: touched points and the LK chain. */
typedef struct {
    i64 *touched;
    i64 n_touched;
    i64 *added;
    i64 *removed_end;
    Segment *segs;
} Scratch;

static int scratch_alloc(Scratch *s, i64 lk_depth) {
    i64 depth = lk_depth > 1 ? lk_depth : 1;
    s->n_touched = 2 + 2 * depth > 6 ? 2 + 2 * depth : 6;
    s->touched = malloc(sizeof(i64) * s->n_touched);
    s->added = malloc(sizeof(i64) * 2 * depth);
    s->removed_end = malloc(sizeof(i64) * depth);
    s->segs = malloc(sizeof(Segment) * (depth + 1) * (depth + 2));
    return s->touched && s->added && s->removed_end && s->segs ? 0 : -1;
}

static void scratch_free(Scratch *s) {
    free(s->touched);
    free(s->added);
    free(s->removed_end);
    free(s->segs);
}

static double search(const Problem *q, Tour *tour, i64 budget, i64 or_length, i64 lk_depth, const Log *log, i64 *nlog,
                     Scratch *s) {
    i64 n = q->n;
    double total = 0.0;
    i64 done = 0;
    while (tour->count > 0 && done < budget) {
        i64 a = tour->queue[tour->head];
        if (++tour->head == n) tour->head = 0;
        tour->count--;
        tour->inq[a] = 0;
        done++;
        for (;;) {
            double g = two_opt(q, tour->t, tour->pos, a, log, nlog, s->touched, s->n_touched);
            if (g <= EPS) {
                for (i64 k = 0; k < s->n_touched; k++) s->touched[k] = -1;
                g = or_opt(q, tour->t, tour->pos, a, or_length, log, nlog, s->touched);
            }
            if (g <= EPS && lk_depth > 1)
                g = lin_kernighan(q, tour->t, tour->pos, a, lk_depth, log, nlog, s->touched, s->n_touched, s->added,
                                  s->removed_end, s->segs);
            if (g <= EPS) break;
            total += g;
            for (i64 k = 0; k < s->n_touched; k++) {
                i64 v = s->touched[k];
                if (v >= 0) {
                    push(tour, n, v);
                    if (q->partner[v] >= 0) push(tour, n, q->partner[v]);
                }
            }
        }
    }
    return total;
}

/* Improve the tour with 2-opt, or-opt and (lk_depth > 1) Lin-Kernighan chains from the points in
   the work queue until it is empty or budget points were looked at. Updates tour->head and
   tour->count. Writes the gain into *gain; returns 0, or -1 without memory. */
int rc_local_search(const Problem *q, Tour *tour, i64 budget, i64 or_length, i64 lk_depth, double *gain) {
    Scratch s;
    Log none = {NULL, 0};
    i64 nlog = -2;
    int status = scratch_alloc(&s, lk_depth);
    if (status == 0) *gain = search(q, tour, budget, or_length, lk_depth, &none, &nlog, &s);
    scratch_free(&s);
    return status;
}

/* xorshift64* (Vigna): the kicks' random numbers, from a caller-held state (never 0). */
static inline uint64_t next_random(uint64_t *state) {
    uint64_t x = *state;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *state = x;
    return x * 0x2545F4914F6CDD1DULL;
}

/* A uniform integer in [0, k), k > 0. */
static inline i64 random_below(uint64_t *state, i64 k) {
    return (i64)((next_random(state) >> 11) * (1.0 / 9007199254740992.0) * (double)k);
}

/* Position p or the next one, so that the edge after it is not a stroke. */
static inline i64 free_cut(const i64 *t, const i64 *partner, i64 n, i64 p) {
    if (partner[t[p % n]] == t[(p + 1) % n]) return (p + 1) % n;
    return p % n;
}

/* kicks rounds of iterated local search: a segment swap in a random window (2 to window positions
   per side), local search from its ends, kept when it costs less than current + slack, else undone.
   With slack > 0 the cheapest tour met is copied to best_t. costs[0] (current) and costs[1] (best)
   are updated. log holds log_capacity reversals. Returns 0, or -1 without memory. */
int rc_iterate(const Problem *q, i64 *t, i64 *pos, i64 kicks, i64 window, i64 or_length, i64 lk_depth, i64 *log_pairs,
               i64 log_capacity, double slack, i64 *best_t, double *costs, uint64_t *rng) {
    i64 n = q->n;
    const i64 *partner = q->partner;
    if (n < 8) return 0;
    double current = costs[0], best = costs[1];
    Scratch s;
    Tour tour = {t, pos, malloc(sizeof(i64) * n), calloc(n, 1), 0, 0};
    Log log = {log_pairs, log_capacity};
    int status = scratch_alloc(&s, lk_depth);
    if (status != 0 || !tour.queue || !tour.inq) {
        status = -1;
        goto done;
    }
    i64 w = window < (n - 2) / 3 ? window : (n - 2) / 3;
    if (w < 2) w = 2;
    for (i64 kick = 0; kick < kicks; kick++) {
        i64 wi = 2 + random_below(rng, w - 1);
        i64 i = free_cut(t, partner, n, random_below(rng, n));
        i64 j = free_cut(t, partner, n, i + 1 + random_below(rng, wi));
        i64 k = free_cut(t, partner, n, j + 1 + random_below(rng, wi));
        i64 ji = md(j - i, n), ki = md(k - i, n);
        if (ji >= ki || ki == 0 || ji == 0 || ki + 2 > n) continue;
        i64 a = t[i], b1 = t[(i + 1) % n], b2 = t[j], c1 = t[(j + 1) % n], c2 = t[k], d = t[(k + 1) % n];
        double delta = edge_cost(q, a, c1) + edge_cost(q, c2, b1) + edge_cost(q, b2, d) - edge_cost(q, a, b1) -
                       edge_cost(q, b2, c1) - edge_cost(q, c2, d);
        i64 nlog = 0;
        /* a b1..b2 c1..c2 d -> a c1..c2 b1..b2 d by three 2-opt moves */
        nlog = move(t, pos, n, a, b1, c2, d, &log, nlog);
        nlog = move(t, pos, n, a, c2, c1, b2, &log, nlog);
        nlog = move(t, pos, n, c2, b2, b1, d, &log, nlog);
        tour.head = 0;
        tour.count = 0;
        i64 ends[6] = {a, b1, b2, c1, c2, d};
        for (int e = 0; e < 6; e++) push(&tour, n, ends[e]);
        double gain = search(q, &tour, (i64)1 << 40, or_length, lk_depth, &log, &nlog, &s);
        double now = current + delta - gain;
        if (now < current - EPS || (slack > 0 && now < current + slack) || nlog < 0) {
            current = now;
            if (now < best - EPS) {
                best = now;
                if (slack > 0) memcpy(best_t, t, sizeof(i64) * n);
            }
        } else {
            for (i64 r = nlog - 1; r >= 0; r--) reverse(t, pos, n, log_pairs[2 * r], log_pairs[2 * r + 1], &log, -2);
        }
    }
    costs[0] = current;
    costs[1] = best;
done:
    scratch_free(&s);
    free(tour.queue);
    free(tour.inq);
    return status;
}
