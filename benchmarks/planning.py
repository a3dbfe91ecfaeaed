"""Drawing-path optimisation benchmark: writes section "planning" of docs/benchmarks.md.

Instances
- 5 sets of 74 random strokes (seeds 0-4: polylines of 2-20 points, 6 px random-walk steps,
  clipped to 256x256, home (0, 0)), against the exact optimum (MILP) and the Held-Karp bound;
- 500 and 2000 random strokes at the same stroke density (canvas 256 * sqrt(K / 74) px square),
  against the Held-Karp bound;
- GTSPLIB instances (../shared/benchmarks/gtsplib) against their best-known costs;
- avatar groups G1-G5 (two py-avataaars avatars side by side, strokes from
  ``extract_strokes(line_image(gray))``, home at the bottom-left corner), in the layout of the
  paper's Table 2 (improvement over greedy, %).

Peers in the same run: vpype ``linesort`` and ``linesort --two-opt`` (in-process through
``vpype_cli.execute``, a zero-length stroke at home first) and LKH-3 via elkai (our ``lkh``).

Run: ``.venv/bin/python benchmarks/planning.py`` (``--quick`` for a short smoke run).
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, write_section  # noqa: E402

from robocodraw.drawing import Drawing  # noqa: E402
from robocodraw.planning import DEFAULT_SOLVER, PlanConfig, Solver, drawing_problem, pixel_cost, plan_drawing  # noqa: E402
from robocodraw.planning.exact import held_karp_bound  # noqa: E402
from robocodraw.planning.gtsp import solve_gtsp  # noqa: E402
from robocodraw.planning.gtsplib import read_gtsp  # noqa: E402

SHARED = Path(__file__).resolve().parent.parent.parent / "shared"
GTSPLIB = SHARED / "benchmarks" / "gtsplib"
HEURISTICS = (Solver.GREEDY, Solver.GREEDY_2OPT, Solver.GREEDY_LK, Solver.RKGA_2OPT, Solver.RKGA_LK, Solver.LKH)


def random_drawing(k: int, seed: int, size: float = 256.0) -> Drawing:
    """The issue's random strokes: 2-20 points, 6 px random-walk steps, clipped to the canvas."""
    rng = np.random.default_rng(seed)
    strokes = []
    for _ in range(k):
        n = rng.integers(2, 21)
        start = rng.uniform(0, size, 2)
        walk = np.vstack([start, start + np.cumsum(rng.normal(0.0, 6.0, (n - 1, 2)), axis=0)])
        strokes.append(np.clip(walk, 0, size))
    side = int(np.ceil(size))
    return Drawing(side, side, strokes)


def plan_cost(strokes: list[np.ndarray], home, lift_cost=30.0, lift_threshold=3.0) -> float:
    """The paper's cost of drawing ``strokes`` (oriented, in order) from and back to ``home``."""
    home = np.asarray(home, float)
    a = np.vstack([home] + [s[-1] for s in strokes])
    b = np.vstack([s[0] for s in strokes] + [home])
    return float(pixel_cost(lift_cost, lift_threshold)(a, b).sum())


def vpype_sort(drawing: Drawing, home, two_opt: bool) -> tuple[float, float]:
    """Cost and seconds of vpype ``linesort`` (``--two-opt``) with a zero-length stroke at home first.

    Assumes no input stroke is a zero-length stroke exactly at home (true for these instances)."""
    import vpype as vp
    import vpype_cli

    lc = vp.LineCollection()
    lc.append(np.array([complex(*home), complex(*home)]))
    for s in drawing.strokes:
        line = s[:, 0] + 1j * s[:, 1]
        lc.append(line if len(line) > 1 else np.repeat(line, 2))
    doc = vp.Document()
    doc.add(lc, 1)
    t0 = time.perf_counter()
    out = vpype_cli.execute("linesort --two-opt" if two_opt else "linesort", doc)
    seconds = time.perf_counter() - t0
    lines = list(out.layers[1])
    # --two-opt may move the home stroke (it reverses prefixes): read the sequence as a cycle from it
    k = next(i for i, ln in enumerate(lines) if len(ln) == 2 and np.all(np.abs(ln - complex(*home)) < 1e-9))
    lines = lines[k + 1:] + lines[:k]
    strokes = [np.column_stack([ln.real, ln.imag]) for ln in lines]
    return plan_cost(strokes, home), seconds


def timed_plan(drawing, solver, home, seed=0, time_limit=None, cpu: list | None = None):
    """Cost and wall seconds of one plan; the process CPU seconds are appended to ``cpu``."""
    c0 = time.process_time()
    plan = plan_drawing(drawing, solver, PlanConfig(home=home, seed=seed, time_limit=time_limit))
    if cpu is not None:
        cpu.append(time.process_time() - c0)
    return plan.cost, plan.seconds


