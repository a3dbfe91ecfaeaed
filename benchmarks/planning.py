"""Drawing-path optimisation benchmark: writes section "planning" of docs/benchmarks.md.

Instances (one run, every solver on the same instances)
- 5 sets of 74 random strokes (seeds 0-4: polylines of 2-20 points, 6 px random-walk steps,
  clipped to 256x256, home (0, 0)), against the exact optimum (MILP) and the Held-Karp bound;
  plus the cold ``plan`` process (subprocess runs);
- 500, 2000, 10^4 and 10^5 random strokes at the same stroke density (canvas 256 * sqrt(K / 74) px
  square), against the Held-Karp bound where it is computable (500, 2000);
- real drawings: avatar groups (two py-avataaars avatars side by side), the sample photo sketched
  at 3000 px and with hatch shading at 1024 px;
- all 29 GTSPLIB instances (../shared/benchmarks/gtsplib) against their best-known costs;
- growth of the sparse engine: construction + first local optimum time and peak memory in a
  fresh process per size (fit of the exponent).

Peers in the same run: vpype ``linesort --two-opt`` (a zero-length stroke at home first; in a
subprocess with a time limit) and LKH-3 via elkai (our optional ``lkh``) where it fits.

Run: ``.venv/bin/python benchmarks/planning.py`` (``--quick`` for a short smoke run).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, write_section  # noqa: E402

from robocodraw.drawing import Drawing  # noqa: E402
from robocodraw.planning import PlanConfig, Solver, drawing_problem, pixel_cost, plan_drawing  # noqa: E402
from robocodraw.planning.exact import held_karp_bound  # noqa: E402
from robocodraw.planning.gtsp import solve_gtsp  # noqa: E402
from robocodraw.planning.gtsplib import read_gtsp  # noqa: E402

SHARED = Path(__file__).resolve().parent.parent.parent / "shared"
GTSPLIB = SHARED / "benchmarks" / "gtsplib"
SCRIPT = Path(__file__).resolve()
VPYPE_LIMIT = 300.0


def has_elkai() -> bool:
    try:
        import elkai  # noqa: F401
    except ImportError:
        return False
    return True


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


def timed_plan(drawing, solver, home, seed=0, time_limit=None):
    """Cost and wall seconds of one plan (seconds as measured by plan_drawing)."""
    plan = plan_drawing(drawing, solver, PlanConfig(home=home, seed=seed, time_limit=time_limit))
    return plan.cost, plan.seconds


def bound_of(drawing, home, upper, time_limit=120.0) -> float:
    problem = drawing_problem([s[0] for s in drawing.strokes], [s[-1] for s in drawing.strokes], home, pixel_cost())
    return held_karp_bound(problem, upper=upper, time_limit=time_limit)


def pct(a: float, b: float) -> float:
    return 100.0 * (a / b - 1.0)


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def _status_kb(field: str) -> int:
    """A ``/proc/self/status`` memory field, kB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    return 0


def child(args: list[str]) -> None:
    """``--child KIND K``: one measurement in this fresh process, printed as JSON."""
    kind, k = args[0], int(args[1])
    d = random_drawing(k, 1000 + k, size=256.0 * np.sqrt(k / 74.0))
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    out: dict = {}
    if kind == "vpype":
        cost, sec = vpype_sort(d, (0.0, 0.0), True)
        out = {"cost": cost, "seconds": sec, "extra_rss_mb": (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
                                                              - base) / 1024}
    else:
        from robocodraw.planning.sparse import RadialCost, solve_sparse

        pts = np.vstack([(0.0, 0.0)] + [np.vstack([s[0], s[-1]]) for s in d.strokes])
        solve_sparse(pts[:7], RadialCost(30.0, 3.0), time_limit=0.01)  # kernels loaded
        Path("/proc/self/clear_refs").write_text("5")  # peak RSS (VmHWM) reset to the current RSS
        base = _status_kb("VmRSS")
        t0 = time.perf_counter()
        _, info = solve_sparse(pts, RadialCost(30.0, 3.0), time_limit=1e-6)
        out = {"seconds": time.perf_counter() - t0, "local_optimum_s": info["seconds_to_local_optimum"],
               "extra_rss_mb": (_status_kb("VmHWM") - base) / 1024}
    print(json.dumps(out))


