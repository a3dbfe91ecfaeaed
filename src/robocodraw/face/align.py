"""Face alignment: one preprocessing for AvatarGAN training and inference.

The largest face and its 468 landmarks are found by the face-structure models
(:mod:`robocodraw.face`: MediaPipe's detector and face mesh, Apache-2.0). A similarity transform
(rotation, uniform scale, shift) maps the eye centres, the base of the nose and the mouth onto
where the Avataaars eyes, nose and mouth sit in the 256² avatar frame (measured on renders), so
that a photo and an avatar share one geometry. The background is optionally replaced by white
where the person segmentation (MediaPipe's selfie segmentation) sees no person, and the result
is converted to grayscale with CLAHE contrast normalisation. The facial area is a fixed-position
crop of that frame (:func:`facial_crop`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.face.mesh import FaceMesh
from robocodraw.face.structure import MIN_FACE_PX
from robocodraw.images import as_rgb

#: Facial area as fractions (x0, y0, x1, y1) of the aligned frame: forehead to chin, cheek to
#: cheek, for photos and for the rendered avatars alike.
FACE_AREA = (0.28125, 0.21875, 0.71875, 0.65625)

#: Where the Avataaars features sit in the frame, as fractions of its side, measured on
#: py-avataaars renders at 256² (default eyes: centres (104, 102) and (153, 102); nose base
#: (128.4, 125); mouth centre (128.4, 140)).
AVATAR_EYE_LEFT = (104.0 / 256, 102.0 / 256)
AVATAR_EYE_RIGHT = (153.0 / 256, 102.0 / 256)
AVATAR_NOSE = (128.4 / 256, 125.0 / 256)
AVATAR_MOUTH = (128.4 / 256, 140.0 / 256)


@dataclass(frozen=True)
class AlignConfig:
    """Where the face goes in the aligned frame and how the frame is cleaned.

    Attributes
    ----------
    size : int
        Side of the square output frame in pixels.
    eye_left, eye_right, nose, mouth : tuple of float
        Targets (x, y), as fractions of the frame, of the left and right eye centres (as seen in
        the image), of the nose base and of the mouth centre: the Avataaars positions by default.
    nose_weight, mouth_weight : float
        Weights of the nose and the mouth against each eye in the least-squares fit of the
        similarity (a real face's nose and mouth sit lower, relative to its eyes, than a cartoon's).
    remove_background : bool
        Replace what the person segmentation does not see as the person by white.
    clahe_clip : float
        CLAHE clip limit (contrast normalisation); 0 disables CLAHE.
    clahe_tiles : int
        CLAHE tiles per side.
    min_face : float
        Smallest usable face: eye-centre distance times 2.5, in source pixels
        (:data:`~robocodraw.face.structure.MIN_FACE_PX`).
    """

    size: int = 256
    eye_left: tuple[float, float] = AVATAR_EYE_LEFT
    eye_right: tuple[float, float] = AVATAR_EYE_RIGHT
    nose: tuple[float, float] = AVATAR_NOSE
    mouth: tuple[float, float] = AVATAR_MOUTH
    nose_weight: float = 0.5
    mouth_weight: float = 0.1
    remove_background: bool = True
    clahe_clip: float = 1.5
    clahe_tiles: int = 8
    min_face: float = MIN_FACE_PX


@dataclass(frozen=True)
class FaceLandmarks:
    """Landmarks of one face, in source pixels.

    Attributes
    ----------
    box : tuple of int
        Detector box (x, y, w, h).
    eyes : ndarray of float, shape (2, 2)
        Eye centres (x, y), left then right as seen in the image.
    nose : ndarray of float, shape (2,)
        Base of the nose (x, y).
    mouth : ndarray of float, shape (2,)
        Centre of the mouth (x, y).
    mesh : FaceMesh
        All 468 landmarks.
    faces : int
        Faces in the photo (the largest is this one).
    """

    box: tuple[int, int, int, int]
    eyes: np.ndarray
    nose: np.ndarray
    mouth: np.ndarray
    mesh: FaceMesh
    faces: int = 1


@dataclass(frozen=True)
class AlignedFace:
    """An aligned face frame.

    Attributes
    ----------
    image : ndarray of uint8, shape (size, size)
        Aligned, grayscale, contrast-normalised frame (background white if removed).
    box : tuple of int
        Face box (x, y, w, h) in the aligned frame (from the landmarks).
    source_box : tuple of int
        Detector box (x, y, w, h) in the source image.
    matrix : ndarray of float, shape (2, 3)
        The similarity transform from source pixels to frame pixels.
    landmarks : FaceLandmarks
        The landmarks it was fitted to, in source pixels.
    mesh : FaceMesh
        The 468 landmarks in the aligned frame.
    person : ndarray of float32, shape (size, size)
        Probability of the person (face, hair, body) at each pixel of the frame.
    inside : ndarray of bool, shape (size, size)
        Where the frame shows the photo (False on the padding beyond its edges).
    photo_size : tuple of int
        (width, height) of the source photo.
    """

    image: np.ndarray
    box: tuple[int, int, int, int]
    source_box: tuple[int, int, int, int]
    matrix: np.ndarray
    landmarks: FaceLandmarks
    mesh: FaceMesh
    person: np.ndarray
    inside: np.ndarray
    photo_size: tuple[int, int]

    def to_frame(self, points: np.ndarray) -> np.ndarray:
        """Map source-pixel points (N, 2) into the aligned frame."""
        return _apply(self.matrix, points)

    def save(self, out_dir: str | os.PathLike) -> Path:
        """Write ``face.png`` (the frame), ``person.png`` (the silhouette) and ``face.json`` (the rest) into a folder."""
        from robocodraw.files import write_json
        from robocodraw.images import save_gray

        out = Path(out_dir)
        save_gray(out / "face.png", self.image)
        save_gray(out / "person.png", self.person)
        record = {
            "matrix": np.round(self.matrix, 9).tolist(),
            "box": list(self.box),
            "source_box": list(self.source_box),
            "faces": self.landmarks.faces,
            "photo_size": [int(v) for v in self.photo_size],
            "presence": round(self.mesh.presence, 4),
            "mesh": np.round(self.mesh.points, 3).tolist(),
        }
        return write_json(out / "face.json", record)

    @classmethod
    def load(cls, out_dir: str | os.PathLike) -> AlignedFace:
        """Read what :meth:`save` wrote; a damaged or hand-edited file gives one :class:`RobocodrawError` line."""
        from robocodraw.files import read_json
        from robocodraw.images import load_gray

        out = Path(out_dir)
        record = read_json(out / "face.json", "aligned-face file")
        try:
            matrix = np.array(record["matrix"], np.float64).reshape(2, 3)
            points = np.array(record["mesh"], np.float64).reshape(468, 3)
            width, height = (int(v) for v in record["photo_size"])
            box = tuple(int(v) for v in record["box"])
            source_box = tuple(int(v) for v in record["source_box"])
            faces, presence = int(record["faces"]), float(record["presence"])
        except (KeyError, TypeError, ValueError):
            raise RobocodrawError(f"{out / 'face.json'} is damaged: start again with `resume=False`") from None
        if not (np.isfinite(matrix).all() and np.isfinite(points).all()) or min(width, height) < 1:
            raise RobocodrawError(f"{out / 'face.json'} holds non-finite numbers: start again with `resume=False`")
        image = load_gray(out / "face.png")
        person = load_gray(out / "person.png").astype(np.float32) / 255.0
        if person.shape != image.shape:
            raise RobocodrawError(f"{out / 'person.png'} does not match face.png: start again with `resume=False`")
        mesh = FaceMesh(points, presence)
        inverse = cv2.invertAffineTransform(matrix)
        source_mesh = mesh.transformed(inverse)
        landmarks = FaceLandmarks(source_box, source_mesh.eye_centres(), source_mesh.points[2, :2], _mouth(source_mesh), source_mesh, faces)
        return cls(image, box, source_box, matrix, landmarks, mesh, person, _inside(matrix, (height, width), image.shape[0]), (width, height))


def _apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (N, 2) through a 2x3 affine matrix."""
    points = np.asarray(points, np.float64).reshape(-1, 2)
    return points @ matrix[:, :2].T + matrix[:, 2]


