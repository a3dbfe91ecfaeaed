"""Stroke extraction on line images drawn from known polylines, and on FDoG contours of avatars."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from line_fixtures import SHAPES, circle, draw

from robocodraw.errors import RobocodrawError
from robocodraw.strokes import (
    StrokeConfig,
    clean_lines,
    coverage,
    extract_strokes,
    merge_close_junctions,
    polyline_length,
    simplify,
    skeleton_graph,
    thin,
)


def _closed(stroke: np.ndarray) -> bool:
    return len(stroke) > 3 and bool(np.allclose(stroke[0], stroke[-1]))


@pytest.mark.parametrize("width", [2, 3])
@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_traced_strokes_cover_the_ink_and_stay_on_it(shape, width):
    lines = draw(SHAPES[shape], width)
    config = StrokeConfig()
    drawing = extract_strokes(lines, config)
    # smoothed strokes leave the pixel centres: an edge pixel of the ink is up to half the line
    # width plus half a pixel from the line's true centre
    cov = coverage(lines, drawing, tolerance=max(1.5, width / 2 + 0.5))
    assert cov.ink_covered >= 0.99, cov
    assert cov.strokes_on_ink >= 0.99, cov
    assert len(drawing) >= 1
    assert min(polyline_length(s) for s in drawing.strokes) >= config.min_length
    assert (drawing.width, drawing.height) == (lines.shape[1], lines.shape[0])


@pytest.mark.parametrize("width", [2, 3])
@pytest.mark.parametrize("shape", ["circle", "small_circle"])
def test_circle_is_one_closed_stroke(shape, width):
    drawing = extract_strokes(draw(SHAPES[shape], width))
    assert len(drawing) == 1
    assert _closed(drawing.strokes[0])


@pytest.mark.parametrize("width", [2, 3])
def test_junctions_give_few_strokes(width):
    assert len(extract_strokes(draw(SHAPES["X"], width))) <= 4
    assert len(extract_strokes(draw(SHAPES["T"], width))) <= 3


def test_x_continues_each_diagonal_straight_through_the_crossing():
    drawing = extract_strokes(draw(SHAPES["X"], 3))
    assert len(drawing) == 2
    for stroke in drawing.strokes:
        ends = stroke[[0, -1]]
        # Each stroke runs corner to opposite corner: its end points differ in x and y by ~190 px.
        assert np.all(np.abs(ends[1] - ends[0]) > 170)


def test_spiral_and_curve_are_single_ordered_strokes():
    for shape in ("spiral", "curve"):
        drawing = extract_strokes(draw(SHAPES[shape], 2))
        assert len(drawing) == 1
        # Ordered: the unsimplified chain advances by at most one diagonal pixel step.
        chain = extract_strokes(draw(SHAPES[shape], 2), StrokeConfig(simplify_tolerance=0)).strokes[0]
        steps = np.hypot(*np.diff(chain, axis=0).T)
        assert steps.max() <= np.sqrt(2) + 1e-9


def test_unsimplified_strokes_are_8_connected_pixel_chains():
    drawing = extract_strokes(draw(SHAPES["text"], 2), StrokeConfig(simplify_tolerance=0, smoothing=0))
    steps = np.vstack([np.abs(np.diff(stroke, axis=0)) for stroke in drawing.strokes]).max(axis=1)
    assert steps.max() <= StrokeConfig().junction_merge  # pixel neighbours, or into a merged junction's centre
    assert np.mean(steps <= 1.0) > 0.98


def test_simplification_reduces_points_within_tolerance():
    lines = draw(SHAPES["curve"], 2)
    dense = extract_strokes(lines, StrokeConfig(simplify_tolerance=0, smoothing=0))
    sparse = extract_strokes(lines, StrokeConfig(simplify_tolerance=1.0, smoothing=0))
    assert sparse.n_points < dense.n_points / 3
    straight = extract_strokes(draw(SHAPES["horizontal"], 3))
    assert straight.n_points <= 6 and np.abs(straight.strokes[0][:, 1] - 128).max() <= 1.0


def test_smoothing_keeps_ends_and_loops():
    from robocodraw.strokes.extract import smooth_polyline

    zigzag = np.column_stack([np.arange(40.0), np.tile([0.0, 1.0], 20)])
    out = smooth_polyline(zigzag, 1.5)
    assert np.allclose(out[[0, -1]], zigzag[[0, -1]])
    assert np.ptp(out[5:-5, 1]) < 0.3  # the staircase is flattened
    ring = circle(50, 50, 20, n=100)
    ring[-1] = ring[0]
    smoothed = smooth_polyline(ring, 2.0)
    assert np.allclose(smoothed[0], smoothed[-1])
    assert np.abs(np.hypot(smoothed[:, 0] - 50, smoothed[:, 1] - 50) - 20).max() < 0.2


def test_rdp_keeps_closed_polylines_closed():
    ring = circle(50, 50, 20, n=200)
    ring[-1] = ring[0]
    out = simplify(ring, 0.5)
    assert np.allclose(out[0], out[-1]) and 8 <= len(out) < 60
    assert np.allclose(simplify(np.array([[0.0, 0.0], [5, 0.1], [10, 0]]), 0.5), [[0, 0], [10, 0]])


def test_specks_are_dropped_and_short_fragments_removed():
    lines = draw(SHAPES["horizontal"], 2)
    rng = np.random.default_rng(1)
    for y, x in rng.integers(10, 100, size=(30, 2)):
        lines[y, x] = True  # isolated single pixels away from the line at y=128
    config = StrokeConfig(min_length=8)
    drawing = extract_strokes(lines, config)
    assert len(drawing) == 1
    lines[200:202, 100:104] = True  # a 4-px dash: shorter than min_length after thinning
    assert len(extract_strokes(lines, config)) == 1


def test_solid_blob_becomes_its_outline():
    yy, xx = np.mgrid[0:128, 0:128]
    blob = (xx - 64) ** 2 + (yy - 64) ** 2 <= 10**2
    drawing = extract_strokes(blob)
    assert len(drawing) == 1
    stroke = drawing.strokes[0]
    assert _closed(stroke)
    radius = np.hypot(stroke[:, 0] - 64, stroke[:, 1] - 64)
    assert radius.min() > 7.5 and radius.max() < 10.5


def test_short_spur_is_pruned_and_line_end_kept():
    lines = draw([np.array([[20.0, 100.0], [200.0, 100.0]])], 3)
    lines[96:99, 110] = True  # a 3-px bump sticking out of the line's top edge
    drawing = extract_strokes(lines, StrokeConfig(spur_length=4))
    assert len(drawing) == 1
    xs = drawing.strokes[0][:, 0]
    assert xs.min() <= 20.5 and xs.max() >= 199.5  # re-extended to the real line ends


def test_touching_ends_are_joined():
    a = np.array([[20.0, 60.0], [100.0, 60.0]])
    b = np.array([[102.0, 60.0], [200.0, 60.0]])  # a one-pixel gap between the two lines
    lines = draw([a], 1.6) | draw([b], 1.6)
    assert len(extract_strokes(lines, StrokeConfig(join_distance=1.0, bridge_distance=0))) == 2
    joined = extract_strokes(lines, StrokeConfig(join_distance=2.5))
    assert len(joined) == 1


def test_t_junction_keeps_the_straight_bar_in_one_stroke():
    drawing = extract_strokes(draw(SHAPES["T"], 3))
    lengths = sorted(polyline_length(s) for s in drawing.strokes)
    assert len(drawing) == 2
    assert lengths[-1] > 185  # the bar, 190 px
    assert 150 < lengths[0] < 165  # the stem, 160 px


def test_skeleton_graph_splits_at_junction_clusters():
    graph = merge_close_junctions(skeleton_graph(thin(clean_lines(draw(SHAPES["X"], 3)))), 3)
    assert len(graph.centres) == 1
    assert len(graph.branches) == 4
    assert all(b.ends.count(0) == 1 for b in graph.branches)  # each arm: one free end, one at the junction
    assert np.hypot(*(graph.centres[0] - 125)) < 1.0


def test_empty_image_gives_no_strokes():
    assert len(extract_strokes(np.zeros((64, 64), bool))) == 0


def test_bad_line_images_and_configs_are_refused():
    with pytest.raises(RobocodrawError):
        extract_strokes(np.zeros((4, 4, 3), bool))
    with pytest.raises(RobocodrawError):
        StrokeConfig(min_length=-1)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_avatar_fdog_strokes(seed):
    from avatar_fixtures import render_avatar

    from robocodraw.pipeline.sketch import sketch_image

    gray = render_avatar(seed)
    lines, drawing = sketch_image(gray)
    cov = coverage(lines, drawing, tolerance=2.0)  # smoothed strokes leave the pixel centres
    # Strokes continue through junctions, so a bald or short-haired avatar gives ~16 strokes.
    assert 10 <= len(drawing) <= 400, len(drawing)
    assert cov.ink_covered >= 0.98, cov
    assert cov.strokes_on_ink >= 0.98, cov


def test_short_fragments_are_merged_into_a_neighbour_or_dropped():
    from robocodraw.strokes.extract import merge_fragments

    long = np.column_stack([np.arange(0.0, 50.0), np.zeros(50)])
    tail = np.array([[50.0, 1.0], [54.0, 4.0]])  # starts where `long` ends: appended to it
    spur = np.array([[20.0, 1.0], [20.0, 7.0]])  # off the side of `long`, free at its top: dropped
    bridge = np.array([[30.0, 20.0], [36.0, 20.0]])  # on its own: kept
    loop = np.array([[80.0, 80.0], [82.0, 80.0], [82.0, 82.0], [80.0, 80.0]])  # a closed dot: kept
    out = merge_fragments([long, tail, spur, bridge, loop], 10.0, 3.0)
    assert len(out) == 3
    assert np.allclose(out[0][-1], [54.0, 4.0]) and len(out[0]) == 52
    assert any(np.array_equal(s, bridge) for s in out) and any(np.array_equal(s, loop) for s in out)
    assert merge_fragments([long, spur], 0.0, 3.0)[1] is spur


def test_a_dashed_line_is_bridged_into_one_stroke_but_a_corner_gap_is_not():
    dashes = [np.array([[x, 80.0 + 0.1 * x], [x + 14.0, 80.0 + 0.1 * (x + 14)]]) for x in range(20, 200, 19)]  # 5 px gaps
    lines = np.zeros((256, 256), bool)
    for dash in dashes:
        lines |= draw([dash], 2)
    assert len(extract_strokes(lines, StrokeConfig(bridge_distance=0, fragment_length=0))) == len(dashes)
    assert len(extract_strokes(lines)) == 1
    # two lines ending 5 px apart at a right angle are not one line
    corner = draw([np.array([[20.0, 20.0], [100.0, 20.0]])], 2) | draw([np.array([[104.0, 24.0], [104.0, 120.0]])], 2)
    assert len(extract_strokes(corner)) == 2


def test_short_strokes_are_kept_only_as_clear_details_inside_the_detail_area():
    from robocodraw.strokes import ShortStrokeConfig, prune_short_strokes

    gray = np.full((100, 100), 200, np.uint8)
    gray[48:52, 45:52] = 20  # a dark nostril-like mark inside the detail area
    config = ShortStrokeConfig(min_length=10, detail_area=(0.3, 0.3, 0.7, 0.7), min_contrast=20)
    long_outside = np.array([[2.0, 5.0], [30.0, 5.0]])
    short_outside = np.array([[5.0, 90.0], [11.0, 90.0]])  # texture stub outside
    short_detail = np.array([[45.0, 50.0], [51.0, 50.0]])  # on the dark mark, clear contrast
    short_faint = np.array([[55.0, 35.0], [61.0, 35.0]])  # inside, but on flat skin
    keep = prune_short_strokes([long_outside, short_outside, short_detail, short_faint], gray, config)
    assert keep == [True, False, True, False]
    assert prune_short_strokes([short_outside], gray, ShortStrokeConfig(min_length=0)) == [True]
    with pytest.raises(RobocodrawError):
        ShortStrokeConfig(min_contrast=float("nan"))


def test_avatar_sketch_has_no_short_stroke_outside_the_facial_area():
    from robocodraw.face.align import FACE_AREA
    from robocodraw.pipeline.sketch import sketch_avatar, sketch_image
    from robocodraw.strokes import polyline_length

    rng = np.random.default_rng(3)
    gray = np.full((256, 256), 235, np.uint8)
    yy, xx = np.mgrid[:256, :256]
    gray[((xx - 128) / 50.0) ** 2 + ((yy - 115) / 62.0) ** 2 <= 1] = 170  # a face
    gray[200:, :] = np.clip(150 + rng.normal(0, 25, (56, 256)), 0, 255).astype(np.uint8)  # textured clothes
    x0, y0, x1, y1 = (v * 256 for v in FACE_AREA)
    _, plain = sketch_image(gray)
    _, avatar = sketch_avatar(gray)

    def short_outside(drawing):
        return [s for s in drawing.strokes if polyline_length(s) < 10
                and not ((s[:, 0] >= x0) & (s[:, 0] <= x1) & (s[:, 1] >= y0) & (s[:, 1] <= y1)).any()]

    assert len(short_outside(plain)) > 0, "the texture must give stubs without pruning"
    assert short_outside(avatar) == []
    assert len(avatar) < len(plain)


def test_the_python_chain_walk_orders_skeletons_as_scipy_does(monkeypatch):
    from robocodraw.strokes import graph

    rng = np.random.default_rng(5)
    image = np.zeros((90, 120), np.uint8)
    for _ in range(25):  # lines, curves and loops that cross
        p = rng.integers(5, 85, 2)
        q = rng.integers(5, 85, 2)
        cv2.line(image, (int(p[1]), int(p[0])), (int(q[1]), int(q[0])), 1, 1)
        cv2.circle(image, (int(rng.integers(10, 110)), int(rng.integers(10, 80))), int(rng.integers(3, 12)), 1, 1)
    skeleton = thin(image.astype(bool))
    walked = graph.skeleton_graph(skeleton)
    monkeypatch.setattr(graph, "WALK_PIXELS", 0)
    with_scipy = graph.skeleton_graph(skeleton)
    assert len(walked.branches) == len(with_scipy.branches) > 20
    for a, b in zip(walked.branches, with_scipy.branches):
        assert np.array_equal(a.points, b.points) and a.ends == b.ends and a.closed == b.closed


def test_close_pairs_brute_force_and_k_d_tree_agree(monkeypatch):
    from robocodraw.strokes import geometry

    points = np.random.default_rng(2).uniform(0, 100, (400, 2))
    brute = geometry.close_pairs(points, 6.0)
    monkeypatch.setattr(geometry, "BRUTE_FORCE_PAIRS", 0)
    assert len(brute) > 100 and np.array_equal(brute, geometry.close_pairs(points, 6.0))
