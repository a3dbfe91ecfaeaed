"""Photo -> avatar with a trained generator: loading, exporting and running models."""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.face.align import FACE_AREA
from robocodraw.runtime import onnx_session, run_session
from robocodraw.style.model_files import ONNX_FILES, WEIGHT_FILES, AvatarModel, model_info, network_config


@dataclass
class OnnxGenerator:
    """A generator exported to ONNX, run by ONNX Runtime (:mod:`robocodraw.runtime`): no torch needed.

    Attributes
    ----------
    session : onnxruntime.InferenceSession
    """

    session: Any

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Images ``(N, 1, S, S)`` in [-1, 1] (float32) -> avatars, the same."""
        return np.concatenate([run_session(self.session, x[i : i + 1])[0] for i in range(len(x))])


def load_generator(path: str | os.PathLike, direction: str = "xy") -> AvatarModel:
    """Load G_XY (photo -> avatar, ``direction="xy"``) or G_YX from a model or run folder.

    An exported model folder's ONNX file (``g_xy.onnx``) runs on ONNX Runtime, without torch; a
    folder without one (a training run, or a model exported before the ONNX files) is loaded
    with PyTorch when it is installed (``robocodraw[train]``,
    :func:`robocodraw.style.torch_generator.load_torch_generator`).

    Parameters
    ----------
    path : path-like
        An exported model folder (``model.json`` + ``g_xy.onnx``) or a training run folder.
    direction : {"xy", "yx"}

    Returns
    -------
    AvatarModel

    Raises
    ------
    RobocodrawError
        Missing, corrupt or mismatched files, or a folder without its ONNX file and no torch
        (the message names the file and how to export it).
    """
    if direction not in WEIGHT_FILES:
        raise ValueError(f"direction must be 'xy' or 'yx', got {direction!r}")
    folder = Path(path)
    info, kind = model_info(folder)
    _, size = network_config(info, folder)
    onnx_path = folder / ONNX_FILES[direction]
    export_hint = f"export it with `robocodraw export-model {folder}` (needs pip install 'robocodraw[train]')"
    if kind == "model" and onnx_path.exists():
        session = onnx_session(onnx_path.resolve(), export_hint)
        shape = session.get_inputs()[0].shape
        if list(shape) != [1, 1, size, size]:
            raise RobocodrawError(f"{onnx_path} takes input {shape}, but {folder / 'model.json'} says 1 gray channel of "
                                  f"{size}²; {export_hint}")
        return AvatarModel(OnnxGenerator(session), size, info, onnx_path)
    try:
        from robocodraw.style.torch_generator import load_torch_generator
    except ImportError:
        raise RobocodrawError(f"{onnx_path} is missing and torch is not installed; {export_hint}") from None
    return load_torch_generator(folder, direction)


def default_model_dir() -> Path:
    """Folder of the model shipped in the package."""
    return Path(str(resources.files("robocodraw") / "data" / "models" / "avatargan"))


@lru_cache(maxsize=1)
def load_default_model() -> AvatarModel:
    """The shipped AvatarGAN G_XY, loaded once per process."""
    return load_generator(default_model_dir())


@dataclass(frozen=True)
class AvatarPostProcessing:
    """What :func:`photo_to_avatar` does around and after the generator (the defaults: everything).

    Attributes
    ----------
    facial_detail : bool
        Two-stream inference: also translate the fixed facial area on its own, at the network's
        full resolution (as the facial stream was trained), and blend it into the whole-frame
        avatar with a feathered edge. The face then gets about twice the detail. Off: one pass
        over the whole frame (the paper's inference).
    auto_levels : bool
        Stretch the tones so that the darkest 1 % of the avatar becomes near-black (30) while
        white stays white (:func:`stretch_levels`): the bold contrast of the Avataaars art, which
        the generator's output lacks.
    flatten : bool
        Smooth the hair, clothes and background outside the facial area with an edge-preserving
        filter (:func:`flatten_surroundings`): flat regions with crisp edges, as in the Avataaars
        art, instead of the generator's photographic texture (which the line stage would trace
        as many short strokes).
    sharpen : float
        Unsharp-mask amount of the upscaling from the network's size (:func:`upscale_sharp`),
        between 0 and 5.
    flatten_face_skin : bool
        Also smooth the forehead, cheeks and chin gently (:func:`flatten_skin`): the flat skin of
        the Avataaars art, without the stray lines the generator's skin texture gives.

    Raises
    ------
    RobocodrawError
        ``sharpen`` outside [0, 5] or not finite.
    """

    facial_detail: bool = True
    auto_levels: bool = True
    flatten: bool = True
    sharpen: float = 0.8
    flatten_face_skin: bool = True

    def __post_init__(self) -> None:
        if not (np.isfinite(self.sharpen) and 0 <= self.sharpen <= 5):
            raise RobocodrawError(f"sharpen must be between 0 and 5, got {self.sharpen}")


def photo_to_avatar(
    gray_aligned: np.ndarray,
    model: AvatarModel | None = None,
    *,
    post: AvatarPostProcessing | None = None,
) -> np.ndarray:
    """Translate an aligned grayscale face frame into an avatar.

    Parameters
    ----------
    gray_aligned : ndarray of uint8, shape (S, S)
        The frame of :func:`robocodraw.face.align_face` (or any square gray image).
    model : AvatarModel, optional
        A generator from :func:`load_generator` (default: the shipped model).
    post : AvatarPostProcessing, optional
        The facial-area pass, levels, flattening and sharpening (default: ``AvatarPostProcessing()``,
        all of them).

    Returns
    -------
    ndarray of uint8, shape (S, S)
        The avatar at the input's size.
    """
    image = np.asarray(gray_aligned)
    if image.dtype != np.uint8 or image.ndim != 2 or image.shape[0] != image.shape[1]:
        raise RobocodrawError(f"expected a square 8-bit gray frame, got {image.dtype} {image.shape}")
    if post is None:
        post = AvatarPostProcessing()
    if model is None:
        model = load_default_model()
    side = image.shape[0]
    avatar = _translate(image, model, side, post.sharpen)
    if post.facial_detail:
        x0, y0, x1, y1 = (round(v * side) for v in FACE_AREA)
        face = _translate(image[y0:y1, x0:x1], model, x1 - x0, post.sharpen)
        avatar = _blend_face(avatar, face, (x0, y0, x1, y1))
    avatar = stretch_levels(avatar) if post.auto_levels else avatar
    avatar = flatten_surroundings(avatar) if post.flatten else avatar
    return flatten_skin(avatar) if post.flatten_face_skin else avatar


#: Skin areas of the Avataaars face, as fractions (x0, y0, x1, y1) of the aligned frame: the forehead
#: under the fringe, both cheeks (clear of the face outline) and the chin above the jaw line. They
#: are flat in every render (the share of strong gradients there, over 100 renders of
#: ``make-avatars --seed 7``, is near zero) and hold the generator's photographic texture. The
#: cheeks stop 6 px short of the nose (wider ones lost nose lines on other photos).
AVATAR_SKIN_AREAS = (
    (84 / 256, 50 / 256, 172 / 256, 84 / 256),
    (84 / 256, 112 / 256, 106 / 256, 150 / 256),
    (150 / 256, 112 / 256, 172 / 256, 150 / 256),
    (100 / 256, 150 / 256, 156 / 256, 168 / 256),
)


def _smooth_where(image: np.ndarray, weight: np.ndarray, passes: int, sigma_color: float, scale: float) -> np.ndarray:
    """``image`` blended with its ``passes``-times bilateral-filtered self (9 px and space σ 5 px,
    times ``scale``: the frame's side / 256), by ``weight`` (1: smoothed)."""
    smooth = image
    for _ in range(passes):
        smooth = cv2.bilateralFilter(smooth, max(3, round(9 * scale)) | 1, sigma_color, 5 * scale)
    out = (1.0 - weight) * image.astype(np.float32) + weight * smooth.astype(np.float32)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def flatten_surroundings(image: np.ndarray, passes: int = 2, sigma_color: float = 25.0) -> np.ndarray:
    """Edge-preserving smoothing of everything outside the facial area of an aligned frame.

    Two bilateral passes (9 px, colour σ ``sigma_color``, space σ 5 px at 256²) flatten texture
    while keeping the edges between regions; the facial area (:data:`FACE_AREA`, grown by 8 px
    and by 20 px below the chin, faded over σ 8 px) is left as it is, since its faint outlines
    (jaw, nose) would be smoothed away. Chosen by the portrait evaluation
    (benchmarks/portrait_lines.py).

    Parameters
    ----------
    image : ndarray of uint8, shape (S, S)
    passes : int
    sigma_color : float
        Grey-level differences well below this are smoothed, larger ones kept as edges.

    Returns
    -------
    ndarray of uint8, shape (S, S)
    """
    side = image.shape[0]
    scale = side / 256.0
    x0, y0, x1, y1 = (v * side for v in FACE_AREA)
    grow, below = 8 * scale, 20 * scale
    face = np.zeros(image.shape, np.float32)
    face[max(0, round(y0 - grow)) : round(y1 + below), max(0, round(x0 - grow)) : round(x1 + grow)] = 1.0
    return _smooth_where(image, 1.0 - cv2.GaussianBlur(face, (0, 0), 8 * scale), passes, sigma_color, scale)


def flatten_skin(image: np.ndarray, passes: int = 3, sigma_color: float = 10.0) -> np.ndarray:
    """Gentle edge-preserving smoothing of the skin areas (:data:`AVATAR_SKIN_AREAS`) of an aligned frame.

    The faint texture that the generator leaves on the forehead, cheeks and chin, which the line
    stage would draw as stray lines near the brows and the jaw, is smoothed (three bilateral
    passes, colour σ ``sigma_color``); the eyes, brows, nose, mouth and the face outline lie
    outside these areas, and stronger edges inside them are kept. Chosen by the portrait
    evaluation (benchmarks/portrait_lines.py, the avatar-finishing table).

    Parameters
    ----------
    image : ndarray of uint8, shape (S, S)
    passes : int
    sigma_color : float

    Returns
    -------
    ndarray of uint8, shape (S, S)
    """
    side = image.shape[0]
    scale = side / 256.0
    boxes = np.rint(np.asarray(AVATAR_SKIN_AREAS) * side).astype(int)
    margin = round(16 * scale)  # beyond 4 sigma of the fade: the weight is nil outside the crop
    x0, y0 = np.maximum(boxes[:, :2].min(axis=0) - margin, 0)
    x1, y1 = np.minimum(boxes[:, 2:].max(axis=0) + margin, side)
    skin = np.zeros((y1 - y0, x1 - x0), np.float32)
    for bx0, by0, bx1, by1 in boxes:
        skin[by0 - y0 : by1 - y0, bx0 - x0 : bx1 - x0] = 1.0
    out = image.copy()
    fade = cv2.GaussianBlur(skin, (0, 0), 4 * scale)
    out[y0:y1, x0:x1] = _smooth_where(image[y0:y1, x0:x1], fade, passes, sigma_color, scale)
    return out


def stretch_levels(image: np.ndarray, percentile: float = 1.0, black: float = 30.0) -> np.ndarray:
    """Linear tone stretch that keeps white and maps the ``percentile``-th darkest level to ``black``.

    Parameters
    ----------
    image : ndarray of uint8
    percentile : float
        Which dark level becomes ``black`` (darker pixels clip to 0 where they fall below).
    black : float
        Its new grey level.

    Returns
    -------
    ndarray of uint8
        ``image`` unchanged when it is already that dark, or nearly white everywhere.
    """
    level = float(np.percentile(image, percentile))
    if level <= black or level >= 250.0:
        return image
    out = 255.0 - (255.0 - image.astype(np.float32)) * (255.0 - black) / (255.0 - level)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def _translate(image: np.ndarray, model: AvatarModel, out_side: int, sharpen: float) -> np.ndarray:
    """One generator pass: a square gray image at any size -> the avatar at ``out_side``."""
    n = model.size
    small = image if image.shape[0] == n else cv2.resize(
        image, (n, n), interpolation=cv2.INTER_AREA if image.shape[0] > n else cv2.INTER_CUBIC
    )
    x = (small.astype(np.float32) / np.float32(127.5) - np.float32(1.0))[None, None]
    y = np.asarray(model.generator(x), np.float32)[0, 0]
    avatar = (np.clip(y, -1.0, 1.0) + np.float32(1.0)) * np.float32(127.5)  # rounded once, at the end
    if out_side > n:
        return upscale_sharp(avatar, out_side, sharpen)
    if out_side < n:
        avatar = cv2.resize(avatar, (out_side, out_side), interpolation=cv2.INTER_AREA)
    return np.clip(np.rint(avatar), 0, 255).astype(np.uint8)


def _blend_face(avatar: np.ndarray, face: np.ndarray, area: tuple[int, int, int, int], feather: int = 14) -> np.ndarray:
    """Paste the facial-area avatar into the whole one: its detail, the whole one's broad tones
    (Gaussian σ 12 px), fading over ``feather`` pixels at its edge."""
    x0, y0, x1, y1 = area
    side = avatar.shape[0]
    # keep the face's detail but take the broad tones from the whole avatar, so that no edge
    # appears where the two meet
    whole = avatar.astype(np.float32)
    face = face.astype(np.float32)
    face = face + cv2.GaussianBlur(whole[y0:y1, x0:x1], (0, 0), 12.0) - cv2.GaussianBlur(face, (0, 0), 12.0)
    mask = np.zeros((side, side), np.float32)
    mask[y0 + feather : y1 - feather, x0 + feather : x1 - feather] = 1.0
    mask = cv2.GaussianBlur(mask, (0, 0), feather / 2.5)
    pasted = whole.copy()
    pasted[y0:y1, x0:x1] = face
    out = mask * pasted + (1.0 - mask) * whole
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def upscale_sharp(image: np.ndarray, side: int, amount: float = 0.8, sigma: float = 1.0) -> np.ndarray:
    """Lanczos upscaling followed by a mild unsharp mask, for flat cartoon images.

    A network run at 128² loses edge sharpness that plain interpolation cannot bring back: real
    Avataaars renders taken down to 128² and back up with Lanczos interpolation alone keep 0.79×
    of their 99th-percentile gradient, with this (amount 0.8) 0.92×. The amount 0.8 was chosen by
    the portrait evaluation (benchmarks/portrait_lines.py) over 0.5 and 1.0.

    Parameters
    ----------
    image : ndarray of uint8 or float32 (0–255), shape (s, s)
    side : int
        Output side (larger than ``s``).
    amount, sigma : float
        Unsharp-mask strength and Gaussian σ in output pixels.

    Returns
    -------
    ndarray of uint8, shape (side, side)
    """
    up = cv2.resize(np.asarray(image, np.float32), (side, side), interpolation=cv2.INTER_LANCZOS4)
    sharp = up + amount * (up - cv2.GaussianBlur(up, (0, 0), sigma))
    return np.clip(np.rint(sharp), 0, 255).astype(np.uint8)


def model_summary(model: AvatarModel) -> str:
    """One line: preset sizes, steps and source."""
    c = model.info["config"]
    stream = "AvatarGAN" if c.get("facial_stream", True) else "CycleGAN"
    steps = model.info.get("steps", model.info.get("step"))
    return f"{stream} {c['size']}px ngf {c['ngf']} {c['n_blocks']} blocks, {steps} steps ({model.source.parent.name}/{model.source.name})"


__all__ = [
    "AvatarModel",
    "AvatarPostProcessing",
    "OnnxGenerator",
    "default_model_dir",
    "flatten_skin",
    "flatten_surroundings",
    "load_default_model",
    "load_generator",
    "model_summary",
    "network_config",
    "photo_to_avatar",
    "stretch_levels",
    "upscale_sharp",
]
