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
import torch

from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json, write_json
from robocodraw.style import checkpoints as ckpt
from robocodraw.style.align import FACE_AREA
from robocodraw.style.networks import GeneratorConfig, ResnetGenerator, Upsample
from robocodraw.validation import whole_number

MODEL_FORMAT = "robocodraw-avatargan-model-1"
#: Bounds on a model description's network sizes, checked before any network is built.
MAX_MODEL_SIZE = 1024
MAX_NGF = 256
MAX_BLOCKS = 32
#: Generator weights in an exported model folder, by direction.
WEIGHT_FILES = {"xy": "g_xy.safetensors", "yx": "g_yx.safetensors"}


@dataclass
class AvatarModel:
    """A generator ready for inference.

    Attributes
    ----------
    generator : ResnetGenerator
        In eval mode, fp32, on the CPU.
    size : int
        Network input side.
    info : dict
        The model's description (training configuration, steps, test people).
    source : Path
        Where it was loaded from.
    bfloat16 : bool
        The generator's weights were cast to bfloat16 for inference (see :func:`load_generator`).
    """

    generator: ResnetGenerator
    size: int
    info: dict[str, Any]
    source: Path
    bfloat16: bool = False


def native_bfloat16() -> bool:
    """Whether this CPU computes bfloat16 natively (AVX512-BF16 or AMX).

    There a generator pass in bfloat16 takes about 0.4x the time of float32 (19 vs 44 ms at 128²
    on one thread); elsewhere bfloat16 is emulated and slower. See ``load_generator(bfloat16=...)``.
    """
    check = getattr(torch.cpu, "_is_avx512_bf16_supported", None)  # absent from older torch
    return bool(check is not None and check())


def _model_info(folder: Path) -> tuple[dict[str, Any], str]:
    """The description of an exported model folder or a training run folder, and its kind."""
    if not folder.exists():
        raise RobocodrawError(f"model not found: {folder}")
    if not folder.is_dir():
        raise RobocodrawError(f"{folder}: expected a model folder (model.json + g_xy.safetensors) or a training run folder")
    if (folder / "model.json").exists():
        info = read_json(folder / "model.json", "model description")
        if not isinstance(info, dict) or info.get("format") != MODEL_FORMAT:
            raise RobocodrawError(f"{folder / 'model.json'} is not a robocodraw AvatarGAN model description")
        return info, "model"
    if (folder / "checkpoint.json").exists():
        info = read_json(folder / "checkpoint.json", "checkpoint description")
        if not isinstance(info, dict) or "config" not in info:
            raise RobocodrawError(f"{folder / 'checkpoint.json'} is not a robocodraw AvatarGAN checkpoint")
        return info, "run"
    raise RobocodrawError(f"{folder} holds neither model.json nor checkpoint.json")


