"""Where each part of a portrait lies in the aligned frame: masks made from the face mesh and the silhouette.

The masks say which of the photo's own lines belong to the hair, the beard, the glasses, the
features or the clothes (:mod:`robocodraw.parts.likeness`), and where the photo's skin is
measured against them.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from robocodraw.face import mesh as fm
from robocodraw.face.mesh import FaceMesh

#: Mesh points under each eye, on the upper cheek: the skin the beard zone is compared with.
CHEEK_POINTS = ((117, 118, 101, 36, 205, 187, 123), (346, 347, 330, 266, 425, 411, 352))
#: Mesh points bounding the beard zone: from the nose wings down the face oval below them.
NOSE_WINGS = (129, 358)
#: Inner eye corners: the bridge of a pair of glasses lies between them.
INNER_EYE_CORNERS = (133, 362)
#: Lips this far apart (pixels of the aligned frame, at their widest) are an open mouth.
MOUTH_OPEN_PX = 3.0


def pixels(points: np.ndarray, shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices of (x, y) points, rounded and clipped to an image of ``shape``."""
    ix = np.clip(np.round(points).astype(int), 0, [shape[1] - 1, shape[0] - 1])
    return ix[:, 1], ix[:, 0]


def mouth_is_open(mesh: FaceMesh) -> bool:
    """Whether the inner lips are more than :data:`MOUTH_OPEN_PX` apart somewhere."""
    upper, lower = mesh.part(fm.LIPS_INNER_UPPER), mesh.part(fm.LIPS_INNER_LOWER)
    return bool(np.linalg.norm(upper - lower, axis=1).max() > MOUTH_OPEN_PX)


@dataclass(frozen=True)
class FaceZones:
    """Boolean masks of one aligned face (all of the frame's shape).

    Attributes
    ----------
    person : the person's silhouette.
    face : the face oval.
    skin : the face oval below the top of the brows, without the eyes, brows, nose and mouth.
    features : the eyes, brows, nose and lips, slightly widened.
    hair : the silhouette above the chin, outside the face below the brows (a fringe on the
        forehead included).
    beard : the face oval below the nose wings, without the lips.
    cheeks : the upper cheeks under the eyes (the skin the beard is compared with).
    eyes : an ellipse round each eye (1.25 eye widths across, 0.9 down), without the eye and the
        brow, and the bridge between the eyes (where glasses are).
    bridge : between the inner eye corners, at the height of the eyes.
    mouth : the lips.
    clothes : the silhouette below the chin and the jaw.
    chin_y, brow_y : float
        Image rows of the chin and of the top of the brows.
    """

    person: np.ndarray
    face: np.ndarray
    skin: np.ndarray
    features: np.ndarray
    hair: np.ndarray
    beard: np.ndarray
    cheeks: np.ndarray
    eyes: np.ndarray
    bridge: np.ndarray
    mouth: np.ndarray
    clothes: np.ndarray
    chin_y: float
    brow_y: float


def fill_polygons(shape: tuple[int, int], *polygons: np.ndarray) -> np.ndarray:
    """A bool mask of ``shape`` with the polygons (points in pixels) filled."""
    mask = np.zeros(shape, np.uint8)
    for polygon in polygons:
        cv2.fillPoly(mask, [np.round(polygon).astype(np.int32)], 1)
    return mask.astype(bool)


def grow_mask(mask: np.ndarray, pixels: int) -> np.ndarray:
    """A bool mask dilated by a disc of ``pixels`` radius (the mask itself for 0)."""
    if pixels <= 0:
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * pixels + 1, 2 * pixels + 1))
    return cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)


def face_zones(mesh: FaceMesh, person: np.ndarray) -> FaceZones:
    """The zones of one face in the aligned frame.

    Parameters
    ----------
    mesh : FaceMesh
        The 468 landmarks in the frame.
    person : ndarray of float, shape (S, S)
        The person's probability at each pixel.

    Returns
    -------
    FaceZones
    """
    shape = person.shape[:2]
    xy = mesh.points[:, :2]
    rows = np.arange(shape[0])[:, None] * np.ones((1, shape[1]))
    eye_distance = float(np.linalg.norm(xy[fm.OUTER_EYE_CORNERS[0]] - xy[fm.OUTER_EYE_CORNERS[1]]))
    unit = max(2, int(round(0.08 * eye_distance)))  # about 5 px at the default alignment
    silhouette = person > 0.5
    face = fill_polygons(shape, mesh.part(fm.FACE_OVAL))
    brow_y = float(xy[list(fm.BROW_IMAGE_LEFT) + list(fm.BROW_IMAGE_RIGHT), 1].min())
    chin_y = float(xy[fm.CHIN, 1])
    eyes_only = fill_polygons(shape, mesh.part(fm.EYE_IMAGE_LEFT), mesh.part(fm.EYE_IMAGE_RIGHT))
    brows = fill_polygons(shape, mesh.part(fm.BROW_IMAGE_LEFT), mesh.part(fm.BROW_IMAGE_RIGHT))
    lips = fill_polygons(shape, mesh.part(fm.LIPS_OUTER))
    nose = fill_polygons(shape, mesh.part(fm.NOSE_BASE + fm.NOSE_SIDE_IMAGE_RIGHT[::-1] + fm.NOSE_SIDE_IMAGE_LEFT))
    features = grow_mask(eyes_only | brows | lips | nose, unit)
    below_brows = face & (rows >= brow_y)
    skin = below_brows & ~features
    hair = silhouette & (rows < chin_y) & ~below_brows
    wing_y = float(xy[list(NOSE_WINGS), 1].mean())
    beard = face & (rows > wing_y) & ~grow_mask(lips, max(1, unit // 2))
    cheeks = fill_polygons(shape, *(xy[list(points)] for points in CHEEK_POINTS))
    ring = np.zeros(shape, np.uint8)
    for eye in (fm.EYE_IMAGE_LEFT, fm.EYE_IMAGE_RIGHT):  # where a frame goes: 1.25 eye widths across, 0.9 down
        points = mesh.part(eye)
        centre, width = points.mean(axis=0), float(np.ptp(points[:, 0]))
        cv2.ellipse(ring, (int(round(centre[0])), int(round(centre[1]))), (int(round(1.25 * width)), int(round(0.9 * width))),
                    0, 0, 360, 1, -1)
    ring = ring.astype(bool)
    left, right = sorted(float(xy[i, 0]) for i in INNER_EYE_CORNERS)
    eye_y = float(xy[list(fm.LIDS_IMAGE_LEFT + fm.LIDS_IMAGE_RIGHT), 1].mean())
    cols = np.arange(shape[1])[None, :] * np.ones((shape[0], 1))
    bridge = (cols > left + 1) & (cols < right - 1) & (np.abs(rows - eye_y) < 1.6 * unit + 0.15 * eye_distance)
    eyes = (ring | bridge) & ~grow_mask(eyes_only, 1) & ~brows
    clothes = silhouette & (rows > chin_y) & ~grow_mask(face, unit)
    return FaceZones(person=silhouette, face=face, skin=skin, features=features, hair=hair, beard=beard,
                     cheeks=cheeks & ~features, eyes=eyes, bridge=bridge, mouth=lips, clothes=clothes,
                     chin_y=chin_y, brow_y=brow_y)
