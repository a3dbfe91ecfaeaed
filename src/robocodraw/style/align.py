"""Face alignment: one preprocessing for AvatarGAN training and inference.

A face is found with OpenCV's bundled Haar cascade, the image is scaled and shifted so that
the face box lands at a fixed size and position in a square frame (the position of the face in
the rendered Avataaars), the background is optionally replaced by white with GrabCut seeded by
the face box, and the result is converted to grayscale with CLAHE contrast normalisation.
The facial area is a fixed-position crop of that frame (:func:`facial_crop`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from robocodraw.errors import RobocodrawError

#: Facial area as fractions (x0, y0, x1, y1) of the aligned frame: forehead to chin, cheek to
#: cheek, for photos and for the rendered avatars alike.
FACE_AREA = (0.28125, 0.21875, 0.71875, 0.65625)


@dataclass(frozen=True)
class AlignConfig:
    """Where the face goes in the aligned frame and how the frame is cleaned.

    Attributes
    ----------
    size : int
        Side of the square output frame in pixels.
    face_width : float
        Width of the detected face box as a fraction of the frame.
    face_center : tuple of float
        Centre (x, y) of the face box as fractions of the frame.
    remove_background : bool
        Replace the background by white with GrabCut seeded by the face box.
    clahe_clip : float
        CLAHE clip limit (contrast normalisation); 0 disables CLAHE.
    clahe_tiles : int
        CLAHE tiles per side.
    min_face : int
        Smallest usable face box side in the source image, in pixels.
    """

    size: int = 256
    face_width: float = 0.43
    face_center: tuple[float, float] = (0.5, 0.4375)
    remove_background: bool = True
    clahe_clip: float = 1.5
    clahe_tiles: int = 8
    min_face: int = 48


@dataclass(frozen=True)
class AlignedFace:
    """An aligned face frame.

    Attributes
    ----------
    image : ndarray of uint8, shape (size, size)
        Aligned, grayscale, contrast-normalised frame (background white if removed).
    box : tuple of int
        Face box (x, y, w, h) in the aligned frame.
    source_box : tuple of int
        Face box (x, y, w, h) as detected in the source image.
    """

    image: np.ndarray
    box: tuple[int, int, int, int]
    source_box: tuple[int, int, int, int]


@lru_cache(maxsize=1)
def _cascade() -> cv2.CascadeClassifier:
    path = cv2.data.haarcascades + "haarcascade_frontalface_default.xml"
    cascade = cv2.CascadeClassifier(path)
    if cascade.empty():
        raise RobocodrawError(f"cannot load OpenCV's face detector from {path}; reinstall opencv-python-headless<5")
    return cascade


def detect_face(gray: np.ndarray, min_face: int = 48) -> tuple[int, int, int, int]:
    """Find the largest frontal face in a grayscale image.

    Parameters
    ----------
    gray : ndarray of uint8, shape (H, W)
    min_face : int
        Faces whose box side is smaller than this (source pixels) are refused.

    Returns
    -------
    tuple of int
        Face box (x, y, w, h) in source pixels.

    Raises
    ------
    RobocodrawError
        No face found, or the largest face is smaller than ``min_face``.
    """
    height, width = gray.shape
    scale = min(1.0, 480.0 / max(height, width))
    small = cv2.resize(gray, (round(width * scale), round(height * scale)), interpolation=cv2.INTER_AREA) if scale < 1 else gray
    faces = _cascade().detectMultiScale(small, scaleFactor=1.1, minNeighbors=5, minSize=(20, 20))
    if len(faces) == 0:  # low-contrast photos: try again after histogram equalisation
        faces = _cascade().detectMultiScale(cv2.equalizeHist(small), scaleFactor=1.1, minNeighbors=5, minSize=(20, 20))
    if len(faces) == 0:
        raise RobocodrawError("no face found in the photo; use a frontal, well-lit portrait or pass --no-align")
    x, y, w, h = max(faces, key=lambda f: int(f[2]) * int(f[3]))
    box = tuple(int(round(v / scale)) for v in (x, y, w, h))
    if box[2] < min_face:
        raise RobocodrawError(
            f"the face is too small to use ({box[2]} px wide, need {min_face}); use a closer or larger photo"
        )
    return box  # type: ignore[return-value]


def align_face(image: np.ndarray, config: AlignConfig = AlignConfig()) -> AlignedFace:
    """Detect the largest face and bring it to the fixed size and position of the frame.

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
    x, y, w, h = detect_face(gray, config.min_face)
    size = config.size
    scale = config.face_width * size / w
    cx, cy = x + w / 2.0, y + h / 2.0
    tx = config.face_center[0] * size - scale * cx
    ty = config.face_center[1] * size - scale * cy
    matrix = np.array([[scale, 0.0, tx], [0.0, scale, ty]], dtype=np.float64)
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
    white = (255, 255, 255)
    frame = cv2.warpAffine(rgb, matrix, (size, size), flags=interp, borderMode=cv2.BORDER_CONSTANT, borderValue=white)
    inside = cv2.warpAffine(np.ones(gray.shape, np.uint8), matrix, (size, size), flags=cv2.INTER_NEAREST) > 0
    bw = round(w * scale)
    box = (round(config.face_center[0] * size - bw / 2), round(config.face_center[1] * size - bw / 2), bw, bw)
    foreground = _foreground(frame, box, inside) if config.remove_background else None
    return AlignedFace(_normalise(frame, foreground, config), box, (x, y, w, h))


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
