"""Contours: the Edge Tangent Flow, FDoG, XDoG and hatch shading on generated images."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from line_fixtures import SHAPES, draw
from scipy.spatial import cKDTree

from robocodraw.contours import (
    EdgeMethod,
    ETFConfig,
    FDoGConfig,
    HatchConfig,
    XDoGConfig,
    dark_regions,
    edge_tangent_flow,
    fdog,
    hatch_shading,
    line_image,
    xdog,
)
from robocodraw.errors import RobocodrawError


def _ink_image(polylines, width=2.0) -> np.ndarray:
    """Black lines on white, uint8."""
    return np.where(draw(polylines, width), 0, 255).astype(np.uint8)


def _near(a: np.ndarray, b: np.ndarray, tol: float) -> float:
    """Fraction of True pixels of ``a`` within ``tol`` px of a True pixel of ``b``."""
    pa = np.argwhere(a).astype(float)
    pb = np.argwhere(b).astype(float)
    if len(pa) == 0 or len(pb) == 0:
        return 0.0
    d, _ = cKDTree(pb).query(pa)
    return float(np.mean(d <= tol))


def test_etf_tangents_follow_edges():
    img = np.full((64, 64), 255, np.uint8)
    img[:, 32:] = 0  # vertical step edge at x = 31.5
    flow = edge_tangent_flow(img)
    near = slice(29, 35)
    assert np.all(np.abs(flow.ty[10:54, near][flow.magnitude[10:54, near] > 0.1]) > 0.99)
    length = np.hypot(flow.tx, flow.ty)
    assert np.allclose(length[flow.magnitude > 0.05], 1.0, atol=1e-4)
    assert np.all(length[:, :20] == 0)  # no gradient, no tangent


def test_etf_on_circle_is_perpendicular_to_the_radius_and_smoothed():
    yy, xx = np.mgrid[0:128, 0:128]
    img = np.where((xx - 64) ** 2 + (yy - 64) ** 2 < 40**2, 60, 220).astype(np.uint8)
    rng = np.random.default_rng(0)
    noisy = np.clip(img + rng.normal(0, 12, img.shape), 0, 255).astype(np.uint8)
    ring = np.abs(np.hypot(xx - 64, yy - 64) - 40) < 1.5
    radial = np.stack([(xx - 64), (yy - 64)], axis=-1) / np.maximum(np.hypot(xx - 64, yy - 64), 1)[..., None]

    def misalignment(flow):
        dot = np.abs(flow.tx * radial[..., 0] + flow.ty * radial[..., 1])
        return float(np.mean(dot[ring]))

    raw = misalignment(edge_tangent_flow(noisy, ETFConfig(passes=0)))
    refined = misalignment(edge_tangent_flow(noisy, ETFConfig(passes=3)))
    assert refined < 0.1
    assert refined < raw


def test_etf_sparse_and_dense_refinement_agree():
    from robocodraw.contours.etf import _refine_dense, _refine_sparse

    img = _ink_image(SHAPES["text"], width=2.5)
    flow = edge_tangent_flow(img, ETFConfig(passes=0))
    active = (flow.tx != 0) | (flow.ty != 0)
    assert 0.02 < active.mean() < 0.5
    config = ETFConfig()
    dense = _refine_dense(flow.tx, flow.ty, flow.magnitude, config)
    sparse = _refine_sparse(flow.tx, flow.ty, flow.magnitude, config, active)
    assert np.allclose(dense[0], sparse[0], atol=1e-6) and np.allclose(dense[1], sparse[1], atol=1e-6)


@pytest.mark.parametrize("shape", ["circle", "spiral", "X", "text"])
def test_fdog_finds_drawn_lines(shape):
    ink = draw(SHAPES[shape], 2)
    lines = fdog(_ink_image(SHAPES[shape]))
    assert lines.dtype == bool and lines.shape == ink.shape
    assert _near(ink, lines, 1.5) > 0.97  # the drawn lines are found
    assert _near(lines, ink, 1.5) > 0.97  # and nothing else


def test_fdog_ignores_flat_images_and_flat_dark_regions():
    assert not fdog(np.full((64, 64), 255, np.uint8)).any()
    assert not fdog(np.full((64, 64), 0, np.uint8)).any()
    img = np.full((128, 128), 255, np.uint8)
    img[30:100, 30:100] = 20  # a large dark square: only its border is a line
    lines = fdog(img)
    assert not lines[40:90, 40:90].any()
    assert lines[28:102, 28:102].sum() > 200


def test_fdog_accepts_uint8_and_unit_float_alike():
    img = _ink_image(SHAPES["curve"])
    assert np.array_equal(fdog(img), fdog(img.astype(np.float32) / 255.0))


def test_fdog_threshold_and_iterations_behave_monotonically():
    img = _ink_image(SHAPES["text"], width=1.5)
    strict = fdog(img, FDoGConfig(tau=0.3, iterations=1)).sum()
    loose = fdog(img, FDoGConfig(tau=0.9, iterations=1)).sum()
    assert strict < loose
    faint = np.clip(img.astype(int) + 150, 0, 255).astype(np.uint8)  # light grey lines
    once = fdog(faint, FDoGConfig(iterations=1)).sum()
    thrice = fdog(faint, FDoGConfig(iterations=3)).sum()
    assert thrice >= once > 0


def test_fdog_parameters_are_checked():
    for bad in (dict(sigma_c=0), dict(rho=1.5), dict(tau=1.0), dict(iterations=0), dict(sigma_s_ratio=1.0)):
        with pytest.raises(RobocodrawError):
            FDoGConfig(**bad)
    with pytest.raises(RobocodrawError):
        ETFConfig(radius=0)
    with pytest.raises(RobocodrawError):
        fdog(np.zeros((4, 4, 3), np.uint8))


def test_xdog_finds_lines_and_leaves_dark_regions_hollow():
    ink = draw(SHAPES["circle"], 2)
    lines = xdog(_ink_image(SHAPES["circle"]))
    assert _near(ink, lines, 1.5) > 0.97 and _near(lines, ink, 1.5) > 0.97
    img = np.full((128, 128), 255, np.uint8)
    img[30:100, 30:100] = 20
    lines = xdog(img)
    assert not lines[40:90, 40:90].any() and lines.sum() > 200
    with pytest.raises(RobocodrawError):
        XDoGConfig(k=1.0)


def test_hatch_shading_fills_dark_regions_with_parallel_lines():
    img = np.full((160, 160), 255, np.uint8)
    img[20:140, 20:140] = 30  # dark region
    img[150, 10:150] = 0  # a thin dark line: not shaded
    config = HatchConfig(spacing=8.0, angle=45.0)
    hatch = hatch_shading(img, config)
    assert hatch[20:140, 20:140].sum() == hatch.sum() > 0
    assert not hatch[20 : 20 + config.inset, :].any()  # inset from the border
    # 45° lines: constant along x + y = c (images have y down), one line every 8·√2 along x.
    ys, xs = np.nonzero(hatch)
    diag = xs + ys
    assert np.unique(np.round(diag / (8 * np.sqrt(2)))).size >= 20
    row = hatch[80, 30:130]
    runs = np.flatnonzero(np.diff(row.astype(int)) == 1)
    assert np.allclose(np.diff(runs), 8 * np.sqrt(2), atol=1.01)


def test_dark_regions_ignore_small_and_light_areas():
    img = np.full((100, 100), 255, np.uint8)
    img[10:15, 10:15] = 0  # too small
    img[40:90, 40:90] = 120  # not dark enough
    assert not dark_regions(img).any()


def test_line_image_combines_edges_and_shading():
    img = np.full((160, 160), 255, np.uint8)
    img[20:140, 20:140] = 30
    plain = line_image(img, EdgeMethod.FDOG)
    shaded = line_image(img, EdgeMethod.FDOG, shading=True)
    assert shaded.sum() > plain.sum() and np.all(shaded >= plain)
    assert np.array_equal(line_image(img, EdgeMethod.XDOG), xdog(img))
    assert np.array_equal(line_image(img, "fdog"), plain)


def test_fdog_on_avatars_gives_clean_contours():
    from avatar_fixtures import render_avatar

    for seed in (0, 5):
        gray = render_avatar(seed)
        lines = fdog(gray)
        fraction = lines.mean()
        assert 0.01 < fraction < 0.1  # lines, not filled regions
        # Lines lie where the image changes: within 3 px of a strong gradient.
        import cv2

        grad = np.hypot(cv2.Sobel(gray.astype(np.float32), -1, 1, 0), cv2.Sobel(gray.astype(np.float32), -1, 0, 1))
        assert _near(lines, grad > 40, 3.0) > 0.97


def test_fdog_on_a_noisy_image_where_every_pixel_has_a_tangent():
    rng = np.random.default_rng(0)
    img = _ink_image(SHAPES["spiral"]).astype(np.float64)
    img = np.clip(0.6 * img + 50 + rng.normal(0, 6, img.shape), 0, 255).astype(np.uint8)
    flow = edge_tangent_flow(img)
    assert np.mean((flow.tx != 0) | (flow.ty != 0)) > 0.9  # more traced pixels than one remap row holds
    lines = fdog(img)
    ink = draw(SHAPES["spiral"], 2)
    assert _near(ink, lines, 1.5) > 0.95
    assert _near(lines, ink, 2.0) > 0.9


def test_a_thin_dark_line_is_drawn_once_along_its_centre():
    import cv2

    from robocodraw.pipeline.sketch import sketch_image

    page = np.full((200, 260), 255, np.uint8)
    cv2.line(page, (20, 40), (240, 60), 0, 2)  # OpenCV's thickness 2: lines 3 px wide
    cv2.circle(page, (130, 130), 50, 0, 2)
    assert (page[:, 130] < 128).sum() == 3 + 2 * 3  # column 130 crosses the line once, the circle twice
    _, drawing = sketch_image(page)
    assert len(drawing) == 2, [len(s) for s in drawing.strokes]
    # each stroke runs along the middle of its line: within 1 px of the true centre
    line = np.array([[20.0, 40.0], [240.0, 60.0]])
    direction = (line[1] - line[0]) / np.linalg.norm(line[1] - line[0])
    for stroke in drawing.strokes:
        offsets = stroke - line[0]
        along = np.abs(offsets[:, 0] * direction[1] - offsets[:, 1] * direction[0])
        radial = np.abs(np.hypot(stroke[:, 0] - 130, stroke[:, 1] - 130) - 50)
        assert min(along.max(), radial.max()) <= 1.0


@pytest.mark.parametrize("opencv", [False, True])
def test_line_art_is_traced_once_along_its_lines(opencv):
    """Lines 3 px wide (and OpenCV's anti-aliased thickness-3 lines, about 5 px) give one stroke each
    along their middle, covering their ink, even where they cross."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from line_art_fixtures import centre_length, line_art

    from robocodraw.pipeline.sketch import sketch_image
    from robocodraw.strokes import coverage

    for seed in (0, 2, 5):
        image, centres = line_art(seed, opencv=opencv)
        ink = image < 128
        _, drawing = sketch_image(image)
        length = sum(float(np.linalg.norm(np.diff(s, axis=0), axis=1).sum()) for s in drawing.strokes)
        assert 0.9 <= length / centre_length(centres) <= 1.1  # once, not an outline on each side
        assert coverage(ink, drawing, 3.0 if opencv else 2.0).ink_covered >= 0.98  # half the width plus half a pixel
        assert coverage(ink, drawing, 1.0).strokes_on_ink >= 0.99


def test_lines_that_run_together_are_drawn_to_their_sides():
    """Two 3 px lines leaving one point 6 degrees apart merge into one band up to 6 px wide: its
    single centre line misses the band's sides, which the missed-ink strokes draw."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from line_art_fixtures import render_lines

    from robocodraw.contours import CentreLineConfig
    from robocodraw.pipeline.sketch import sketch_image
    from robocodraw.strokes import coverage

    t = np.linspace(0, 140, 200)[:, None]
    start = np.array([[20.0, 60.0]])
    image = render_lines([start + t * [1, 0], start + t * [np.cos(0.105), np.sin(0.105)]], 180, 3.0)
    ink = image < 128
    covered = {area: coverage(ink, sketch_image(image, centre_config=CentreLineConfig(missed_area=area))[1], 2.0).ink_covered
               for area in (0, CentreLineConfig().missed_area)}
    assert covered[0] < 0.97 and covered[CentreLineConfig().missed_area] >= 0.99
    _, drawing = sketch_image(image)
    assert coverage(ink, drawing, 1.0).strokes_on_ink >= 0.99
    assert sum(float(np.linalg.norm(np.diff(s, axis=0), axis=1).sum()) for s in drawing.strokes) <= 1.1 * 2 * 140


def test_wide_dark_regions_keep_their_outline():
    import cv2

    from robocodraw.contours import thin_dark_features
    from robocodraw.pipeline.sketch import sketch_image

    page = np.full((200, 200), 255, np.uint8)
    cv2.rectangle(page, (50, 50), (150, 130), 0, -1)
    assert not thin_dark_features(page).any()
    _, drawing = sketch_image(page)
    assert len(drawing) == 1 and np.allclose(drawing.strokes[0][0], drawing.strokes[0][-1])  # one closed outline