def bound_of(drawing, home, upper, time_limit=120.0) -> float:
    problem = drawing_problem([s[0] for s in drawing.strokes], [s[-1] for s in drawing.strokes], home, pixel_cost())
    return held_karp_bound(problem, upper=upper, time_limit=time_limit)


def pct(a: float, b: float) -> float:
    return 100.0 * (a / b - 1.0)


def warm_up() -> None:
    """Load the numba kernels (compiled once and cached) so that timings exclude it."""
    d = random_drawing(12, 99)
    for solver in Solver:
        plan_drawing(d, solver)


def bench_74(seeds, rkga_seeds) -> tuple[str, dict]:
    home = (0.0, 0.0)
    rows: dict[str, list[tuple[float, float, float, float, float]]] = {}
    notes = []
    for seed in seeds:
        d = random_drawing(74, seed)
        exact = plan_drawing(d, Solver.EXACT, PlanConfig(home=home, time_limit=120))
        greedy = plan_drawing(d, Solver.GREEDY, PlanConfig(home=home)).cost
        opt = exact.cost
        bound = bound_of(d, home, opt)
        notes.append(f"seed {seed}: optimum {opt:.1f} ({exact.seconds:.1f} s), Held–Karp bound "
                     f"{pct(opt, bound):.2f} % below it, greedy {pct(greedy, opt):.1f} % above it")
        rows.setdefault("exact (HiGHS MILP)", []).append((opt, 100 * (1 - opt / greedy), 0.0,
                                                          exact.seconds, np.nan))
        for solver in HEURISTICS:
            runs = rkga_seeds if solver in (Solver.RKGA_2OPT, Solver.RKGA_LK, Solver.LKH) else [0]
            for s in runs:
                cpu: list[float] = []
                cost, sec = timed_plan(d, solver, home, seed=s, cpu=cpu)
                name = "lkh (LKH-3 via elkai)" if solver is Solver.LKH else solver.value
                rows.setdefault(name, []).append((cost, 100 * (1 - cost / greedy), pct(cost, opt), sec, cpu[0]))
        for two_opt in (False, True):
            cost, sec = vpype_sort(d, home, two_opt)
            name = "vpype linesort --two-opt" if two_opt else "vpype linesort"
            rows.setdefault(name, []).append((cost, 100 * (1 - cost / greedy), pct(cost, opt), sec, np.nan))
    lines = ["| solver | mean cost | improvement over greedy (%) | gap to optimum (%), mean / max | "
             "wall seconds, mean / max | CPU seconds, mean / max |", "|---|---:|---:|---:|---:|---:|"]
    for name, vals in rows.items():
        v = np.array(vals)
        cpu = "" if np.isnan(v[:, 4]).all() else f"{v[:, 4].mean():.3f} / {v[:, 4].max():.3f}"
        lines.append(f"| {name} | {v[:, 0].mean():.1f} | {v[:, 1].mean():.2f} | {v[:, 2].mean():.3f} / "
                     f"{v[:, 2].max():.3f} | {v[:, 3].mean():.3f} / {v[:, 3].max():.3f} | {cpu} |")
    return "\n".join(lines) + "\n\n" + "\n".join(f"- {n}" for n in notes), rows


def bench_large(k: int, limit: float) -> tuple[str, tuple[str, float, float]]:
    home = (0.0, 0.0)
    d = random_drawing(k, 1000 + k, size=256.0 * np.sqrt(k / 74.0))
    results = []
    greedy = None
    for solver in HEURISTICS:
        tl = limit if solver in (Solver.RKGA_2OPT, Solver.RKGA_LK, Solver.LKH) else None
        cost, sec = timed_plan(d, solver, home, time_limit=tl)
        greedy = cost if solver is Solver.GREEDY else greedy
        name = solver.value + (f" (time limit {limit:g} s)" if tl else "")
        results.append((name, cost, sec))
    for two_opt in (False, True):
        cost, sec = vpype_sort(d, home, two_opt)
        results.append(("vpype linesort --two-opt" if two_opt else "vpype linesort", cost, sec))
    t0 = time.perf_counter()
    bound = bound_of(d, home, min(c for _, c, _ in results), time_limit=300.0)
    bound_s = time.perf_counter() - t0
    lines = [f"{k} strokes on a {d.width} px square; Held–Karp bound {bound:.1f} ({bound_s:.0f} s).\n",
             "| solver | cost | improvement over greedy (%) | gap to bound (%) | seconds |", "|---|---:|---:|---:|---:|"]
    for name, cost, sec in results:
        lines.append(f"| {name} | {cost:.1f} | {100 * (1 - cost / greedy):.2f} | {pct(cost, bound):.2f} | {sec:.2f} |")
    best_name, best_cost, best_sec = min(results, key=lambda r: r[1])
    return "\n".join(lines), (best_name, pct(best_cost, bound), best_sec)


