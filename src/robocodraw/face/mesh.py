"""The face mesh: MediaPipe's 468 face landmarks, and the facial parts as ordered point lists.

The detector's box, turned so that the eyes are level and widened 1.5×, is cut out at 192²
and given to the landmark model. (A second pass on the mesh's own box, as MediaPipe's tracking
does, put the eye centres no nearer the hand-placed pupils of 60 photos: 3.2 % of the eye distance
either way, so it is not made.) Index lists of the parts follow
MediaPipe's face-mesh topology (``face_mesh_connections.py``, Apache-2.0).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from robocodraw.face.detection import FaceDetection
from robocodraw.face.runtime import run

INPUT_SIZE = 192
#: Crop side as a multiple of the face's box (MediaPipe's 1.5).
CROP_SCALE = 1.5

# Each part as mesh indices in drawing order (the image's left eye is the subject's right eye).
#: The face oval, a closed loop starting at the top of the forehead, clockwise on the image.
FACE_OVAL = (10, 338, 297, 332, 284, 251, 389, 356, 454, 323, 361, 288, 397, 365, 379, 378, 400, 377, 152, 148, 176,
             149, 150, 136, 172, 58, 132, 93, 234, 127, 162, 21, 54, 103, 67, 109)
#: Eye contours (upper lid from the outer corner to the inner one, then the lower lid back), closed.
EYE_IMAGE_LEFT = (33, 246, 161, 160, 159, 158, 157, 173, 133, 155, 154, 153, 145, 144, 163, 7)
EYE_IMAGE_RIGHT = (263, 466, 388, 387, 386, 385, 384, 398, 362, 382, 381, 380, 374, 373, 390, 249)
#: The upper eyelid creases (the fold above each eye), outer end to inner end.
CREASE_IMAGE_LEFT = (247, 30, 29, 27, 28, 56, 190)
CREASE_IMAGE_RIGHT = (467, 260, 259, 257, 258, 286, 414)
#: Brow outlines: the upper edge from the outer end inwards, then the lower edge back, closed.
BROW_IMAGE_LEFT = (46, 53, 52, 65, 55, 107, 66, 105, 63, 70)
BROW_IMAGE_RIGHT = (276, 283, 282, 295, 285, 336, 296, 334, 293, 300)
#: The lower nose: up one nose wing (ala), round the nostrils, up the other wing.
NOSE_BASE = (209, 49, 48, 64, 98, 97, 2, 326, 327, 294, 278, 279, 429)
#: Over the tip of the nose, from one nose wing to the other.
NOSE_TIP_CURVE = (64, 166, 79, 44, 1, 274, 309, 392, 294)
#: The sides of the nose bridge, from between the brows down to above the tip.
NOSE_SIDE_IMAGE_LEFT = (193, 122, 196, 3, 51, 45)
NOSE_SIDE_IMAGE_RIGHT = (417, 351, 419, 248, 281, 275)
#: The nose tip and the top of the nose bridge (between the eyes).
NOSE_TIP, NOSE_BRIDGE = 1, 168
#: Outer lip contour, closed, from the image-left corner along the upper lip.
LIPS_OUTER = (61, 185, 40, 39, 37, 0, 267, 269, 270, 409, 291, 375, 321, 405, 314, 17, 84, 181, 91, 146)
#: Where the lips meet: the upper lip's inner edge and the lower lip's, corner to corner.
LIPS_INNER_UPPER = (78, 191, 80, 81, 82, 13, 312, 311, 310, 415, 308)
LIPS_INNER_LOWER = (78, 95, 88, 178, 87, 14, 317, 402, 318, 324, 308)
#: Single landmarks the parts measure from: the top of the forehead (on the face oval), the chin's
#: lowest point, where the nose meets the upper lip (subnasale), the face oval's widest points
#: beside the ears, the temples, the outer eye corners, and each eye's mid upper and lower lid.
FOREHEAD, CHIN, SUBNASALE = 10, 152, 2
EARS = (234, 454)
TEMPLES = (127, 356)
OUTER_EYE_CORNERS = (33, 263)
LIDS_IMAGE_LEFT, LIDS_IMAGE_RIGHT = (159, 145), (386, 374)


@dataclass(frozen=True)
class FaceMesh:
    """468 face landmarks of one face.

    Attributes
    ----------
    points : ndarray of float, shape (468, 3)
        ``x, y`` in source pixels and a relative depth ``z`` (pixels, smaller is nearer).
    presence : float
        The model's face-presence logit (about 27 on a clear face, below 0 on none).
    """

    points: np.ndarray
    presence: float

    def part(self, indices) -> np.ndarray:
        """The ``(x, y)`` points of a part (a tuple of indices), ``(N, 2)``."""
        return self.points[list(indices), :2]

    def eye_centres(self) -> np.ndarray:
        """Centres ``(2, 2)`` of the two eye contours, the image's left eye first."""
        return np.stack([self.part(EYE_IMAGE_LEFT).mean(axis=0), self.part(EYE_IMAGE_RIGHT).mean(axis=0)])

    def transformed(self, matrix: np.ndarray) -> FaceMesh:
        """The mesh through a 2×3 similarity (``z`` scaled alike)."""
        xy = self.points[:, :2] @ matrix[:, :2].T + matrix[:, 2]
        scale = float(np.hypot(*matrix[:, 0]))
        return FaceMesh(np.column_stack([xy, self.points[:, 2] * scale]), self.presence)


def _crop_matrix(centre: np.ndarray, side: float, angle: float) -> np.ndarray:
    """The 2×3 map from source pixels into a ``side``-wide square crop centred on ``centre``, turned by ``-angle``."""
    scale = INPUT_SIZE / side
    c, s = np.cos(angle) * scale, np.sin(angle) * scale
    rotation = np.array([[c, s], [-s, c]])
    return np.column_stack([rotation, INPUT_SIZE / 2 - rotation @ centre])


def _mesh_in_crop(rgb: np.ndarray, centre: np.ndarray, side: float, angle: float) -> FaceMesh:
    matrix = _crop_matrix(centre, side, angle)
    crop = cv2.warpAffine(rgb, matrix, (INPUT_SIZE, INPUT_SIZE), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    landmarks, presence = run("face_landmark", crop.astype(np.float32) / 255.0)
    points = landmarks.reshape(468, 3).astype(np.float64)
    inverse = cv2.invertAffineTransform(matrix)
    xy = points[:, :2] @ inverse[:, :2].T + inverse[:, 2]
    return FaceMesh(np.column_stack([xy, points[:, 2] * side / INPUT_SIZE]), float(presence.ravel()[0]))


def _roll(left: np.ndarray, right: np.ndarray) -> float:
    return float(np.arctan2(right[1] - left[1], right[0] - left[0]))


def face_mesh(rgb: np.ndarray, detection: FaceDetection) -> FaceMesh:
    """The 468 landmarks of a detected face.

    Parameters
    ----------
    rgb : ndarray of uint8, shape (H, W, 3)
    detection : FaceDetection
        The face, from :func:`~robocodraw.face.detection.detect_faces`.

    Returns
    -------
    FaceMesh
        In source pixels.
    """
    box = detection.box
    centre = np.array([(box[0] + box[2]) / 2, (box[1] + box[3]) / 2])
    side = CROP_SCALE * max(box[2] - box[0], box[3] - box[1])
    return _mesh_in_crop(rgb, centre, side, _roll(*detection.keypoints[:2]))
