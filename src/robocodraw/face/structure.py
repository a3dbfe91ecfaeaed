"""One usable face in a photo: detection, mesh, and the checks that refuse what cannot be drawn."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robocodraw.errors import NoFaceError
from robocodraw.face.detection import FaceDetection, detect_faces
from robocodraw.face.mesh import FACE_OVAL, NOSE_TIP, FaceMesh, face_mesh

#: Smallest face drawn: 2.5 eye distances, in source pixels (smaller faces give too few pixels per
#: feature for the mesh and the 256² frame: the eyes would be a dozen pixels apart).
MIN_FACE_PX = 48.0


@dataclass(frozen=True)
class FaceCheck:
    """What a face must be to be drawn.

    Attributes
    ----------
    min_face : float
        Smallest face: 2.5 eye distances, in source pixels (:data:`MIN_FACE_PX`).
    min_presence : float
        Smallest face-presence logit of the mesh model (15 to 30 on the faces of 82 portraits,
        soft ones too; -1 to 13.5 on the same photos upside down).
    sure_presence : float
        Above this the face is taken as upright; between ``min_presence`` and this, the photo
        turned upside down must not look more like a face to the detector.
    max_turn : float
        Largest sideways turn: how far the nose tip sits off the middle between the eyes' outer
        corners, as a share of half their distance (0 frontal, 1 the nose above an eye corner).
    max_outside : float
        Largest share of the face outline that may lie outside the photo.
    """

    min_face: float = MIN_FACE_PX
    min_presence: float = 8.0
    sure_presence: float = 18.0
    max_turn: float = 0.6
    max_outside: float = 0.08


def turn(mesh: FaceMesh) -> float:
    """How far the face is turned sideways (0 frontal, ±1 the nose above an outer eye corner)."""
    left, right, nose = mesh.points[33, :2], mesh.points[263, :2], mesh.points[NOSE_TIP, :2]
    axis = right - left
    half = float(np.dot(axis, axis)) / 2
    return float(np.dot(nose - (left + right) / 2, axis) / max(half, 1e-9))


def find_face(rgb: np.ndarray, check: FaceCheck = FaceCheck()) -> tuple[FaceDetection, FaceMesh, int]:
    """The largest face of a photo and its mesh, checked for being drawable.

    Parameters
    ----------
    rgb : ndarray of uint8, shape (H, W, 3)
    check : FaceCheck

    Returns
    -------
    (FaceDetection, FaceMesh, int)
        The largest face, its landmarks (source pixels) and how many faces the photo holds
        (when there are several, the largest is the one drawn).

    Raises
    ------
    NoFaceError
        No face, a face too small, turned to a profile, or cut by the photo's edge.
    """
    faces = detect_faces(rgb)
    if not faces:
        raise NoFaceError("no face found in the photo; use a frontal, well-lit portrait")
    face = max(faces, key=lambda f: f.area)
    mesh = face_mesh(rgb, face)
    upside_down = mesh.presence < check.sure_presence and max((f.score for f in detect_faces(np.ascontiguousarray(rgb[::-1, ::-1]))),
                                                              default=0.0) > face.score
    if mesh.presence < check.min_presence or upside_down:
        raise NoFaceError("no clear face found in the photo; use a frontal, well-lit, upright portrait")
    eyes = mesh.eye_centres()
    size = 2.5 * float(np.linalg.norm(eyes[1] - eyes[0]))
    if size < check.min_face:
        raise NoFaceError(f"the face is too small to use ({size:.0f} px wide, need {check.min_face:.0f}); use a closer or larger photo")
    if abs(turn(mesh)) > check.max_turn:
        raise NoFaceError("the face is turned too far to the side; use a frontal portrait (looking at the camera)")
    height, width = rgb.shape[:2]
    oval = mesh.part(FACE_OVAL)
    outside = np.mean((oval[:, 0] < 0) | (oval[:, 1] < 0) | (oval[:, 0] >= width) | (oval[:, 1] >= height))
    if outside > check.max_outside:
        raise NoFaceError("the face is cut off by the edge of the photo; use a photo that shows the whole head")
    return face, mesh, len(faces)
