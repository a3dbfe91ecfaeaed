"""Safe image loading shared by every stage that reads a picture."""

from __future__ import annotations

import io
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


def load_rgb(path: str | os.PathLike, *, max_side: int = MAX_SIDE) -> np.ndarray:
    """Load an image file as 8-bit RGB, ``(H, W, 3)``, with the same checks as :func:`load_gray`."""
    return np.asarray(_open(path, max_side).convert("RGB"))


def as_rgb(image) -> np.ndarray:
    """An 8-bit RGB array, ``(H, W, 3)``, from an image file or a gray or RGB array.

    Parameters
    ----------
    image : path-like or ndarray of uint8, (H, W) or (H, W, 3)
        A file is read by :func:`load_rgb`; a gray array is repeated on the three channels.

    Raises
    ------
    RobocodrawError
        An unreadable file, or an array that is not 8-bit gray or RGB.
    """
    if isinstance(image, (str, os.PathLike)):
        return load_rgb(image)
    array = _checked_array(image)
    return np.repeat(array[..., None], 3, axis=2) if array.ndim == 2 else np.ascontiguousarray(array)


def as_gray(image) -> np.ndarray:
    """An 8-bit gray array, ``(H, W)``, from an image file or a gray or RGB array (converted as :func:`load_gray` does)."""
    if isinstance(image, (str, os.PathLike)):
        return load_gray(image)
    array = _checked_array(image)
    return array if array.ndim == 2 else np.asarray(Image.fromarray(np.ascontiguousarray(array)).convert("L"))


def _checked_array(image) -> np.ndarray:
    array = np.asarray(image)
    if array.dtype != np.uint8:
        raise RobocodrawError(f"expected an image file or an 8-bit image array, got {type(image).__name__} of dtype {array.dtype}")
    if not (array.ndim == 2 or (array.ndim == 3 and array.shape[2] == 3)) or array.size == 0:
        raise RobocodrawError(f"expected a gray (H, W) or RGB (H, W, 3) image, got shape {array.shape}")
    return array


def decode_rgb(data: bytes, name: str = "the upload", *, formats: tuple[str, ...] = ("JPEG", "PNG", "WEBP"),
               max_side: int = MAX_SIDE, max_pixels: int = MAX_PIXELS, fit: int | None = None) -> np.ndarray:
    """Decode an image held in memory (an upload) as 8-bit RGB, ``(H, W, 3)``.

    The format and the header's size are checked before any pixel is decoded.

    Parameters
    ----------
    data : bytes
        The encoded image.
    name : str
        How messages name it.
    formats : tuple of str
        PIL format names accepted.
    max_side, max_pixels : int
        Refuse images this large (a side of ``max_side`` or more, over ``max_pixels`` pixels).
    fit : int, optional
        Shrink the image to at most ``fit`` pixels on its longer side (JPEGs are decoded at a
        reduced scale, which is faster).

    Raises
    ------
    RobocodrawError
        Not an image, another format, too large, corrupt or truncated.
    """
    image = _checked_open(io.BytesIO(data), name, max_side, max_pixels, formats, fit)
    if fit is not None and max(image.size) > fit:
        image.thumbnail((fit, fit), Image.Resampling.LANCZOS)
    return np.asarray(image.convert("RGB"))


def _open(path: str | os.PathLike, max_side: int) -> Image.Image:
    path = Path(path)
    if not path.exists():
        raise RobocodrawError(f"image not found: {path}")
    if path.is_dir():
        raise RobocodrawError(f"{path} is a directory, expected an image file")
    return _checked_open(path, str(path), max_side, MAX_PIXELS)


def _checked_open(source: Path | io.BytesIO, name: str, max_side: int, max_pixels: int,
                  formats: tuple[str, ...] | None = None, fit: int | None = None) -> Image.Image:
    """Open, check format and header size, then decode (EXIF orientation applied, flattened to RGB or gray)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            limit, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # our own size checks below
            try:
                image = Image.open(source, formats=formats)
            finally:
                Image.MAX_IMAGE_PIXELS = limit
            width, height = image.size
            if width >= max_side or height >= max_side or width * height > max_pixels:
                raise RobocodrawError(
                    f"{name}: image is {width}x{height}, refusing images of {max_side} px or more on a side "
                    f"or over {max_pixels / 1_000_000:g} megapixels"
                )
            if fit is not None and image.format == "JPEG":
                image.draft("RGB", (fit, fit))
            image.load()
    except RobocodrawError:
        raise
    except UnidentifiedImageError:
        accepted = "" if formats is None else f" ({', '.join(formats)} accepted)"
        raise RobocodrawError(f"{name} is not an image file PIL can read{accepted}") from None
    except (Image.DecompressionBombError, Image.DecompressionBombWarning):
        raise RobocodrawError(f"{name}: image is too large to decode safely") from None
    except (OSError, SyntaxError, ValueError) as exc:
        raise RobocodrawError(f"{name}: corrupt or truncated image ({exc})") from None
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