def load_generator(path: str | os.PathLike, direction: str = "xy", bfloat16: bool = False) -> AvatarModel:
    """Load G_XY (photo -> avatar, ``direction="xy"``) or G_YX from a model or run folder.

    Parameters
    ----------
    path : path-like
        An exported model folder (``model.json`` + ``g_xy.safetensors``) or a training run
        folder (``checkpoint.json`` + ``checkpoint.safetensors``).
    direction : {"xy", "yx"}
    bfloat16 : bool
        Run the generator in bfloat16: 2.4x faster where the CPU has bfloat16 instructions
        (:func:`native_bfloat16`; elsewhere slower), with avatars within about 2 grey levels (0.2
        on average) of float32. Off by default: the portrait evaluation's feature coverage was
        0.005-0.007 lower with it on both photo sets (docs/avatargan.md).

    Returns
    -------
    AvatarModel

    Raises
    ------
    RobocodrawError
        Missing, corrupt or mismatched files (the message names the file).
    """
    folder = Path(path)
    info, kind = _model_info(folder)
    config = info.get("config")
    if not isinstance(config, dict) or not {"ngf", "n_blocks", "size"} <= set(config):
        raise RobocodrawError(f"{folder}: the model description lacks its network configuration")
    try:
        # models from before the nearest-neighbour upsampling have no "upsample" field
        upsample = Upsample(config.get("upsample", Upsample.TRANSPOSE.value))
    except ValueError:
        raise RobocodrawError(f"{folder}: config upsample must be one of {', '.join(u.value for u in Upsample)}") from None
    gen_config = GeneratorConfig(ngf=whole_number(config["ngf"], f"{folder}: config ngf", 1, MAX_NGF),
                                 n_blocks=whole_number(config["n_blocks"], f"{folder}: config n_blocks", 0, MAX_BLOCKS),
                                 upsample=upsample)
    size = whole_number(config["size"], f"{folder}: config size", 16, MAX_MODEL_SIZE)
    if size % 4:
        raise RobocodrawError(f"{folder}: config size must be a multiple of 4, got {size}")
    prefix = "G_XY" if direction == "xy" else "G_YX"
    if kind == "model":
        weights = folder / WEIGHT_FILES[direction]
        tensors = ckpt.load_tensors(weights, "model")
    else:
        weights = folder / "checkpoint.safetensors"
        tensors = ckpt.load_tensors(weights)
    generator = ResnetGenerator(gen_config)
    ckpt.load_module(generator, tensors, prefix, weights)
    generator.eval()
    for p in generator.parameters():
        p.requires_grad_(False)
    bfloat16 = bool(bfloat16)
    if bfloat16:
        generator.to(torch.bfloat16)
    return AvatarModel(generator, size, info, weights, bfloat16)


def default_model_dir() -> Path:
    """Folder of the model shipped in the package."""
    return Path(str(resources.files("robocodraw") / "data" / "models" / "avatargan"))


@lru_cache(maxsize=1)
def load_default_model() -> AvatarModel:
    """The shipped AvatarGAN G_XY, loaded once per process."""
    return load_generator(default_model_dir())


