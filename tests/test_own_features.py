"""The person's own brows, nose and mouth: the photo's lines replace the template's where the photo has them."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from conftest import SAMPLE_PHOTO

from robocodraw.parts import LIKENESS_PARTS, LikenessConfig, draw_parts
from robocodraw.parts.own import OWN_PARTS, own_features, part_zones
from robocodraw.strokes.extract import resample_polyline
from robocodraw.strokes.render import stroke_mask


@pytest.fixture(scope="module")
def face():
    from robocodraw.face import align_face
    from robocodraw.images import load_rgb

    return align_face(load_rgb(SAMPLE_PHOTO))


def _photo(face):
    from robocodraw.pipeline.sketch import sketch_image

    return sketch_image(face.image)


def _near(strokes, others, shape, distance=1.0):
    """Share of the points of ``strokes`` within ``distance`` px of ``others``."""
    far = cv2.distanceTransform((~stroke_mask(others, shape)).astype(np.uint8), cv2.DIST_L2, 3)
    points = np.vstack([resample_polyline(s, 1.0) for s in strokes])
    ix = np.clip(np.round(points).astype(int), 0, shape[0] - 1)
    return float((far[ix[:, 1], ix[:, 0]] <= distance).mean())


def test_the_photos_lines_replace_the_template_brows_nose_and_mouth(face):
    lines, photo = _photo(face)
    template = draw_parts(None, lines, face, LIKENESS_PARTS)
    own = own_features(template, photo.strokes, face.mesh)
    shape = face.image.shape
    for part in OWN_PARTS:
        assert part in template.parts and part in own.parts
        mine = [s for s, p in zip(own.drawing.strokes, own.parts) if p == part]
        # every stroke of the part runs along the photo's lines (none of the template's), inside the part's zone
        assert _near(mine, photo.strokes, shape, 1.0) >= 0.98
        assert not any(any(m is t for t in template.drawing.strokes) for m in mine)
        zone = part_zones(face.mesh, shape)[part]
        assert _near(mine, [np.argwhere(zone)[:, ::-1].astype(float)], shape, 0.5) >= 0.95
    # the template's eyes and pupils stay as they were, and so do the jaw and the outline
    for part in ("eye", "pupil", "jaw"):
        before = [s for s, p in zip(template.drawing.strokes, template.parts) if p == part]
        after = [s for s, p in zip(own.drawing.strokes, own.parts) if p == part]
        assert all(any(a is b for a in after) for b in before)
    # the template's brows are gone: none of the own brow strokes runs along them
    brows = [s for s, p in zip(template.drawing.strokes, template.parts) if p == "brow"]
    assert not any(any(a is b for b in brows) for a in own.drawing.strokes)


def test_a_soft_photo_keeps_the_template_where_its_lines_are_too_few(face):
    lines, photo = _photo(face)
    template = draw_parts(None, lines, face, LIKENESS_PARTS)
    kept = own_features(template, [], face.mesh)  # a photo with no lines at all: nothing replaced
    assert kept.parts == template.parts
    assert all(a is b for a, b in zip(kept.drawing.strokes, template.drawing.strokes))


def test_draw_takes_the_own_features_by_default_and_the_template_when_asked(face):
    from robocodraw.pipeline.sketch import sketch_likeness

    own = sketch_likeness(face)[1]
    template = sketch_likeness(face, likeness_config=LikenessConfig(own_features=False))[1]
    lines, photo = _photo(face)
    parts = draw_parts(None, lines, face, LIKENESS_PARTS)
    mine = own_features(parts, photo.strokes, face.mesh)
    for part in OWN_PARTS:
        photo_lines = [s for s, p in zip(mine.drawing.strokes, mine.parts) if p == part]
        assert all(any(np.allclose(a, b) for b in own.strokes if a.shape == b.shape) for a in photo_lines)
        assert not any(any(np.allclose(a, b) for b in template.strokes if a.shape == b.shape) for a in photo_lines)
