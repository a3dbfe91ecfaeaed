"""Portrait-quality evaluation: feature curves, coverage, precision, cleanliness, style, the command."""

from __future__ import annotations

import json

import numpy as np
from conftest import run_cli

from robocodraw.drawing import Drawing
from robocodraw.evaluation import feature_curves as fc
from robocodraw.evaluation import portrait as pq
from robocodraw.evaluation import portrait_report


def _curves() -> dict[str, np.ndarray]:
    t = np.linspace(0, np.pi, 40)
    return {
        "jaw": np.column_stack([128 + 60 * np.cos(t), 120 + 60 * np.sin(t)]),
        "mouth": np.array([[108.0, 150.0], [148.0, 150.0]]),
    }


def test_a_drawing_that_traces_the_curves_covers_them_precisely():
    curves = _curves()
    scores = pq.feature_scores(curves, Drawing(256, 256, [c.copy() for c in curves.values()]))
    for score in scores.values():
        assert score.coverage == 1.0 and score.precision == 1.0 and score.f1 == 1.0 and score.strokes == 1


def test_missing_doubled_and_displaced_lines_count_against_a_feature():
    curves = _curves()
    jaw_half = curves["jaw"][:20]
    mouth = curves["mouth"]
    doubled = [jaw_half, mouth, mouth + [0.0, 8.0]]  # the mouth drawn twice, once 8 px off
    scores = pq.feature_scores(curves, Drawing(256, 256, doubled))
    assert 0.4 < scores["jaw"].coverage < 0.6 and scores["jaw"].precision == 1.0
    assert scores["mouth"].coverage == 1.0 and 0.4 < scores["mouth"].precision < 0.6
    empty = pq.feature_scores(curves, Drawing(256, 256, []))
    assert all(s.coverage == 0 and s.f1 == 0 for s in empty.values())


def test_cleanliness_tells_a_staircase_from_a_smooth_line():
    stairs = np.array([[x // 2 + (x % 2), x // 2] for x in range(60)], float)
    smooth = np.column_stack([np.linspace(0, 30, 60), np.linspace(0, 30, 60)])
    assert pq.cleanliness(Drawing(64, 64, [stairs])).wobble > 0.5
    assert pq.cleanliness(Drawing(64, 64, [smooth])).wobble < 0.01
    c = pq.cleanliness(Drawing(64, 64, [smooth, np.array([[1.0, 1.0], [4.0, 1.0]])]))
    assert c.strokes == 2 and c.short_share == 0.5 and abs(c.pen_down_px - (np.hypot(30, 30) + 3)) < 0.1


def test_template_curves_sit_on_the_face(shared_dir):
    path = shared_dir / "data/faces/london/neutral/001_03.jpg"  # with its hand-placed landmarks (.tem)
    curves = fc.tem_feature_curves(fc.read_tem(path.with_suffix(".tem")))
    assert set(curves) == set(fc.FEATURES)
    pupils = fc.read_tem(path.with_suffix(".tem"))[:2]
    eye_y = pupils[:, 1].mean()
    assert curves["eye_left"][:, 0].mean() < curves["eye_right"][:, 0].mean()
    assert curves["brow_left"][:, 1].mean() < eye_y < curves["nose"][:, 1].mean() < curves["mouth"][:, 1].mean()
    assert curves["jaw"][:, 1].min() > eye_y and curves["hair"][:, 1].max() < eye_y
    assert curves["jaw"][:, 1].max() > curves["mouth"][:, 1].max()


def test_avatar_style_of_flat_dark_shapes():
    image = np.full((64, 64), 255, np.uint8)
    image[:16] = 20
    style = pq.avatar_style(image)
    assert style.dark_share == 0.25 and style.gradient_p99 > 400


def test_targets_report_met_and_not_met():
    summary = {
        "coverage_mean": 0.96, "features": {"jaw": {"coverage": 0.5}}, "all_features_half_covered": 0.95,
        "f1_mean": 0.91, "cleanliness": {"strokes": 20, "short_share": 0.1, "wobble": 0.1, "pen_down_px": 2000.0},
        "style": {"dark_ratio": 2.0, "gradient_ratio": 0.9},
        "readability": {"drawing": {"located": 0.9, "score": 1.0, "identity": 0.3},
                        "sketch": {"located": 0.95, "score": 1.01, "identity": 0.2}},
    }
    t = portrait_report.targets(summary)
    assert t["coverage_mean"]["met"] and not t["jaw_coverage"]["met"] and not t["short_share"]["met"]
    assert not t["dark_ratio"]["met"] and t["gradient_ratio"]["met"] and t["strokes"]["met"]
    # against the photo's sketch: located below it (though above 85 %), the score within 0.02, identity above
    assert not t["located"]["met"] and t["detector_score"]["met"] and t["identity"]["met"]


def test_eval_portrait_command(tmp_path, shared_dir):
    import shutil

    faces = tmp_path / "faces" / "london" / "neutral"
    faces.mkdir(parents=True)
    for name in ("001_03", "002_03"):
        for suffix in (".jpg", ".tem"):
            shutil.copy(shared_dir / "data/faces/london/neutral" / (name + suffix), faces)
    out = tmp_path / "eval"
    result = run_cli("eval-portrait", "--faces", tmp_path / "faces", "--all-people", "--out", out, "--rows", "2")
    assert result.returncode == 0, result.stderr
    report = json.loads((out / "portrait.json").read_text())
    assert report["aggregate"]["faces"] == 2 and len(report["faces"]) == 2
    assert all(f["landmarks"] == "template" for f in report["faces"])
    assert 0.3 < report["aggregate"]["coverage_mean"] <= 1.0
    read = report["aggregate"]["readability"]
    assert set(read) == {"drawing", "paper", "sketch"} and read["drawing"]["located"] == 1.0
    assert read["drawing"]["strokes"] < read["sketch"]["strokes"]
    assert (out / "portrait.png").stat().st_size > 10_000
    key = json.loads((out / "sheets" / "sheet-drawing-key.json").read_text())  # the blind matching sheet and its key
    assert (out / "sheets" / "sheet-drawing.png").exists() and sorted(key["key"].values()) == ["A", "B"]
    answers = tmp_path / "answers.txt"
    answers.write_text("".join(f"{n} {letter}\n" for n, letter in key["key"].items()))
    scored = run_cli("score-sheet", out / "sheets" / "sheet-drawing-key.json", answers)
    assert scored.returncode == 0 and "2 of 2 matched" in scored.stdout + scored.stderr
    bad = run_cli("eval-portrait", "--faces", tmp_path / "nowhere", "--out", out)
    assert bad.returncode == 2 and bad.stderr.strip().startswith("error:") and len(bad.stderr.strip().splitlines()) == 1
