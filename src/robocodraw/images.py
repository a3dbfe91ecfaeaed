"""Safe image loading shared by every stage that reads a picture."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
from PIL import Image, ImageOps, UnidentifiedImageError

from robocodraw.errors import RobocodrawError

#: Images whose header claims this many pixels on a side or more are refused before decoding.
MAX_SIDE = 20000
#: Images with more pixels than this are refused before decoding, whatever their shape: 40 MP
#: covers camera photos and 8K frames, and decodes in under a second and 160 MB (a 10000² image,
#: 100 MP, took 60 s and 6.5 GB through the stages).
MAX_PIXELS = 40_000_000


def load_gray(path: str | os.PathLike, max_side: int = MAX_SIDE) -> np.ndarray:
    """Load an image file as 8-bit grayscale.

    EXIF orientation is applied, transparency is composited on white, 16-bit and
    palette images are converted. Nothing is decoded before the header's size is checked.

    Parameters
    ----------
    path : path-like
        Image file (PNG, JPEG, TIFF, BMP, WebP, ...).
    max_side : int
        Refuse images whose width or height is ``max_side`` or more.

    Returns
    -------
    ndarray of uint8, shape (H, W)

    Raises
    ------
    RobocodrawError
        Missing file, a directory, not an image, truncated, or too large.
    """
    return np.asarray(_open(path, max_side).convert("L"))


def load_rgb(path: str | os.PathLike, max_side: int = MAX_SIDE) -> np.ndarray:
    """Load an image file as 8-bit RGB, ``(H, W, 3)``, with the same checks as :func:`load_gray`."""
    return np.asarray(_open(path, max_side).convert("RGB"))


def _open(path: str | os.PathLike, max_side: int) -> Image.Image:
    path = Path(path)
    if not path.exists():
        raise RobocodrawError(f"image not found: {path}")
    if path.is_dir():
        raise RobocodrawError(f"{path} is a directory, expected an image file")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            limit, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # our own size checks below
            try:
                image = Image.open(path)
            finally:
                Image.MAX_IMAGE_PIXELS = limit
            width, height = image.size
            if width >= max_side or height >= max_side or width * height > MAX_PIXELS:
                raise RobocodrawError(
                    f"{path}: image is {width}x{height}, refusing images of {max_side} px or more on a side "
                    f"or over {MAX_PIXELS // 1_000_000} megapixels"
                )
            image.load()
    except RobocodrawError:
        raise
    except UnidentifiedImageError:
        raise RobocodrawError(f"{path} is not an image file PIL can read") from None
    except (Image.DecompressionBombError, Image.DecompressionBombWarning):
        raise RobocodrawError(f"{path}: image is too large to decode safely") from None
    except (OSError, SyntaxError, ValueError) as exc:
        raise RobocodrawError(f"{path}: corrupt or truncated image ({exc})") from None
    image = ImageOps.exif_transpose(image)
    return _flatten(image)


def _flatten(image: Image.Image) -> Image.Image:
    """Composite transparency on white and bring 16-bit and float images to 8-bit RGB."""
    if image.mode in ("I;16", "I;16B", "I;16L", "I", "F"):
        arr = np.asarray(image, dtype=np.float64)
        top = 65535.0 if image.mode.startswith("I;16") or arr.max() > 255 else 255.0
        arr = np.clip(arr / top * 255.0, 0, 255).astype(np.uint8)
        return Image.fromarray(arr, "L").convert("RGB")
    if image.mode == "P":
        image = image.convert("RGBA")
    if image.mode in ("RGBA", "LA", "PA") or "transparency" in image.info:
        rgba = image.convert("RGBA")
        white = Image.new("RGBA", rgba.size, (255, 255, 255, 255))
        return Image.alpha_composite(white, rgba).convert("RGB")
    return image.convert("RGB")


def save_gray(path: str | os.PathLike, image: np.ndarray) -> Path:
    """Save a gray (H, W) or RGB (H, W, 3) array as an 8-bit PNG; float images are taken as values in [0, 1]."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arr = np.asarray(image)
    if arr.dtype == bool:
        arr = np.where(arr, 0, 255).astype(np.uint8)
    elif arr.dtype != np.uint8:
        arr = np.clip(arr * 255.0, 0, 255).astype(np.uint8)
    Image.fromarray(arr).save(path)
    return path