def bench_gtsplib(max_nodes: int, extra_limit: float, names=None) -> tuple[str, tuple[float, float]]:
    best = {r["instance"]: float(r["best_known"]) for r in csv.DictReader(open(GTSPLIB / "best_known.csv"))}
    rows = []
    gaps, gaps_glk, secs = [], [], []
    for name in sorted(best, key=lambda n: int("".join(ch for ch in n[2:] if ch.isdigit()) or 0)):
        if names is not None and name not in names:
            continue
        inst = read_gtsp(GTSPLIB / f"{name}.gtsp")
        n = inst.cost.shape[0]
        big = n > max_nodes
        limit = extra_limit if big else None
        glk = solve_gtsp(inst, Solver.GREEDY_LK)
        rk = solve_gtsp(inst, Solver.RKGA_LK, time_limit=limit)
        if not big:
            gaps.append(pct(rk.cost, best[name]))
            secs.append(rk.seconds)
            gaps_glk.append(pct(glk.cost, best[name]))
        rows.append(f"| {name}{' (beyond target, ' + format(extra_limit, 'g') + ' s limit)' if big else ''} | {n} | "
                    f"{best[name]:.0f} | {glk.cost:.0f} ({pct(glk.cost, best[name]):.2f} %) | {rk.cost:.0f} | "
                    f"{pct(rk.cost, best[name]):.2f} | {rk.seconds:.2f} |")
    head = [f"Instances up to {max_nodes} nodes: rkga-lk mean gap {np.mean(gaps):.3f} %, max {np.max(gaps):.3f} %, "
            f"{sum(g <= 1e-9 for g in gaps)} of {len(gaps)} at the best-known value (greedy-lk mean "
            f"{np.mean(gaps_glk):.2f} %).\n",
            "| instance | nodes | best known | greedy-lk (gap) | rkga-lk | rkga-lk gap (%) | rkga-lk seconds |",
            "|---|---:|---:|---:|---:|---:|---:|"]
    return "\n".join(head + rows), (float(np.mean(gaps)), float(np.max(secs)))


def avatar_groups(n_groups: int, per_group: int = 2, size: int = 256) -> list[Drawing]:
    """Groups of avatars in a grid (the paper's G1-G5), strokes traced from their contours."""
    from robocodraw.contours import line_image
    from robocodraw.strokes import extract_strokes
    from robocodraw.style.avatars import render_avatar, sample_avatar

    cols = int(np.ceil(np.sqrt(per_group)))
    rows_n = int(np.ceil(per_group / cols))
    groups = []
    for g in range(n_groups):
        rng = np.random.default_rng(100 + g)
        canvas = np.full((rows_n * size, cols * size), 255, np.uint8)
        for i in range(per_group):
            r, c = divmod(i, cols)
            canvas[r * size:(r + 1) * size, c * size:(c + 1) * size] = render_avatar(sample_avatar(rng), size)
        groups.append(extract_strokes(line_image(canvas)))
    return groups


