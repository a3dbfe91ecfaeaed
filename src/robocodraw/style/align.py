"""Face alignment: one preprocessing for AvatarGAN training and inference.

The largest face is found with dlib's HOG detector and its 5-point landmark model (eye corners
and the base of the nose; both ship in ``dlib-bin`` + ``face_recognition_models`` and may be used
commercially). A similarity transform (rotation, uniform scale, shift) maps the eye centres and
the nose base onto where the Avataaars eyes and nose sit in the 256² avatar frame (measured on
renders), so that a photo and an avatar share one geometry. The background is optionally replaced
by white with GrabCut seeded by the face, and the result is converted to grayscale with CLAHE
contrast normalisation. The facial area is a fixed-position crop of that frame
(:func:`facial_crop`).
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np

from robocodraw.errors import NoFaceError, RobocodrawError

#: Facial area as fractions (x0, y0, x1, y1) of the aligned frame: forehead to chin, cheek to
#: cheek, for photos and for the rendered avatars alike.
FACE_AREA = (0.28125, 0.21875, 0.71875, 0.65625)

#: Where the Avataaars features sit in the frame, as fractions of its side, measured on
#: py-avataaars renders at 256² (default eyes: centres (104, 102) and (153, 102); nose base
#: (128.4, 125); mouth centre (128.4, 140)).
AVATAR_EYE_LEFT = (104.0 / 256, 102.0 / 256)
AVATAR_EYE_RIGHT = (153.0 / 256, 102.0 / 256)
AVATAR_NOSE = (128.4 / 256, 125.0 / 256)


@dataclass(frozen=True)
class AlignConfig:
    """Where the face goes in the aligned frame and how the frame is cleaned.

    Attributes
    ----------
    size : int
        Side of the square output frame in pixels.
    eye_left, eye_right, nose : tuple of float
        Targets (x, y), as fractions of the frame, of the left and right eye centres (as seen in
        the image) and of the nose base: the Avataaars positions by default.
    nose_weight : float
        Weight of the nose against each eye in the least-squares fit of the similarity
        (a real face's nose sits lower, relative to its eyes, than a cartoon's).
    remove_background : bool
        Replace the background by white with GrabCut seeded by the face.
    clahe_clip : float
        CLAHE clip limit (contrast normalisation); 0 disables CLAHE.
    clahe_tiles : int
        CLAHE tiles per side.
    min_face : int
        Smallest usable face: eye-centre distance times 2.5, in source pixels.
    """

    size: int = 256
    eye_left: tuple[float, float] = AVATAR_EYE_LEFT
    eye_right: tuple[float, float] = AVATAR_EYE_RIGHT
    nose: tuple[float, float] = AVATAR_NOSE
    nose_weight: float = 0.5
    remove_background: bool = True
    clahe_clip: float = 1.5
    clahe_tiles: int = 8
    min_face: int = 48


@dataclass(frozen=True)
class FaceLandmarks:
    """Five-point landmarks of one face, in source pixels.

    Attributes
    ----------
    box : tuple of int
        Detector box (x, y, w, h).
    eyes : ndarray of float, shape (2, 2)
        Eye centres (x, y), left then right as seen in the image.
    nose : ndarray of float, shape (2,)
        Base of the nose (x, y).
    """

    box: tuple[int, int, int, int]
    eyes: np.ndarray
    nose: np.ndarray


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
    """

    image: np.ndarray
    box: tuple[int, int, int, int]
    source_box: tuple[int, int, int, int]
    matrix: np.ndarray
    landmarks: FaceLandmarks

    def to_frame(self, points: np.ndarray) -> np.ndarray:
        """Map source-pixel points (N, 2) into the aligned frame."""
        return _apply(self.matrix, points)