def detect_landmarks(image: np.ndarray, min_face: float = MIN_FACE_PX) -> FaceLandmarks:
    """Find the largest frontal face in a photo and its landmarks.

    Parameters
    ----------
    image : ndarray of uint8, shape (H, W) or (H, W, 3)
        Grayscale or RGB photo.
    min_face : float
        Faces smaller than this (2.5 eye distances, source pixels) are refused.

    Returns
    -------
    FaceLandmarks

    Raises
    ------
    NoFaceError
        No face found, or the largest one is too small, turned to a profile or cut by the edge.
    """
    from robocodraw.face.structure import FaceCheck, find_face

    detection, mesh, faces = find_face(as_rgb(image), FaceCheck(min_face=float(min_face)))
    x0, y0, x1, y1 = detection.box
    box = (round(x0), round(y0), round(x1 - x0), round(y1 - y0))
    return FaceLandmarks(box=box, eyes=mesh.eye_centres(), nose=mesh.points[2, :2].copy(), mouth=_mouth(mesh), mesh=mesh, faces=faces)


def _mouth(mesh: FaceMesh) -> np.ndarray:
    """Centre of the mouth: the mean of the lips' inner edges."""
    from robocodraw.face.mesh import LIPS_INNER_LOWER, LIPS_INNER_UPPER

    return np.vstack([mesh.part(LIPS_INNER_UPPER), mesh.part(LIPS_INNER_LOWER)]).mean(axis=0)