def bench_avatars(n_groups: int) -> str:
    groups = avatar_groups(n_groups)
    names = [f"G{i + 1}" for i in range(len(groups))]
    table: dict[str, list[float]] = {}
    secs: dict[str, list[float]] = {}
    proven = []
    for d in groups:
        home = (0.0, float(d.height))
        greedy = plan_drawing(d, Solver.GREEDY).cost
        for label, solver in (("Greedy w/ 2-opt", Solver.GREEDY_2OPT), ("Greedy w/ LK", Solver.GREEDY_LK),
                              ("RKGA w/ 2-opt", Solver.RKGA_2OPT), ("RKGA w/ 2-opt, LK", Solver.RKGA_LK),
                              ("LKH-3 (elkai)", Solver.LKH), ("Exact optimum (MILP)", Solver.EXACT)):
            plan = plan_drawing(d, solver, PlanConfig(home=home, time_limit=120 if solver is Solver.EXACT else None))
            table.setdefault(label, []).append(100 * (1 - plan.cost / greedy))
            secs.setdefault(label, []).append(plan.seconds)
            if solver is Solver.EXACT:
                proven.append(plan.seconds < 119)
        for two_opt in (False, True):
            cost, sec = vpype_sort(d, home, two_opt)
            label = "vpype linesort --two-opt" if two_opt else "vpype linesort"
            table.setdefault(label, []).append(100 * (1 - cost / greedy))
            secs.setdefault(label, []).append(sec)
    lines = [f"Strokes per group: {', '.join(f'{n} {len(d)}' for n, d in zip(names, groups))} (mean "
             f"{np.mean([len(d) for d in groups]):.0f}; the paper's groups average 74). "
             f"Exact optimum proven within 120 s on {sum(proven)} of {len(proven)} groups.\n",
             "| improvement over greedy (%) | " + " | ".join(names) + " | Avg. | mean seconds |",
             "|---|" + "---:|" * (len(names) + 2)]
    for label, vals in table.items():
        lines.append(f"| {label} | " + " | ".join(f"{v:.1f}" for v in vals) + f" | {np.mean(vals):.1f} | "
                     f"{np.mean(secs[label]):.3f} |")
    lines.append("| paper, RKGA w/ 2-opt, LK (their groups) | 19.1 | 22.9 | 20.4 | 12.4 | 11.9 | 17.3 | |"
                 if len(names) == 5 else "")
    return "\n".join(lines)


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few instances, short limits (smoke run)")
    args = parser.parse_args()
    started = time.perf_counter()
    header = machine()
    warm_up()
    quick = args.quick
    parts = [f"Machine: {header}; git {git_revision()}. Command: `.venv/bin/python benchmarks/planning.py`"
             f"{' --quick' if quick else ''}. Costs in pixels (travel + 30 per lift, no lift up to 3 px). "
             "Timings on a shared 2-core machine (other jobs running): pessimistic."]
    print("74 strokes ...", flush=True)
    table74, rows74 = bench_74(range(2) if quick else range(5), [0] if quick else [0, 1, 2])
    parts += ["### 74 random strokes (5 instances; randomised solvers with seeds 0, 1, 2)", table74]
    rk = np.array(rows74["rkga-lk"])
    lk = np.array(rows74["lkh (LKH-3 via elkai)"])
    default = lk if DEFAULT_SOLVER is Solver.LKH else np.array(rows74[DEFAULT_SOLVER.value])
    targets = [f"74 strokes, rkga-lk within 0.1 % of the optimum in <= 0.5 s: max gap {rk[:, 2].max():.3f} %, "
               f"wall {rk[:, 3].max():.2f} s max ({rk[:, 3].mean():.2f} mean), CPU {rk[:, 4].max():.2f} s max "
               f"({rk[:, 4].mean():.2f} mean) -> {_met(rk[:, 2].max() <= 0.1 and rk[:, 3].max() <= 0.5)}",
               f"74 strokes, default solver ({DEFAULT_SOLVER.value}) at least as good as lkh in no more time: "
               f"cost {default[:, 0].mean():.1f} vs {lk[:, 0].mean():.1f}, {default[:, 3].mean():.2f} s vs "
               f"{lk[:, 3].mean():.2f} s -> quality {_met(default[:, 0].mean() <= lk[:, 0].mean() + 1e-6)}, "
               f"time {_met(default[:, 3].mean() <= lk[:, 3].mean())}"]
    for k, limit, goal in ((500, 5.0, 1.0), (2000, 30.0, 2.0)) if not quick else ((500, 2.0, 1.0),):
        print(f"{k} strokes ...", flush=True)
        text, (name, gap, sec) = bench_large(k, limit)
        parts += [f"### {k} random strokes", text]
        targets.append(f"{k} strokes, best solver within {goal:g} % of the Held–Karp bound in <= {limit:g} s: "
                       f"{name} {gap:.2f} % in {sec:.1f} s -> {_met(gap <= goal and sec <= limit)}")
    if GTSPLIB.exists():
        print("GTSPLIB ...", flush=True)
        names = ["11eil51", "14st70", "16eil76"] if quick else None
        text, (mean_gap, max_sec) = bench_gtsplib(318, 20.0, names)
        parts += ["### GTSPLIB (rkga-lk, seed 0)", text]
        targets.append(f"GTSPLIB up to 318 nodes, rkga-lk mean gap <= 1 %, each <= 20 s: {mean_gap:.3f} %, "
                       f"slowest {max_sec:.1f} s -> {_met(mean_gap <= 1.0 and max_sec <= 20.0)}")
    print("avatar groups ...", flush=True)
    parts += ["### Avatar groups (the paper's Table 2 layout)", bench_avatars(2 if quick else 5)]
    parts.insert(1, "### Targets\n\n" + "\n".join(f"- {t}" for t in targets))
    parts.append(f"\nBenchmark wall time {time.perf_counter() - started:.0f} s.")
    body = "## Planning (drawing-path optimisation)\n\n" + "\n\n".join(parts)
    path = write_section("planning", body)
    print(body)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
