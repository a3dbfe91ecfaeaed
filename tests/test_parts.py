"""The part-aware drawing and its judges: parts where the face is, clean strokes, read as a face by dlib."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest

from robocodraw.drawing import Drawing
from robocodraw.errors import RobocodrawError
from robocodraw.evaluation import feature_curves as fc
from robocodraw.evaluation import portrait as pq
from robocodraw.evaluation.readability import photo_reference, procrustes_distance, readability, render_drawing
from robocodraw.face import align_face
from robocodraw.images import load_rgb
from robocodraw.parts import PartsConfig, draw_parts, snap_to_lines
from robocodraw.parts.snap import line_distance
from robocodraw.pipeline.sketch import sketch_avatar, sketch_portrait
from robocodraw.style import load_default_model, photo_to_avatar

NAME = "london/neutral/001_03.jpg"


@pytest.fixture(scope="module")
def portrait(shared_dir):
    """One held-in photo: its alignment, avatar, the avatar's lines and strokes, the parts, its template curves."""
    path = shared_dir / "data/faces" / NAME
    photo = load_rgb(path)
    aligned = align_face(photo)
    avatar = photo_to_avatar(aligned.image, load_default_model())
    lines, strokes = sketch_avatar(avatar)
    curves = {k: aligned.to_frame(v) for k, v in fc.tem_feature_curves(fc.read_tem(path.with_suffix(".tem"))).items()}
    return aligned, avatar, lines, strokes, draw_parts(avatar, lines, aligned), curves


def test_a_curve_snaps_onto_a_nearby_line_and_stays_without_one():
    lines = np.zeros((100, 100), bool)
    cv2.circle(lines.view(np.uint8), (50, 50), 20, 1, 1)
    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    curve = np.column_stack([50 + 18 * np.cos(t), 50 + 18 * np.sin(t)])
    moved, share = snap_to_lines(curve, line_distance(lines), 3.0, closed=True)
    radius = np.hypot(*(moved - 50).T)
    assert share > 0.95 and np.abs(radius - 20).max() < 1.0 and np.allclose(moved[0], moved[-1])
    far, share = snap_to_lines(curve, line_distance(np.zeros((100, 100), bool)), 3.0, closed=True)
    assert share == 0.0 and np.abs(np.hypot(*(far - 50).T) - 18).max() < 0.6


def test_every_part_is_drawn_once_where_the_template_puts_it(portrait):
    aligned, avatar, lines, strokes, parts, curves = portrait
    names = parts.parts
    for part, count in (("jaw", 1), ("eye", 4), ("pupil", 2), ("brow", 2), ("mouth", 2)):
        assert names.count(part) == count, (part, names)
    assert "hair" in names and names.count("nose") == 3  # the base, the tip, the side in shadow
    base, tip = [s for s, p in zip(parts.drawing.strokes, names) if p == "nose"][:2]
    # the tip curve closes the lower nose: it starts and ends on the base and arches above it
    assert max(np.linalg.norm(base - end, axis=1).min() for end in (tip[0], tip[-1])) < 3.0
    assert base[:, 1].max() - tip[:, 1].min() > 3.0
    # judged with the hand-placed template (not the mesh that drew it): every feature covered
    scores = pq.feature_scores({k: v for k, v in curves.items() if k != "hair"}, parts.drawing)
    coverage = {k: round(s.coverage, 2) for k, s in scores.items()}
    assert np.mean(list(coverage.values())) >= 0.95 and min(coverage.values()) >= 0.75, coverage
    # each eye outline lies on its template eye, the pupils inside it
    for side in ("eye_left", "eye_right"):
        eye = curves[side]
        centre = eye.mean(axis=0)
        near = [s for s, p in zip(parts.drawing.strokes, names) if p == "pupil" and np.linalg.norm(s.mean(axis=0) - centre) < 6]
        assert len(near) == 1


def test_the_drawing_is_a_clean_cartoon_away_from_the_frame_edge(portrait):
    aligned, *_, parts, _ = portrait
    drawing = parts.drawing
    assert len(drawing) <= 50 and drawing.length() <= 2400
    assert np.mean([np.linalg.norm(np.diff(s, axis=0), axis=1).sum() < 10 for s in drawing.strokes]) <= 0.05
    points = np.vstack(drawing.strokes)
    border = PartsConfig().border - 1
    assert points.min() >= border and points.max() <= 255 - border
    # nothing on the photo's padding (the frame beyond the photo's edges)
    ix = np.clip(np.round(points).astype(int), 0, 255)
    assert aligned.inside[ix[:, 1], ix[:, 0]].all()
    assert len(parts.parts) == len(drawing)


def test_the_avatar_decides_the_shape_within_the_snap_radius(portrait):
    aligned, avatar, lines, strokes, parts, _ = portrait
    still = draw_parts(avatar, lines, aligned, dataclasses.replace(PartsConfig(), feature_snap=0.0, outline_snap=0.0))
    jaw, jaw_still = (p.drawing.strokes[p.parts.index("jaw")] for p in (parts, still))
    from scipy.spatial import cKDTree

    from robocodraw.strokes import resample_polyline

    gap = cKDTree(resample_polyline(jaw_still, 0.5)).query(resample_polyline(jaw, 0.5))[0]
    assert 0.2 < gap.mean() and gap.max() <= PartsConfig().outline_snap + 1.0


