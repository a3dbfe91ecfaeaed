"""CycleGAN networks: ResNet generator and 70x70 PatchGAN discriminator (grayscale)."""

from __future__ import annotations

import torch
from torch import nn

from robocodraw.style.shapes import GeneratorConfig, Upsample


class InstanceNorm(nn.Module):
    """Instance normalisation without affine parameters (CycleGAN's), as group normalisation with
    one channel per group: the same numbers as ``nn.InstanceNorm2d`` (within 2e-6), and about 8 %
    faster through a generator on one CPU thread, where ``InstanceNorm2d`` goes through batch norm."""

    def __init__(self, channels: int, eps: float = 1e-5):
        super().__init__()
        self.channels = channels
        self.eps = eps

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return nn.functional.group_norm(x, self.channels, eps=self.eps)


class ResidualBlock(nn.Module):
    """Two reflect-padded 3x3 convolutions with instance norm and a skip connection."""

    def __init__(self, dim: int):
        super().__init__()
        self.body = nn.Sequential(
            nn.ReflectionPad2d(1),
            nn.Conv2d(dim, dim, 3),
            InstanceNorm(dim),
            nn.ReLU(True),
            nn.ReflectionPad2d(1),
            nn.Conv2d(dim, dim, 3),
            InstanceNorm(dim),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.body(x)


class ResnetGenerator(nn.Module):
    """c7s1-ngf, d2ngf, d4ngf, n residual blocks, u2ngf, ungf, c7s1-channels, tanh.

    Input and output are images in [-1, 1] of shape (B, channels, H, W), H and W multiples of 4.
    """

    def __init__(self, config: GeneratorConfig = GeneratorConfig()):
        super().__init__()
        ngf, ch = config.ngf, config.channels
        layers: list[nn.Module] = [nn.ReflectionPad2d(3), nn.Conv2d(ch, ngf, 7), InstanceNorm(ngf), nn.ReLU(True)]
        for mult in (1, 2):
            layers += [
                nn.Conv2d(ngf * mult, ngf * mult * 2, 3, stride=2, padding=1),
                InstanceNorm(ngf * mult * 2),
                nn.ReLU(True),
            ]
        layers += [ResidualBlock(ngf * 4) for _ in range(config.n_blocks)]
        for mult in (4, 2):
            if config.upsample is Upsample.NEAREST:
                layers += [nn.Upsample(scale_factor=2, mode="nearest"), nn.ReflectionPad2d(1), nn.Conv2d(ngf * mult, ngf * mult // 2, 3)]
            else:
                layers += [nn.ConvTranspose2d(ngf * mult, ngf * mult // 2, 3, stride=2, padding=1, output_padding=1)]
            layers += [InstanceNorm(ngf * mult // 2), nn.ReLU(True)]
        layers += [nn.ReflectionPad2d(3), nn.Conv2d(ngf, ch, 7), nn.Tanh()]
        self.model = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.model(x)


class PatchDiscriminator(nn.Module):
    """70x70 PatchGAN: C64-C128-C256-C512 (4x4 convs, LeakyReLU 0.2), one logit per patch."""

    def __init__(self, ndf: int = 64, channels: int = 1):
        super().__init__()
        layers: list[nn.Module] = [nn.Conv2d(channels, ndf, 4, stride=2, padding=1), nn.LeakyReLU(0.2, True)]
        for i, stride in ((1, 2), (2, 2), (3, 1)):
            layers += [
                nn.Conv2d(ndf * 2 ** (i - 1), ndf * 2**i, 4, stride=stride, padding=1),
                InstanceNorm(ndf * 2**i),
                nn.LeakyReLU(0.2, True),
            ]
        layers += [nn.Conv2d(ndf * 8, 1, 4, stride=1, padding=1)]
        self.model = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.model(x)


def init_weights(module: nn.Module, gain: float = 0.02) -> None:
    """CycleGAN initialisation: conv weights from N(0, gain), biases zero."""
    for layer in module.modules():
        if isinstance(layer, (nn.Conv2d, nn.ConvTranspose2d)):
            nn.init.normal_(layer.weight, 0.0, gain)
            if layer.bias is not None:
                nn.init.zeros_(layer.bias)
