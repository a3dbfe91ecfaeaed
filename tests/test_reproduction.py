"""``robocodraw bench paper``: grouping, tiling, and the quick report's tables on the held-out photos."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import run_cli

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.evaluation.reproduction import PaperConfig, choose_groups, table1, tile
from robocodraw.evaluation.reproduction.experiments import _torch_threads
from robocodraw.style.inference import default_model_dir

MUST_NOT_LOSE = ("greedy-2opt", "greedy-lk", "rkga-2opt", "rkga-lk", "auto")


@pytest.fixture(scope="module")
def model_dir():
    folder = default_model_dir()
    if not (folder / "model.json").exists():
        pytest.skip("no shipped AvatarGAN model yet")
    return folder


def test_groups_are_near_the_target_and_disjoint_while_items_last():
    counts = [25, 30, 20, 18, 22, 40, 12, 28, 35, 15]
    groups = choose_groups(counts, 3, 74)
    assert len(groups) == 3
    flat = [i for g in groups for i in g]
    assert len(flat) == len(set(flat)), "no avatar twice while unused ones last"
    assert all(abs(sum(counts[i] for i in g) - 74) <= 5 for g in groups)
    # too few items: groups reuse items but never repeat a group
    few = choose_groups([30, 40], 3, 74)
    assert len({tuple(g) for g in few}) == 3 and few[0] == [0, 1]
    with pytest.raises(RobocodrawError):
        choose_groups([], 2, 74)


def test_tile_places_each_drawing_in_its_own_cell():
    square = np.array([[10.0, 10.0], [200.0, 10.0], [200.0, 240.0]])
    tiled = tile([Drawing(256, 256, [square]) for _ in range(3)])
    assert (tiled.width, tiled.height) == (512, 512) and len(tiled) == 3
    cells = {(int(s[:, 0].min() // 256), int(s[:, 1].min() // 256)) for s in tiled.strokes}
    assert cells == {(0, 0), (1, 0), (0, 1)}
    assert all(s.max() < 512 for s in tiled.strokes)


def test_config_refuses_bad_numbers():
    with pytest.raises(RobocodrawError, match="trials"):
        PaperConfig(faces=".", trials=0)
    with pytest.raises(RobocodrawError, match="exact time limit"):
        PaperConfig(faces=".", exact_time_limit=0)


def test_table1_marks_a_missing_model_and_losses_are_fractions(model_dir):
    rng = np.random.default_rng(0)
    photos = rng.integers(0, 255, (2, 64, 64), dtype=np.uint8)
    with _torch_threads(1):
        t1 = table1({"CycleGAN": None, "AvatarGAN": model_dir}, photos, photos.copy())
    assert "CycleGAN" in t1.missing and [r.name for r in t1.rows] == ["AvatarGAN"]
    assert all(0 <= v <= 1 for v in t1.rows[0].losses.values())


def test_cli_errors_are_one_line(tmp_path):
    result = run_cli("bench", "paper", "--faces", tmp_path / "nowhere", "--out", tmp_path / "r.md", "--quick")
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    result = run_cli("bench", "paper", "--faces", tmp_path, "--model", tmp_path / "none", "--out", tmp_path / "r.md")
    assert result.returncode == 2 and "no AvatarGAN model" in result.stderr


def test_quick_report_tables(tmp_path, shared_dir, model_dir):
    out = tmp_path / "reproduction.md"
    result = run_cli("-q", "bench", "paper", "--quick", "--faces", shared_dir / "data/faces", "--cyclegan", model_dir,
                     "--out", out, timeout=240)
    assert result.returncode == 0, result.stderr
    rep = json.loads(out.with_suffix(".json").read_text())
    text = out.read_text()
    for needle in ("Table 1", "Table 2", "Timings", "cores"):
        assert needle in text, needle
    # the tables print what was measured (the JSON beside them), not only the paper's numbers
    import statistics

    for row in rep["table2"]["rows"]:
        assert f"**{np.mean(row['improvement']):.1f}**" in text, row["solver"]
    assert f"**{statistics.median(rep['timings']['cold_wall_s']):.2f}**" in text

    t1 = rep["table1"]
    assert [r["name"] for r in t1["rows"]] == ["CycleGAN", "AvatarGAN"] and not t1["missing"]
    for row in t1["rows"]:
        assert set(row["losses"]) == {"face", "avatar", "real_facial_area", "avatar_facial_area"}
        assert all(0 < v < 1 for v in row["losses"].values())

    t2 = rep["table2"]
    assert len(t2["groups"]) == 2
    for g in t2["groups"]:
        assert g["strokes"] > 0 and g["people"]
        assert g["lower_bound"] <= g["best_cost"] + 1e-6 <= g["greedy_cost"] + 2e-6
    rows = {r["solver"]: r for r in t2["rows"]}
    assert set(rows) >= {"greedy-2opt", "greedy-lk", "rkga-2opt", "rkga-lk", "auto"}
    for name, row in rows.items():
        assert len(row["improvement"]) == 2 and all(d > 0 for d in row["drawing_s"])
        assert all(g >= -1e-6 for g in row["gap"]), name
        if name in MUST_NOT_LOSE:
            assert all(v >= -1e-9 for v in row["improvement"]), name
    for ga, gb in ((rows["greedy-2opt"], rows["rkga-2opt"]), (rows["greedy-lk"], rows["rkga-lk"])):
        assert all(b >= a - 1e-9 for a, b in zip(ga["improvement"], gb["improvement"])), "the RKGA starts from its local search"
    assert rows["rkga-2opt"]["trials"] == rows["greedy-2opt"]["trials"] == 1

    t = rep["timings"]
    assert set(t["stage_s"]) == {"align", "avatar", "contours", "strokes", "plan", "program"}
    assert all(v >= 0 for v in t["stage_s"].values())
    assert len(t["cold_wall_s"]) == 1 and t["cold_wall_s"][0] > t["cold_compute_s"][0] > 0
    assert t["drawing_s"][0] > 0 and t["strokes"][0] > 0