def in_child(kind: str, k: int, timeout: float) -> dict | None:
    env = dict(os.environ, OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    try:
        proc = subprocess.run([sys.executable, str(SCRIPT), "--child", kind, str(k)], capture_output=True, text=True,
                              timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return None
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr[-2000:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def cold_plan(strokes_file: Path, solver: str, runs: int) -> list[float]:
    """Wall seconds of whole ``robocodraw plan`` processes."""
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "robocodraw", "-q", "plan", str(strokes_file), "--solver", solver,
                        "--home", "0,0", "--out", str(strokes_file.parent / f"out-{solver}")], check=True)
        out.append(time.perf_counter() - t0)
    return out


def bench_74(seeds, tmp: Path) -> tuple[str, list[str]]:
    home = (0.0, 0.0)
    solvers = [Solver.AUTO, Solver.RKGA_LK, Solver.GREEDY_LK, Solver.GREEDY] + ([Solver.LKH] if has_elkai() else [])
    rows: dict[str, list[tuple[float, float, float]]] = {}
    notes = []
    for seed in seeds:
        d = random_drawing(74, seed)
        exact = plan_drawing(d, Solver.EXACT, PlanConfig(home=home, time_limit=120))
        opt = exact.cost
        bound = bound_of(d, home, opt)
        notes.append(f"seed {seed}: optimum {opt:.1f} ({exact.seconds:.1f} s), Held–Karp bound "
                     f"{pct(opt, bound):.2f} % below it")
        for solver in solvers:
            cost, sec = timed_plan(d, solver, home)
            rows.setdefault(solver.value, []).append((cost, pct(cost, opt), sec))
        cost, sec = vpype_sort(d, home, True)
        rows.setdefault("vpype linesort --two-opt", []).append((cost, pct(cost, opt), sec))
    lines = ["| solver | mean cost | gap to optimum (%), mean / max | seconds, mean / max |", "|---|---:|---:|---:|"]
    for name, vals in rows.items():
        v = np.array(vals)
        label = "auto (sparse engine, default)" if name == "auto" else "lkh (LKH-3 via elkai, optional)" \
            if name == "lkh" else name
        lines.append(f"| {label} | {v[:, 0].mean():.1f} | {v[:, 1].mean():.3f} / {v[:, 1].max():.3f} | "
                     f"{v[:, 2].mean():.3f} / {v[:, 2].max():.3f} |")
    d = random_drawing(74, 0)
    d.save(tmp / "s74.json")
    cold = {"auto": cold_plan(tmp / "s74.json", "auto", 5)}
    if has_elkai():
        cold["lkh"] = cold_plan(tmp / "s74.json", "lkh", 5)
    lines.append("\nCold `robocodraw -q plan` process at 74 strokes (seed 0, 5 runs): " + "; ".join(
        f"{k} median {np.median(v):.2f} s, min {min(v):.2f} s" for k, v in cold.items()) + ".")
    a = np.array(rows["auto"])
    vp = np.array(rows["vpype linesort --two-opt"])
    targets = [f"74 strokes: default within 0.1 % of the optimum in <= 0.3 s of solver time: max gap "
               f"{a[:, 1].max():.3f} %, max {a[:, 2].max():.2f} s -> {_met(a[:, 1].max() <= 0.1 and a[:, 2].max() <= 0.3)}",
               f"74 strokes: cold `plan` process <= 0.5 s: median {np.median(cold['auto']):.2f} s "
               f"(min {min(cold['auto']):.2f} s) -> {_met(np.median(cold['auto']) <= 0.5)}",
               f"74 strokes: at least 5 % below vpype --two-opt: ratio {a[:, 0].mean() / vp[:, 0].mean():.3f} -> "
               f"{_met(a[:, 0].mean() <= 0.95 * vp[:, 0].mean())}"]
    return "\n".join(lines) + "\n\n" + "\n".join(f"- {n}" for n in notes), targets


#: (strokes, the issue's seconds, gap-to-bound target in % or None)
SIZES = ((500, 3.0, 1.0), (2000, 15.0, 1.5), (10_000, 10.0, None), (100_000, 60.0, None))


def bench_size(k: int, goal_s: float, goal_gap: float | None) -> tuple[str, list[str]]:
    home = (0.0, 0.0)
    d = random_drawing(k, 1000 + k, size=256.0 * np.sqrt(k / 74.0))
    results = []
    t0 = time.perf_counter()
    plan = plan_drawing(d, Solver.AUTO, PlanConfig(home=home))
    wall = time.perf_counter() - t0
    results.append(("auto (sparse engine, default limit)", plan.cost, wall))
    if k <= 2000:
        results.append(("greedy", *timed_plan(d, Solver.GREEDY, home)))
        results.append((f"rkga-lk (time limit {goal_s:g} s)", *timed_plan(d, Solver.RKGA_LK, home, time_limit=goal_s)))
        if has_elkai():
            plan_lkh = plan_drawing(d, Solver.LKH, PlanConfig(home=home, time_limit=goal_s))
            late = "" if plan_lkh.solver == "lkh" else f": no LKH tour in time, {plan_lkh.solver}'s"
            results.append((f"lkh (time limit {goal_s:g} s{late})", plan_lkh.cost, plan_lkh.seconds))
    vp = vpype_sort(d, home, True) if k <= 10_000 else None
    if vp is None:
        got = in_child("vpype", k, VPYPE_LIMIT)
        vp = (got["cost"], got["seconds"]) if got else None
    if vp is not None:
        results.append(("vpype linesort --two-opt", *vp))
    bound = None
    if k <= 2000:
        tb = time.perf_counter()
        bound = bound_of(d, home, min(c for _, c, _ in results), time_limit=300.0)
        bound_note = f"Held–Karp bound {bound:.1f} ({time.perf_counter() - tb:.0f} s)"
    else:
        bound_note = "no bound (the 1-tree bound needs the dense matrix)"
    lines = [f"{k} strokes on a {d.width} px square; {bound_note}"
             + ("" if vp else f"; vpype --two-opt did not finish in {VPYPE_LIMIT:.0f} s") + ".\n",
             "| solver | cost | vs vpype --two-opt | gap to bound (%) | seconds |", "|---|---:|---:|---:|---:|"]
    for name, cost, sec in results:
        ratio = f"{cost / vp[0]:.3f}" if vp else "–"
        gap = f"{pct(cost, bound):.2f}" if bound else "–"
        lines.append(f"| {name} | {cost:.1f} | {ratio} | {gap} | {sec:.2f} |")
    targets = []
    text = f"{k} strokes: default in <= {goal_s:g} s"
    ok = wall <= goal_s
    detail = f"{wall:.1f} s"
    if goal_gap is not None and bound:
        text += f" within {goal_gap:g} % of the bound"
        detail += f", {pct(plan.cost, bound):.2f} %"
        ok = ok and pct(plan.cost, bound) <= goal_gap
    targets.append(f"{text}: {detail} -> {_met(ok)}")
    if vp:
        targets.append(f"{k} strokes: at least 5 % below vpype --two-opt: ratio {plan.cost / vp[0]:.3f} -> "
                       f"{_met(plan.cost <= 0.95 * vp[0])}")
    else:
        targets.append(f"{k} strokes: vs vpype --two-opt: vpype did not finish in {VPYPE_LIMIT:.0f} s (ours "
                       f"{wall:.0f} s)")
    return "\n".join(lines), targets


def bench_gtsplib(names=None) -> tuple[str, list[str]]:
    best = {r["instance"]: float(r["best_known"]) for r in csv.DictReader(open(GTSPLIB / "best_known.csv"))}
    rows, gaps, secs = [], [], []
    for name in sorted(best, key=lambda n: int("".join(ch for ch in n[2:] if ch.isdigit()) or 0)):
        if names is not None and name not in names:
            continue
        inst = read_gtsp(GTSPLIB / f"{name}.gtsp")
        res = solve_gtsp(inst, Solver.AUTO)
        gaps.append(pct(res.cost, best[name]))
        secs.append(res.seconds)
        rows.append(f"| {name} | {inst.cost.shape[0]} | {best[name]:.0f} | {res.cost:.0f} | {gaps[-1]:.2f} | "
                    f"{res.seconds:.2f} |")
    head = [f"{len(gaps)} instances, auto (rkga-lk, default time limit): mean gap {np.mean(gaps):.3f} %, max "
            f"{np.max(gaps):.3f} %, {sum(g <= 1e-9 for g in gaps)} at the best-known value, slowest {max(secs):.1f} s "
            "(the RKGA's own stopping rule ends it).\n",
            "| instance | nodes | best known | auto | gap (%) | seconds |", "|---|---:|---:|---:|---:|---:|"]
    target = (f"GTSPLIB ({len(gaps)} instances): mean gap <= 0.1 %, none above 1 %: mean {np.mean(gaps):.3f} %, "
              f"max {np.max(gaps):.3f} % -> {_met(np.mean(gaps) <= 0.1 and np.max(gaps) <= 1.0)}")
    return "\n".join(head + rows), [target]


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


def real_drawings(quick: bool) -> list[tuple[str, Drawing]]:
    """Avatar groups, the sample photo sketched large, and hatched."""
    import cv2

    from robocodraw.images import load_gray
    from robocodraw.pipeline.sketch import sketch_image

    out = [(f"avatar group G{i + 1}", d) for i, d in enumerate(avatar_groups(2 if quick else 5))]
    photo = load_gray(Path(__file__).resolve().parent.parent / "src/robocodraw/data/examples/photo.jpg")
    for label, side, shading in (("photo sketch", 1000 if quick else 3000, False), ("hatched photo", 1024, True)):
        scale = side / max(photo.shape)
        img = cv2.resize(photo, (int(photo.shape[1] * scale), int(photo.shape[0] * scale)),
                         interpolation=cv2.INTER_CUBIC)
        out.append((f"{label}, {img.shape[1]}x{img.shape[0]} px", sketch_image(img, shading=shading)[1]))
    return out


def bench_real(quick: bool) -> str:
    lines = ["| drawing | strokes | greedy | auto (default) | seconds | vpype --two-opt | seconds | lkh | "
             "auto vs vpype |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for label, d in real_drawings(quick):
        home = (0.0, float(d.height))
        greedy = plan_drawing(d, Solver.GREEDY, PlanConfig(home=home)).cost
        auto, sec = timed_plan(d, Solver.AUTO, home)
        vp, vsec = vpype_sort(d, home, True)
        lk = f"{timed_plan(d, Solver.LKH, home)[0]:.0f}" if has_elkai() and len(d) <= 1000 else "–"
        lines.append(f"| {label} | {len(d)} | {greedy:.0f} | {auto:.0f} | {sec:.2f} | {vp:.0f} | {vsec:.2f} | {lk} | "
                     f"{auto / vp:.3f} |")
    return "\n".join(lines)


def bench_growth(sizes) -> tuple[str, list[str]]:
    rows = [(k, in_child("sparse", k, 900)) for k in sizes]
    ks = np.array([k for k, _ in rows], float)
    t = np.array([r["local_optimum_s"] for _, r in rows])
    mem = np.array([max(r["extra_rss_mb"], 1e-3) for _, r in rows])
    et = np.polyfit(np.log(ks), np.log(t), 1)[0]
    em = np.polyfit(np.log(ks[ks >= 10_000]), np.log(mem[ks >= 10_000]), 1)[0] if (ks >= 10_000).sum() >= 2 else np.nan
    lines = ["| strokes | construction + first local optimum (s) | extra peak memory (MB) |", "|---:|---:|---:|"]
    lines += [f"| {k} | {r['local_optimum_s']:.3f} | {r['extra_rss_mb']:.1f} |" for k, r in rows]
    lines.append(f"\nFitted exponents (log-log least squares): time K^{et:.2f}, memory K^{em:.2f} (sizes >= 10^4). "
                 "The iterated local search then runs until the time limit, by design.")
    target = (f"growth: time about K log K (exponent <= 1.25), memory about K (exponent <= 1.1): time {et:.2f}, "
              f"memory {em:.2f} -> {_met(et <= 1.25 and em <= 1.1)}")
    return "\n".join(lines), [target]


def main() -> None:
    if len(sys.argv) > 2 and sys.argv[1] == "--child":
        child(sys.argv[2:])
        return
    import tempfile

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few instances, small sizes (smoke run)")
    args = parser.parse_args()
    quick = args.quick
    started = time.perf_counter()
    header = machine()
    plan_drawing(random_drawing(12, 99), Solver.AUTO)  # kernels loaded before timing
    plan_drawing(random_drawing(12, 99), Solver.RKGA_LK)
    parts = [f"Machine: {header}; git {git_revision()}. Command: `.venv/bin/python benchmarks/planning.py`"
             f"{' --quick' if quick else ''}. Costs in pixels (travel + 30 per lift, no lift up to 3 px). Seconds are "
             "wall time in a warm process unless marked cold. Timings on a shared 2-core machine (other jobs "
             "running, `nice -n 19`): pessimistic. lkh (LKH-3 via elkai) is an optional extra whose licence allows "
             "non-commercial use only; it is shown as a peer."]
    targets: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        print("74 strokes ...", flush=True)
        text, t = bench_74(range(2) if quick else range(5), Path(tmp))
        parts += ["### 74 random strokes (5 instances, against the proved optimum)", text]
        targets += t
    for k, goal_s, goal_gap in SIZES[:2] if quick else SIZES:
        print(f"{k} strokes ...", flush=True)
        text, t = bench_size(k, goal_s, goal_gap)
        parts += [f"### {k} random strokes", text]
        targets += t
    print("real drawings ...", flush=True)
    parts += ["### Real drawings (home at the bottom-left corner)", bench_real(quick)]
    if GTSPLIB.exists():
        print("GTSPLIB ...", flush=True)
        text, t = bench_gtsplib(["11eil51", "14st70", "16eil76"] if quick else None)
        parts += ["### GTSPLIB", text]
        targets += t
    print("growth ...", flush=True)
    text, t = bench_growth((500, 2000, 10_000) if quick else (500, 2000, 10_000, 30_000, 100_000))
    parts += ["### Growth of the sparse engine (fresh process per size)", text]
    targets += t
    parts.insert(1, "### Targets (issue 13)\n\n" + "\n".join(f"- {t}" for t in targets))
    parts.append(f"\nBenchmark wall time {time.perf_counter() - started:.0f} s.")
    body = "## Planning (drawing-path optimisation)\n\n" + "\n\n".join(parts)
    path = write_section("planning", body)
    print(body)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
