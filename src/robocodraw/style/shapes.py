"""The shape of an AvatarGAN generator, known without torch (a model description holds it)."""

from __future__ import annotations

import enum
from dataclasses import dataclass


class Upsample(enum.Enum):
    """How the generator doubles its resolution: nearest-neighbour + 3x3 conv (no checkerboard,
    Odena et al. 2016) or CycleGAN's transposed convolution (models trained before it)."""

    NEAREST = "nearest"
    TRANSPOSE = "transpose"


@dataclass(frozen=True)
class GeneratorConfig:
    """Shape of a ResNet generator.

    Attributes
    ----------
    ngf : int
        Filters of the first convolution (doubled at each of the two downsamplings).
    n_blocks : int
        Residual blocks at the lowest resolution.
    channels : int
        Image channels in and out (1: grayscale).
    upsample : Upsample
        The two upsampling layers.
    """

    ngf: int = 64
    n_blocks: int = 9
    channels: int = 1
    upsample: Upsample = Upsample.NEAREST
