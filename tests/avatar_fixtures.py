"""Photo-like cartoon avatars rendered offline with py-avataaars, for the contour and stroke tests."""

from __future__ import annotations

import io
import random

import numpy as np


def render_avatar(seed: int, size: int = 256) -> np.ndarray:
    """Render a reproducible avatar (restricted to photo-like choices) as 8-bit grayscale on white.

    Parameters
    ----------
    seed : int
        Seed of the random choice of hair, eyes, mouth, colours, ...
    size : int
        Output width and height in pixels.

    Returns
    -------
    ndarray of uint8, shape (size, size)
    """
    import cairosvg
    import py_avataaars as pa
    from PIL import Image

    rng = random.Random(seed)
    tops = [t for t in pa.TopType if not any(k in t.name for k in ("HAT", "HIJAB", "TURBAN", "EYE_PATCH"))]
    mouths = [pa.MouthType[m] for m in ("DEFAULT", "SERIOUS", "SMILE", "TWINKLE")]
    eyes = [pa.EyesType.DEFAULT] * 4 + [pa.EyesType[e] for e in ("HAPPY", "SIDE", "SQUINT", "WINK")]
    avatar = pa.PyAvataaar(
        style=pa.AvatarStyle.TRANSPARENT,
        skin_color=rng.choice(list(pa.SkinColor)),
        hair_color=rng.choice(list(pa.HairColor)),
        facial_hair_type=pa.FacialHairType.DEFAULT,
        top_type=rng.choice(tops),
        mouth_type=rng.choice(mouths),
        eye_type=rng.choice(eyes),
        eyebrow_type=rng.choice([pa.EyebrowType.DEFAULT, pa.EyebrowType.DEFAULT_NATURAL, pa.EyebrowType.FLAT_NATURAL]),
        accessories_type=pa.AccessoriesType.DEFAULT,
        clothe_type=rng.choice(list(pa.ClotheType)),
        clothe_color=rng.choice(list(pa.Color)),
    )
    png = cairosvg.svg2png(bytestring=avatar.render_svg().encode("utf-8"), output_width=size, output_height=size)
    rgba = Image.open(io.BytesIO(png)).convert("RGBA")
    white = Image.new("RGBA", rgba.size, (255, 255, 255, 255))
    return np.asarray(Image.alpha_composite(white, rgba).convert("L"))
