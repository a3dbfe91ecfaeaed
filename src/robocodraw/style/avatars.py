"""Random Avataaars (py-avataaars, MIT) rendered grayscale on white: AvatarGAN's avatar domain.

Sampling is biased toward photo-like avatars: no hats, hijabs, turbans or eye patches; calm
mouths; no graphic shirts; mostly default eyes; facial hair and glasses mostly off.
"""

from __future__ import annotations

import io
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from robocodraw.errors import RobocodrawError

_EXCLUDED_TOPS = {"EYE_PATCH", "HAT", "HIJAB", "TURBAN", "WINTER_HAT1", "WINTER_HAT2", "WINTER_HAT3", "WINTER_HAT4"}
_MOUTHS = ("DEFAULT", "SERIOUS", "SMILE", "TWINKLE")
_OTHER_EYES = ("HAPPY", "SQUINT", "SIDE", "SURPRISED")
_EYEBROWS = ("DEFAULT", "DEFAULT_NATURAL", "FLAT_NATURAL", "RAISED_EXCITED_NATURAL", "UP_DOWN_NATURAL", "SAD_CONCERNED_NATURAL")
_GLASSES = ("PRESCRIPTION_01", "PRESCRIPTION_02", "ROUND")


def _pick(rng: np.random.Generator, options):
    options = list(options)
    return options[int(rng.integers(len(options)))]


def sample_avatar(rng: np.random.Generator):
    """Draw the parts of one photo-like avatar.

    Parameters
    ----------
    rng : numpy.random.Generator

    Returns
    -------
    py_avataaars.PyAvataaar
    """
    import py_avataaars as pa

    tops = [t for t in pa.TopType if t.name not in _EXCLUDED_TOPS]
    bald = [t for t in tops if t.name == "NO_HAIR"]
    hair = [t for t in tops if t.name != "NO_HAIR"]
    top = bald[0] if rng.random() < 0.05 else _pick(rng, hair)
    eyes = pa.EyesType.DEFAULT if rng.random() < 0.75 else pa.EyesType[_pick(rng, _OTHER_EYES)]
    facial_hair = pa.FacialHairType.DEFAULT
    if rng.random() < 0.15:
        facial_hair = _pick(rng, [f for f in pa.FacialHairType if f.name != "DEFAULT"])
    accessories = pa.AccessoriesType.DEFAULT if rng.random() < 0.85 else pa.AccessoriesType[_pick(rng, _GLASSES)]
    return pa.PyAvataaar(
        style=pa.AvatarStyle.TRANSPARENT,
        skin_color=_pick(rng, pa.SkinColor),
        hair_color=_pick(rng, pa.HairColor),
        facial_hair_type=facial_hair,
        facial_hair_color=_pick(rng, pa.HairColor),
        top_type=top,
        hat_color=_pick(rng, pa.Color),
        mouth_type=pa.MouthType[_pick(rng, _MOUTHS)],
        eye_type=eyes,
        eyebrow_type=pa.EyebrowType[_pick(rng, _EYEBROWS)],
        accessories_type=accessories,
        clothe_type=_pick(rng, [c for c in pa.ClotheType if c.name != "GRAPHIC_SHIRT"]),
        clothe_color=_pick(rng, pa.Color),
        clothe_graphic_type=_pick(rng, pa.ClotheGraphicType),
    )


def render_avatar(avatar, size: int = 256) -> np.ndarray:
    """Render an avatar grayscale on white.

    Parameters
    ----------
    avatar : py_avataaars.PyAvataaar
    size : int
        Side of the square output in pixels.

    Returns
    -------
    ndarray of uint8, shape (size, size)
    """
    import cairosvg
    from PIL import Image

    png = cairosvg.svg2png(bytestring=avatar.render_svg().encode("utf-8"), output_width=size, output_height=size)
    rgba = Image.open(io.BytesIO(png)).convert("RGBA")
    canvas = Image.new("RGBA", rgba.size, (255, 255, 255, 255))
    canvas.alpha_composite(rgba)
    return np.asarray(canvas.convert("L"))


def make_avatars(
    n: int,
    out: str | os.PathLike,
    seed: int = 0,
    size: int = 256,
    progress: Callable[[int, int], None] | None = None,
) -> list[Path]:
    """Render ``n`` random photo-like avatars as ``avatar_00000.png`` ... into ``out``.

    Parameters
    ----------
    n : int
        Number of avatars (> 0).
    out : path-like
        Output folder, created if needed.
    seed : int
        Seed of the sampling; the same seed gives the same avatars.
    size : int
        Side in pixels.
    progress : callable, optional
        ``progress(done, total)``.

    Returns
    -------
    list of Path
        The written files.
    """
    from robocodraw.images import save_gray

    if n <= 0:
        raise RobocodrawError(f"the number of avatars `n` must be positive, got {n}")
    if size < 32:
        raise RobocodrawError(f"avatar size must be at least 32 px, got {size}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    paths = []
    for i in range(n):
        path = out / f"avatar_{i:05d}.png"
        save_gray(path, render_avatar(sample_avatar(rng), size))
        paths.append(path)
        if progress is not None:
            progress(i + 1, n)
    return paths
