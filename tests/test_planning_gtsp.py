"""General GTSP: GTSPLIB parsing (coordinates and explicit matrices), solving, and the commands."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from conftest import run_cli

from robocodraw.errors import RobocodrawError
from robocodraw.planning import Solver, parse_gtsp, read_gtsp, solve_gtsp

SMALL = """NAME: tiny
TYPE: GTSP
DIMENSION: 6
GTSP_SETS : 3
EDGE_WEIGHT_TYPE:EXPLICIT
EDGE_WEIGHT_FORMAT :  UPPER_DIAG_ROW
EDGE_WEIGHT_SECTION
0 1 9 9 9 2
0 1 9 9 9
0 1 9 9
0 1 9
0 1
0
GTSP_SET_SECTION:
1 1 4 -1
2 2 5 -1
3 3
6 -1
EOF
"""


def test_explicit_upper_diag_row_with_odd_headers():
    inst = parse_gtsp(SMALL)
    assert inst.name == "tiny" and inst.cost.shape == (6, 6)
    assert inst.cost[0, 5] == 2 and inst.cost[5, 0] == 2 and inst.cost[2, 3] == 1
    assert [c.tolist() for c in inst.clusters] == [[0, 3], [1, 4], [2, 5]]
    result = solve_gtsp(inst, Solver.RKGA_LK)
    # enumerating the 8 choices: the best cycles (1 2 3, 4 2 3, 4 5 6, 4 5 3) cost 11
    assert result.cost == 11
    assert [sum(node in c for node in result.tour) for c in ({1, 4}, {2, 5}, {3, 6})] == [1, 1, 1]


def test_euc2d_uses_tsplib_rounding():
    text = """NAME : r
TYPE : GTSP
DIMENSION : 4
GTSP_SETS: 2
EDGE_WEIGHT_TYPE : EUC_2D
NODE_COORD_SECTION
1 0 0
2 1.4 0
3 0 2.6
4 10 10
GTSP_SET_SECTION
1 1 4 -1
2 2 3 -1
EOF
"""
    inst = parse_gtsp(text)
    assert inst.cost[0, 1] == 1 and inst.cost[0, 2] == 3
    result = solve_gtsp(inst, Solver.GREEDY_LK)
    assert result.cost == 2 and sorted(result.tour) == [1, 2]


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "DIMENSION"),
        ("NAME: x\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 1 1\n", "NODE_COORD"),
        ("DIMENSION: 2\nEDGE_WEIGHT_TYPE: GEO\n", "not supported"),
        ("DIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1 1\n",
         "needs 4"),
        ("DIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1 1 0\n",
         "GTSP_SET_SECTION"),
        ("DIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1 1 0\n"
         "GTSP_SET_SECTION\n1 1 2\n", "does not end"),
        ("DIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1 1 0\n"
         "GTSP_SET_SECTION\n1 1 2 -1\n2 2 -1\n", "two sets"),
        ("DIMENSION: 2\nEDGE_WEIGHT_TYPE: EXPLICIT\nEDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 x 1 0\n",
         "non-number"),
        ("DIMENSION: abc\n", "integer"),
    ],
)
def test_malformed_gtsp_gives_one_line_errors(text, message):
    with pytest.raises(RobocodrawError, match=message) as err:
        parse_gtsp(text)
    assert "\n" not in str(err.value)


def test_gtsplib_small_instances_reach_best_known(shared_dir):
    folder = shared_dir / "benchmarks" / "gtsplib"
    best = {r["instance"]: float(r["best_known"]) for r in csv.DictReader(open(folder / "best_known.csv"))}
    for name in ("11eil51", "14st70"):
        inst = read_gtsp(folder / f"{name}.gtsp")
        assert len(inst.clusters) == int(name[:2]) and inst.cost.shape[0] == int(name[-2:])
        result = solve_gtsp(inst, Solver.RKGA_LK)
        assert result.cost <= best[name] * 1.01
        assert result.cost >= best[name]  # best-known values are optima here
        clusters = [set((c + 1).tolist()) for c in inst.clusters]
        assert all(sum(node in c for node in result.tour) == 1 for c in clusters)
        nodes = np.asarray(result.tour) - 1
        assert inst.cost[nodes, np.roll(nodes, -1)].sum() == result.cost


def test_explicit_gtsplib_file_parses(shared_dir):
    inst = read_gtsp(shared_dir / "benchmarks" / "gtsplib" / "107si535.gtsp")
    assert inst.cost.shape == (535, 535) and len(inst.clusters) == 107
    assert np.array_equal(inst.cost, inst.cost.T)


def test_gtsp_command_prints_one_json_line(tmp_path):
    path = tmp_path / "tiny.gtsp"
    path.write_text(SMALL)
    proc = run_cli("gtsp", path, "--solver", "greedy-lk")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1
    data = json.loads(lines[0])
    assert set(data) == {"instance", "cost", "seconds", "tour"} and data["cost"] == 11
    bad = tmp_path / "bad.gtsp"
    bad.write_text("DIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\n")
    proc = run_cli("gtsp", bad)
    assert proc.returncode == 2 and proc.stderr.startswith("error:") and proc.stderr.count("\n") == 1
    proc = run_cli("gtsp", path, "--solver", "lkh")
    assert proc.returncode == 2


def test_lkh_and_exact_refuse_general_clusters():
    with pytest.raises(RobocodrawError, match="drawings only"):
        solve_gtsp(parse_gtsp(SMALL), Solver.LKH)
