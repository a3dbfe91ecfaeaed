"""Face structure at run time: detector, face mesh, person segmentation, and the checks that refuse a face."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from conftest import SAMPLE_PHOTO

from robocodraw.errors import NoFaceError
from robocodraw.evaluation.feature_curves import read_tem
from robocodraw.face import FaceCheck, detect_faces, face_mesh, find_face, person_mask
from robocodraw.face.mesh import EYE_IMAGE_LEFT, FACE_OVAL, LIPS_OUTER, FaceMesh
from robocodraw.face.runtime import session
from robocodraw.face.structure import turn
from robocodraw.images import load_rgb

PHOTOS = ("london/neutral/001_03.jpg", "london/neutral/061_03.jpg", "canada/003f.jpg")


@pytest.mark.parametrize("name, inputs, outputs", [
    ("face_detection_short_range", [1, 128, 128, 3], [[1, 896, 16], [1, 896, 1]]),
    ("face_landmark", [1, 192, 192, 3], [[1, 1, 1, 1404], [1, 1, 1, 1]]),
    ("selfie_segmentation", [1, 256, 256, 3], [[1, 256, 256, 1]]),
])
def test_the_shipped_models_load_with_their_shapes(name, inputs, outputs):
    model = session(name)
    assert model.get_inputs()[0].shape == inputs
    assert [o.shape for o in model.get_outputs()] == outputs


@pytest.mark.parametrize("name", PHOTOS)
def test_the_mesh_finds_the_hand_placed_pupils_and_face(shared_dir, name):
    path = shared_dir / "data/faces" / name
    rgb = load_rgb(path)
    detection, mesh, faces = find_face(rgb)
    assert faces == 1 and detection.score > 0.8 and mesh.presence > 15
    tem = read_tem(path.with_suffix(".tem"))
    pupils = tem[:2][np.argsort(tem[:2, 0])]
    distance = np.linalg.norm(pupils[1] - pupils[0])
    # the eye contours' centres within 8 % of the eye distance of the pupils marked by hand (a template's
    # points 0 and 1), the mouth contour round the template's mouth, the face oval round the eyes and mouth
    assert np.abs(mesh.eye_centres() - pupils).max() < 0.08 * distance
    lips = mesh.part(LIPS_OUTER)
    x0, y0, x1, y1 = detection.box
    assert x0 < pupils[:, 0].min() and pupils[:, 0].max() < x1 and y0 < pupils[:, 1].min() < y1
    oval = mesh.part(FACE_OVAL).astype(np.float32)
    assert cv2.pointPolygonTest(oval, tuple(map(float, lips.mean(axis=0))), False) > 0
    assert all(cv2.pointPolygonTest(oval, tuple(map(float, p)), False) > 0 for p in pupils)
    assert abs(turn(mesh)) < 0.2


def test_the_person_mask_covers_the_face_not_the_background():
    rgb = load_rgb(SAMPLE_PHOTO)
    mask = person_mask(rgb)
    _, mesh, _ = find_face(rgb)
    nose = np.round(mesh.points[1, :2]).astype(int)
    assert mask.shape == rgb.shape[:2] and mask.dtype == np.float32
    assert mask[nose[1], nose[0]] > 0.9
    assert mask[:40, :40].mean() < 0.1 and mask[:40, -40:].mean() < 0.1


def test_blank_noise_and_upside_down_photos_have_no_face():
    rng = np.random.default_rng(0)
    for image in (np.full((300, 300, 3), 255, np.uint8), rng.integers(0, 256, (300, 300, 3), dtype=np.uint8)):
        assert detect_faces(image) == []
        with pytest.raises(NoFaceError, match="no face"):
            find_face(image)
    flipped = load_rgb(SAMPLE_PHOTO)[::-1].copy()
    with pytest.raises(NoFaceError):
        find_face(flipped)


def test_a_face_cut_by_the_edge_and_a_tiny_face_are_refused():
    rgb = load_rgb(SAMPLE_PHOTO)
    _, mesh, _ = find_face(rgb)
    middle = int(mesh.points[1, 0])
    with pytest.raises(NoFaceError, match="cut off"):
        find_face(np.ascontiguousarray(rgb[:, : middle + 60]))
    with pytest.raises(NoFaceError, match="too small"):
        find_face(rgb, FaceCheck(min_face=5000))


def test_turn_measures_how_far_the_nose_is_off_the_middle():
    points = np.zeros((468, 3))
    points[33, :2], points[263, :2] = (0.0, 0.0), (100.0, 0.0)
    points[1, :2] = (50.0, 40.0)
    assert turn(FaceMesh(points, 27.0)) == pytest.approx(0.0)
    points[1, :2] = (95.0, 40.0)
    assert turn(FaceMesh(points, 27.0)) == pytest.approx(0.9)


def test_the_mesh_follows_a_moved_face():
    rgb = load_rgb(SAMPLE_PHOTO)
    detection, mesh, _ = find_face(rgb)
    shifted = np.full_like(rgb, 128)
    shifted[:, 40:] = rgb[:, :-40]
    moved = face_mesh(shifted, detect_faces(shifted)[0])
    eye = mesh.part(EYE_IMAGE_LEFT).mean(axis=0)
    assert np.abs(moved.part(EYE_IMAGE_LEFT).mean(axis=0) - (eye + [40, 0])).max() < 2.0