def photo_to_avatar(
    gray_aligned: np.ndarray,
    model: AvatarModel | None = None,
    threads: int | None = 1,
    facial_detail: bool = True,
    auto_levels: bool = True,
    flatten: bool = True,
    sharpen: float = 0.8,
    flatten_face_skin: bool = True,
) -> np.ndarray:
    """Translate an aligned grayscale face frame into an avatar.

    Parameters
    ----------
    gray_aligned : ndarray of uint8, shape (S, S)
        The frame of :func:`robocodraw.style.align_face` (or any square gray image).
    model : AvatarModel, optional
        A generator from :func:`load_generator` (default: the shipped model).
    threads : int or None
        torch CPU threads for this call (restored afterwards); ``None`` keeps torch's setting.
        One thread (about 44 ms per network pass at 128² in float32, 19 ms in bfloat16) is the
        default because two threads,
        though faster on an idle machine, slow down many times when another process holds a core.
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
        Unsharp-mask amount of the upscaling from the network's size (:func:`upscale_sharp`).
    flatten_face_skin : bool
        Also smooth the forehead, cheeks and chin gently (:func:`flatten_skin`): the flat skin of
        the Avataaars art, without the stray lines the generator's skin texture gives.

    Returns
    -------
    ndarray of uint8, shape (S, S)
        The avatar at the input's size.
    """
    image = np.asarray(gray_aligned)
    if image.dtype != np.uint8 or image.ndim != 2 or image.shape[0] != image.shape[1]:
        raise RobocodrawError(f"expected a square 8-bit gray frame, got {image.dtype} {image.shape}")
    if not (np.isfinite(sharpen) and 0 <= sharpen <= 5):
        raise RobocodrawError(f"sharpen must be between 0 and 5, got {sharpen}")
    if model is None:
        model = load_default_model()
    side = image.shape[0]
    before = torch.get_num_threads()
    if threads is not None and threads != before:
        torch.set_num_threads(threads)
    try:
        avatar = _translate(image, model, side, sharpen)
        if facial_detail:
            x0, y0, x1, y1 = (round(v * side) for v in FACE_AREA)
            face = _translate(image[y0:y1, x0:x1], model, x1 - x0, sharpen)
            avatar = _blend_face(avatar, face, (x0, y0, x1, y1))
    finally:
        if torch.get_num_threads() != before:
            torch.set_num_threads(before)
    avatar = stretch_levels(avatar) if auto_levels else avatar
    avatar = flatten_surroundings(avatar) if flatten else avatar
    return flatten_skin(avatar) if flatten_face_skin else avatar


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
    x = torch.from_numpy(np.ascontiguousarray(small)).float().div_(127.5).sub_(1.0)[None, None]
    with torch.inference_mode():
        y = model.generator(x.to(torch.bfloat16) if model.bfloat16 else x)[0, 0].float()
    avatar = ((y.clamp(-1, 1) + 1.0) * 127.5).round().byte().numpy()
    if out_side == n:
        return avatar
    return upscale_sharp(avatar, out_side, sharpen) if out_side > n else cv2.resize(avatar, (out_side, out_side), interpolation=cv2.INTER_AREA)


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
    of their 99th-percentile gradient, with this (amount 0.8) 0.92× (mean absolute change 1.49 ->
    1.54 grey levels; amount 0.8 was chosen by the portrait evaluation over 0.5 and 1.0).

    Parameters
    ----------
    image : ndarray of uint8, shape (s, s)
    side : int
        Output side (larger than ``s``).
    amount, sigma : float
        Unsharp-mask strength and Gaussian σ in output pixels.

    Returns
    -------
    ndarray of uint8, shape (side, side)
    """
    up = cv2.resize(image, (side, side), interpolation=cv2.INTER_LANCZOS4).astype(np.float32)
    sharp = up + amount * (up - cv2.GaussianBlur(up, (0, 0), sigma))
    return np.clip(np.rint(sharp), 0, 255).astype(np.uint8)


def export_model(run: str | os.PathLike, out: str | os.PathLike, with_inverse: bool = True, extra: dict[str, Any] | None = None) -> Path:
    """Export a run's generators as fp16 safetensors plus ``model.json``.

    Parameters
    ----------
    run : path-like
        Training run folder.
    out : path-like
        Model folder to write (created).
    with_inverse : bool
        Also write G_YX (needed by ``eval-gan`` for the cycle losses).
    extra : dict, optional
        Added to ``model.json`` (e.g. measured metrics).

    Returns
    -------
    Path
        The model folder.
    """
    run, out = Path(run), Path(out)
    tensors, info = ckpt.read_checkpoint(run)
    out.mkdir(parents=True, exist_ok=True)
    for direction, prefix in (("xy", "G_XY"), ("yx", "G_YX")):
        if direction == "yx" and not with_inverse:
            continue
        picked = {k: v.half() if v.is_floating_point() else v for k, v in tensors.items() if k.startswith(prefix + ".")}
        ckpt.save_tensors(out / WEIGHT_FILES[direction], picked, metadata={"step": str(info["step"])})
    description = {
        "format": MODEL_FORMAT,
        "steps": info["step"],
        "config": info["config"],
        "test_people": info.get("test_people", []),
        **(extra or {}),
    }
    write_json(out / "model.json", description)
    return out


def model_summary(model: AvatarModel) -> str:
    """One line: preset sizes, steps and source."""
    c = model.info["config"]
    stream = "AvatarGAN" if c.get("facial_stream", True) else "CycleGAN"
    steps = model.info.get("steps", model.info.get("step"))
    return f"{stream} {c['size']}px ngf {c['ngf']} {c['n_blocks']} blocks, {steps} steps ({model.source.parent.name}/{model.source.name})"


__all__ = [
    "AvatarModel",
    "default_model_dir",
    "export_model",
    "flatten_skin",
    "flatten_surroundings",
    "load_default_model",
    "load_generator",
    "model_summary",
    "native_bfloat16",
    "photo_to_avatar",
    "stretch_levels",
    "upscale_sharp",
]