def _apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (N, 2) through a 2x3 affine matrix."""
    points = np.asarray(points, np.float64).reshape(-1, 2)
    return points @ matrix[:, :2].T + matrix[:, 2]


def model_file(name: str) -> Path:
    """Path of a model file shipped in the ``face_recognition_models`` package.

    Its ``__init__`` needs ``pkg_resources`` (absent from recent setuptools), so the package is
    located without importing it.
    """
    spec = importlib.util.find_spec("face_recognition_models")
    if spec is None or spec.origin is None:
        raise RobocodrawError("the face landmark models are missing; pip install face_recognition_models")
    path = Path(spec.origin).parent / "models" / name
    if not path.is_file():
        raise RobocodrawError(f"face landmark model {name} is missing from {path.parent}; reinstall face_recognition_models")
    return path


@lru_cache(maxsize=1)
def _detector_and_predictor():
    try:
        import dlib
    except ImportError:
        raise RobocodrawError("dlib is missing; pip install dlib-bin") from None
    return dlib.get_frontal_face_detector(), dlib.shape_predictor(str(model_file("shape_predictor_5_face_landmarks.dat")))


def detect_landmarks(gray: np.ndarray, min_face: int = 48) -> FaceLandmarks:
    """Find the largest frontal face in a grayscale image and its five landmarks.

    Parameters
    ----------
    gray : ndarray of uint8, shape (H, W)
    min_face : int
        Faces smaller than this (2.5 eye distances, source pixels) are refused.

    Returns
    -------
    FaceLandmarks

    Raises
    ------
    RobocodrawError
        No face found, or the largest face is smaller than ``min_face``.
    """
    import dlib

    detector, predictor = _detector_and_predictor()
    gray = np.ascontiguousarray(gray)
    height, width = gray.shape
    scale = min(1.0, 800.0 / max(height, width))
    small = cv2.resize(gray, (round(width * scale), round(height * scale)), interpolation=cv2.INTER_AREA) if scale < 1 else gray
    faces = list(detector(small, 0))
    if not faces:  # small faces and low-contrast photos: upsample once, equalise
        faces = list(detector(small, 1)) or list(detector(cv2.equalizeHist(small), 1))
    if not faces:
        raise NoFaceError("no face found in the photo; use a frontal, well-lit portrait or pass --no-align")
    face = max(faces, key=lambda r: r.width() * r.height())
    rect = dlib.rectangle(
        round(face.left() / scale), round(face.top() / scale), round(face.right() / scale), round(face.bottom() / scale)
    )
    shape = predictor(gray, rect)
    points = np.array([[p.x, p.y] for p in shape.parts()], np.float64)
    eyes = np.stack([points[0:2].mean(axis=0), points[2:4].mean(axis=0)])
    eyes = eyes[np.argsort(eyes[:, 0])]
    box = (rect.left(), rect.top(), rect.width(), rect.height())
    size = 2.5 * float(np.linalg.norm(eyes[1] - eyes[0]))
    if size < min_face:
        raise NoFaceError(f"the face is too small to use ({size:.0f} px wide, need {min_face}); use a closer or larger photo")
    return FaceLandmarks(box=box, eyes=eyes, nose=points[4])


def detect_face(gray: np.ndarray, min_face: int = 48) -> tuple[int, int, int, int]:
    """Box (x, y, w, h) of the largest frontal face (see :func:`detect_landmarks`)."""
    return detect_landmarks(gray, min_face).box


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


def align_face(image: np.ndarray, config: AlignConfig = AlignConfig()) -> AlignedFace:
    """Detect the largest face and bring its eyes and nose onto the avatar positions.

    Parameters
    ----------
    image : ndarray of uint8, shape (H, W) or (H, W, 3)
        Grayscale or RGB photo.
    config : AlignConfig

    Returns
    -------
    AlignedFace

    Raises
    ------
    RobocodrawError
        No face, a face too small, or an image that is not 8-bit gray/RGB.
    """
    rgb = _as_rgb(image)
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    marks = detect_landmarks(gray, config.min_face)
    size = config.size
    target = np.array([config.eye_left, config.eye_right, config.nose], np.float64) * size
    source = np.vstack([marks.eyes, marks.nose[None]])
    matrix = similarity_transform(source, target, np.array([1.0, 1.0, config.nose_weight]))
    scale = float(np.hypot(*matrix[:, 0]))
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
    white = (255, 255, 255)
    frame = cv2.warpAffine(rgb, matrix, (size, size), flags=interp, borderMode=cv2.BORDER_CONSTANT, borderValue=white)
    inside = cv2.warpAffine(np.ones(gray.shape, np.uint8), matrix, (size, size), flags=cv2.INTER_NEAREST) > 0
    eyes = _apply(matrix, marks.eyes)
    distance = float(np.linalg.norm(eyes[1] - eyes[0]))
    # a box like a face detector's: 2.7 eye distances wide, the eyes 0.39 of it below its top
    width = round(2.7 * distance)
    centre_x, eye_y = eyes.mean(axis=0)
    box = (round(centre_x - width / 2), round(eye_y - 0.39 * width), width, width)
    foreground = _foreground(frame, box, inside) if config.remove_background else None
    return AlignedFace(_normalise(frame, foreground, config), box, marks.box, matrix, marks)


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
    rgb = _as_rgb(image)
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


def _as_rgb(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.dtype != np.uint8:
        raise RobocodrawError(f"expected an 8-bit image, got dtype {image.dtype}")
    if image.ndim == 2:
        return cv2.cvtColor(image, cv2.COLOR_GRAY2RGB)
    if image.ndim == 3 and image.shape[2] == 3:
        return np.ascontiguousarray(image)
    raise RobocodrawError(f"expected a gray (H, W) or RGB (H, W, 3) image, got shape {image.shape}")


def _foreground(frame: np.ndarray, box: tuple[int, int, int, int], inside: np.ndarray) -> np.ndarray:
    """GrabCut person mask seeded by the face box.

    The inner face is sure foreground; head, hair and body regions are probable foreground;
    the frame's top and side borders, the upper corners beside the head and everything outside
    the source image are sure background.
    """
    size = frame.shape[0]
    x, y, w, h = box
    mask = np.full((size, size), cv2.GC_PR_BGD, np.uint8)
    head_x0, head_x1 = max(0, x - w // 2), min(size, x + w + w // 2)
    mask[max(0, y - int(0.8 * h)) : y + int(1.3 * h), head_x0:head_x1] = cv2.GC_PR_FGD
    mask[y + int(1.3 * h) :, max(0, x - int(0.9 * w)) : min(size, x + int(1.9 * w))] = cv2.GC_PR_FGD
    inner = w // 5
    mask[y + inner : y + h - inner // 2, x + inner : x + w - inner] = cv2.GC_FGD
    margin = max(2, size // 32)
    mask[:margin, :] = cv2.GC_BGD
    mask[: y + h, :margin] = cv2.GC_BGD
    mask[: y + h, -margin:] = cv2.GC_BGD
    side = int(0.65 * w)
    mask[: y + h // 2, : max(0, x - side)] = cv2.GC_BGD
    mask[: y + h // 2, min(size, x + w + side) :] = cv2.GC_BGD
    mask[~inside] = cv2.GC_BGD
    # the source photo's own top and side edges (a tight crop has its background there)
    ring = inside & ~cv2.erode(inside.astype(np.uint8), np.ones((2 * margin + 1, 2 * margin + 1), np.uint8)).astype(bool)
    ring[y + h :] = False
    mask[ring] = cv2.GC_BGD
    bgd, fgd = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    bgr = cv2.cvtColor(frame, cv2.COLOR_RGB2BGR)
    cv2.setRNGSeed(0)  # GrabCut's k-means initialisation draws from OpenCV's global generator
    cv2.grabCut(bgr, mask, None, bgd, fgd, 4, cv2.GC_INIT_WITH_MASK)
    fg = ((mask == cv2.GC_FGD) | (mask == cv2.GC_PR_FGD)).astype(np.uint8)
    # keep the component holding the face, close small holes, soften the edge
    count, labels = cv2.connectedComponents(fg)
    if count > 2:
        label = labels[y + h // 2, x + w // 2]
        if label > 0:
            fg = (labels == label).astype(np.uint8)
    fg = cv2.morphologyEx(fg, cv2.MORPH_CLOSE, np.ones((7, 7), np.uint8))
    fg = cv2.morphologyEx(fg, cv2.MORPH_OPEN, np.ones((5, 5), np.uint8))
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
