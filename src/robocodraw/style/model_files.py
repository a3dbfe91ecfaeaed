"""What a model folder holds: its files, its description (``model.json`` or a run's
``checkpoint.json``), its checked network sizes, and :class:`AvatarModel`, a generator loaded from it.

Shared by :mod:`robocodraw.style.inference` (ONNX Runtime, no torch) and
:mod:`robocodraw.style.torch_generator` (PyTorch), neither of which imports the other at load time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json
from robocodraw.style.shapes import GeneratorConfig, Upsample
from robocodraw.validation import whole_number

MODEL_FORMAT = "robocodraw-avatargan-model-1"
#: Bounds on a model description's network sizes, checked before any network is built.
MAX_MODEL_SIZE = 1024
MAX_NGF = 256
MAX_BLOCKS = 32
#: Generator weights in an exported model folder, by direction (PyTorch, for training and evaluation).
WEIGHT_FILES = {"xy": "g_xy.safetensors", "yx": "g_yx.safetensors"}
#: The same generators as ONNX files, for drawing without torch.
ONNX_FILES = {"xy": "g_xy.onnx", "yx": "g_yx.onnx"}


@dataclass
class AvatarModel:
    """A generator ready for inference.

    Attributes
    ----------
    generator : callable
        ``generator(x)`` maps images ``(N, 1, S, S)`` in [-1, 1] (float32) to avatars, the same:
        an :class:`~robocodraw.style.inference.OnnxGenerator` (ONNX Runtime) or a
        :class:`~robocodraw.style.torch_generator.TorchGenerator` (PyTorch).
    size : int
        Network input side.
    info : dict
        The model's description (training configuration, steps, test people).
    source : Path
        The file it was loaded from.
    """

    generator: Callable[[np.ndarray], np.ndarray]
    size: int
    info: dict[str, Any]
    source: Path


def model_info(folder: Path) -> tuple[dict[str, Any], str]:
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


def network_config(info: dict[str, Any], folder: Path) -> tuple[GeneratorConfig, int]:
    """The generator configuration and input size of a model description, checked."""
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
    return gen_config, size