def test_the_hairline_is_where_dark_hair_meets_the_forehead(portrait):
    """Each hairline stroke runs between the temples above the brows, clear of the hair outline,
    with the avatar's hair darker just above it than the skin just below."""
    from robocodraw.face import mesh as fm
    from robocodraw.parts.portrait import TEMPLES
    from robocodraw.strokes import resample_polyline

    aligned, avatar, lines, strokes, parts, _ = portrait
    xy = aligned.mesh.points[:, :2]
    hairlines = [s for s, p in zip(parts.drawing.strokes, parts.parts) if p == "hairline"]
    assert hairlines
    outline = np.vstack([resample_polyline(s, 0.5) for s, p in zip(parts.drawing.strokes, parts.parts) if p == "hair"])
    left, right = sorted(xy[list(TEMPLES), 0])
    brow_top = xy[list(fm.BROW_IMAGE_LEFT) + list(fm.BROW_IMAGE_RIGHT), 1].min()
    for stroke in hairlines:
        points = resample_polyline(stroke, 1.0)
        assert points[:, 0].min() >= left and points[:, 0].max() <= right and points[:, 1].max() < brow_top
        assert np.linalg.norm(points[:, None] - outline[None], axis=2).min() >= 4.0
        ix = np.clip(np.round(points).astype(int), 3, 252)
        above, below = avatar[ix[:, 1] - 3, ix[:, 0]].astype(float), avatar[ix[:, 1] + 3, ix[:, 0]].astype(float)
        assert np.median(below - above) > 20
    without = draw_parts(avatar, lines, aligned, dataclasses.replace(PartsConfig(), hairline=False))
    assert "hairline" not in without.parts


def test_dark_skin_is_not_hair_no_strand_crosses_the_face(portrait):
    """On an avatar whose whole face is as dark as hair (dark skin), no strand runs over the cheeks,
    nose, mouth or chin: strands stay in the hair."""
    from robocodraw.face import mesh as fm
    from robocodraw.strokes import resample_polyline

    aligned, avatar, lines, *_ = portrait
    xy = aligned.mesh.points[:, :2]
    face = np.zeros(avatar.shape, np.uint8)
    cv2.fillPoly(face, [np.round(aligned.mesh.part(fm.FACE_OVAL)).astype(np.int32)], 1)
    dark = avatar.copy()
    dark[face.astype(bool)] = np.minimum(dark[face.astype(bool)], PartsConfig().hair_level - 30)
    # an avatar line down the cheek, the kind that strands were taken from on a dark face
    cheek = np.round(xy[[50, 187, 207, 212]]).astype(np.int32)
    with_cheek = lines.copy().view(np.uint8)
    cv2.polylines(with_cheek, [cheek], False, 1, 1)
    parts = draw_parts(dark, with_cheek.view(bool), aligned, dataclasses.replace(PartsConfig(), strands=20, min_strand=10.0))
    brow_top = xy[list(fm.BROW_IMAGE_LEFT) + list(fm.BROW_IMAGE_RIGHT), 1].min()
    for stroke, part in zip(parts.drawing.strokes, parts.parts):
        if part == "strand":
            points = np.round(resample_polyline(stroke, 1.0)).astype(int)
            on_face = face[points[:, 1], points[:, 0]].astype(bool) & (points[:, 1] > brow_top + 2)
            assert on_face.mean() < 0.1, stroke


def test_mismatched_inputs_give_one_line(portrait):
    aligned, avatar, lines, strokes, *_ = portrait
    with pytest.raises(RobocodrawError, match="share one size"):
        draw_parts(avatar[:100], lines, aligned)


def test_the_part_aware_drawing_reads_as_the_face_and_the_paper_lines_less(portrait, shared_dir):
    aligned, avatar, *_ = portrait
    reference = photo_reference(aligned.image)
    assert reference is not None
    drawn = readability(sketch_portrait(avatar, aligned)[1], reference)
    assert drawn.detected and drawn.located and drawn.nme < 0.08
    # a drawing of something else (a square) is no face; the judge can say no
    square = Drawing(256, 256, [np.array([[60.0, 60], [196, 60], [196, 196], [60, 196], [60, 60]])])
    nothing = readability(square, reference)
    assert not nothing.located and nothing.score < 0.5


def test_render_and_procrustes():
    image = render_drawing(Drawing(256, 256, [np.array([[10.0, 10.0], [100.0, 10.0]])]))
    assert image.shape == (512, 512) and image.min() == 0 and (image < 128).sum() > 150
    rng = np.random.default_rng(1)
    points = rng.uniform(0, 100, (68, 2))
    angle = 0.4
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    assert procrustes_distance(points, 2.5 * points @ rotation.T + 7) < 1e-6
    assert procrustes_distance(points, rng.uniform(0, 100, (68, 2))) > 0.3