def _inside(matrix: np.ndarray, photo_shape: tuple[int, int], size: int) -> np.ndarray:
    """Where the aligned frame shows the photo (True) rather than the padding beyond its edges."""
    return cv2.warpAffine(np.ones(photo_shape, np.uint8), matrix, (size, size), flags=cv2.INTER_NEAREST) > 0


def similarity_transform(source: np.ndarray, target: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Weighted least-squares similarity (Umeyama) taking ``source`` points onto ``target``.

    Parameters
    ----------
    source, target : ndarray, shape (N, 2)
    weights : ndarray, shape (N,)

    Returns
    -------
    ndarray, shape (2, 3)
        ``[s R | t]`` with ``target ≈ s R source + t``.
    """
    w = np.asarray(weights, np.float64) / np.sum(weights)
    mu_s, mu_t = w @ source, w @ target
    a, b = source - mu_s, target - mu_t
    cov = (b * w[:, None]).T @ a
    u, d, vt = np.linalg.svd(cov)
    sign = np.diag([1.0, np.sign(np.linalg.det(u @ vt))])
    rotation = u @ sign @ vt
    scale = float(np.trace(np.diag(d) @ sign) / np.sum(w * np.sum(a * a, axis=1)))
    matrix = np.empty((2, 3))
    matrix[:, :2] = scale * rotation
    matrix[:, 2] = mu_t - scale * rotation @ mu_s
    return matrix


def align_face(image: np.ndarray, *, config: AlignConfig = AlignConfig()) -> AlignedFace:
    """Detect the largest face and bring its eyes and nose onto the avatar positions.

    Parameters
    ----------
    image : ndarray of uint8, shape (H, W) or (H, W, 3), or path-like
        Grayscale or RGB photo, or its image file.
    config : AlignConfig

    Returns
    -------
    AlignedFace

    Raises
    ------
    RobocodrawError
        No face, a face too small, or an image that is not 8-bit gray/RGB.
    """
    rgb = as_rgb(image)
    marks = detect_landmarks(rgb, config.min_face)
    size = config.size
    target = np.array([config.eye_left, config.eye_right, config.nose, config.mouth], np.float64) * size
    source = np.vstack([marks.eyes, marks.nose[None], marks.mouth[None]])
    matrix = similarity_transform(source, target, np.array([1.0, 1.0, config.nose_weight, config.mouth_weight]))
    scale = float(np.hypot(*matrix[:, 0]))
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
    white = (255, 255, 255)
    frame = cv2.warpAffine(rgb, matrix, (size, size), flags=interp, borderMode=cv2.BORDER_CONSTANT, borderValue=white)
    inside = _inside(matrix, rgb.shape[:2], size)
    eyes = _apply(matrix, marks.eyes)
    distance = float(np.linalg.norm(eyes[1] - eyes[0]))
    # a box like a face detector's: 2.7 eye distances wide, the eyes 0.39 of it below its top
    width = round(2.7 * distance)
    centre_x, eye_y = eyes.mean(axis=0)
    box = (round(centre_x - width / 2), round(eye_y - 0.39 * width), width, width)
    person = _person(frame, inside)
    foreground = person if config.remove_background else None
    return AlignedFace(_normalise(frame, foreground, config), box, marks.box, matrix, marks, marks.mesh.transformed(matrix), person, inside,
                       (rgb.shape[1], rgb.shape[0]))


def prepare_unaligned(image: np.ndarray, config: AlignConfig = AlignConfig()) -> np.ndarray:
    """The ``--no-align`` path: centre-crop to a square, resize to the frame, gray + CLAHE.

    Parameters
    ----------
    image : ndarray of uint8, shape (H, W) or (H, W, 3)
    config : AlignConfig
        Only ``size`` and the CLAHE settings are used.

    Returns
    -------
    ndarray of uint8, shape (size, size)
    """
    rgb = as_rgb(image)
    height, width = rgb.shape[:2]
    side = min(height, width)
    top, left = (height - side) // 2, (width - side) // 2
    square = rgb[top : top + side, left : left + side]
    interp = cv2.INTER_AREA if side > config.size else cv2.INTER_LINEAR
    frame = cv2.resize(square, (config.size, config.size), interpolation=interp)
    return _normalise(frame, None, config)


def facial_crop(frame: np.ndarray) -> np.ndarray:
    """The fixed-position facial area of an aligned frame (photo or avatar), not resized.

    Parameters
    ----------
    frame : ndarray, shape (S, S) or (..., S, S)

    Returns
    -------
    ndarray
        The crop ``FACE_AREA`` of the last two axes.
    """
    side = frame.shape[-1]
    x0, y0, x1, y1 = (round(v * side) for v in FACE_AREA)
    return frame[..., y0:y1, x0:x1]




def _person(frame: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """The person's silhouette in the aligned frame: the segmentation's largest region, softened at its edge."""
    from robocodraw.face.segmentation import person_mask

    fg = ((person_mask(frame) > 0.5) & inside).astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(fg)
    if count > 2:
        fg = (labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))).astype(np.uint8)
    fg = cv2.morphologyEx(fg, cv2.MORPH_CLOSE, np.ones((7, 7), np.uint8))
    return cv2.GaussianBlur(fg.astype(np.float32), (5, 5), 0)


def _normalise(frame: np.ndarray, foreground: np.ndarray | None, config: AlignConfig) -> np.ndarray:
    gray = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
    if config.clahe_clip > 0:
        clahe = cv2.createCLAHE(clipLimit=config.clahe_clip, tileGridSize=(config.clahe_tiles, config.clahe_tiles))
        gray = clahe.apply(gray)
    values = gray if foreground is None else gray[foreground > 0.5]
    if values.size:
        # median brightness into [135, 150], as the reference preprocessing does
        median = float(np.median(values))
        shift = np.clip(median, 135.0, 150.0) - median
        gray = np.clip(gray.astype(np.float32) + shift, 0, 255)
    gray = gray.astype(np.float32)
    if foreground is not None:
        gray = foreground * gray + (1.0 - foreground) * 255.0
    return np.clip(np.rint(gray), 0, 255).astype(np.uint8)
