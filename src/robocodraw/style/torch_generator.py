"""AvatarGAN generators in PyTorch (training, evaluation and export; never needed to draw).

:func:`load_torch_generator` builds a generator from a model or run folder's safetensors;
:func:`export_model` writes a run's generators as safetensors and as the ONNX file that
:func:`robocodraw.style.inference.load_generator` runs without torch.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from robocodraw.errors import RobocodrawError
from robocodraw.files import write_json
from robocodraw.style import checkpoints as ckpt
from robocodraw.style.model_files import MODEL_FORMAT, ONNX_FILES, WEIGHT_FILES, AvatarModel, model_info, network_config
from robocodraw.style.networks import ResnetGenerator


@dataclass
class TorchGenerator:
    """A generator network ready for inference, called like the ONNX one.

    Attributes
    ----------
    module : ResnetGenerator
        In eval mode, on the CPU, fp32 (or bfloat16).
    bfloat16 : bool
        The weights were cast to bfloat16 (see :func:`load_torch_generator`).
    """

    module: ResnetGenerator
    bfloat16: bool = False

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Images ``(N, 1, S, S)`` in [-1, 1] (float32) -> avatars, the same."""
        tensor = torch.from_numpy(np.ascontiguousarray(x, np.float32))
        with torch.inference_mode():
            y = self.module(tensor.to(torch.bfloat16) if self.bfloat16 else tensor)
        return y.float().numpy()


def native_bfloat16() -> bool:
    """Whether this CPU computes bfloat16 natively (AVX512-BF16 or AMX).

    There a generator pass in bfloat16 takes about 0.4x the time of float32 (19 vs 44 ms at 128²
    on one thread); elsewhere bfloat16 is emulated and slower. See ``load_generator(bfloat16=...)``.
    """
    check = getattr(torch.cpu, "_is_avx512_bf16_supported", None)  # absent from older torch
    return bool(check is not None and check())


def load_torch_generator(path: str | os.PathLike, direction: str = "xy", bfloat16: bool = False) -> AvatarModel:
    """Load G_XY (photo -> avatar, ``direction="xy"``) or G_YX as a PyTorch network from a model or run folder.

    Parameters
    ----------
    path : path-like
        An exported model folder (``model.json`` + ``g_xy.safetensors``) or a training run
        folder (``checkpoint.json`` + ``checkpoint.safetensors``).
    direction : {"xy", "yx"}
    bfloat16 : bool
        Run the generator in bfloat16: 2.4x faster where the CPU has bfloat16 instructions
        (:func:`native_bfloat16`; elsewhere slower), with avatars within about 2 grey levels (0.2
        on average) of float32.

    Returns
    -------
    AvatarModel
        Its ``generator`` is a :class:`TorchGenerator`.

    Raises
    ------
    RobocodrawError
        Missing, corrupt or mismatched files (the message names the file).
    """
    folder = Path(path)
    info, kind = model_info(folder)
    gen_config, size = network_config(info, folder)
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
    return AvatarModel(TorchGenerator(generator, bfloat16), size, info, weights)


def export_onnx(model: AvatarModel, path: str | os.PathLike) -> Path:
    """Write a PyTorch generator as an ONNX file (float32, input ``photo`` (1, 1, S, S), output ``avatar``).

    Raises
    ------
    RobocodrawError
        The ``onnx`` package (needed by torch's exporter) is missing.
    """
    import importlib.util

    if importlib.util.find_spec("onnx") is None:
        raise RobocodrawError("exporting to ONNX needs the onnx package; pip install 'robocodraw[train]'")
    if not isinstance(model.generator, TorchGenerator):
        raise RobocodrawError(f"{model.source} is already an inference model")
    module = model.generator.module.float()
    path = Path(path)
    tmp = path.with_suffix(".onnx.tmp")
    example = torch.zeros(1, 1, model.size, model.size)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(module, (example,), str(tmp), input_names=["photo"], output_names=["avatar"], opset_version=17,
                          dynamo=False)
    tmp.replace(path)
    return path


def export_model(run: str | os.PathLike, out: str | os.PathLike, with_inverse: bool = True, extra: dict[str, Any] | None = None) -> Path:
    """Export a run's generators as fp16 safetensors, ONNX files (for drawing without torch) and ``model.json``.

    Parameters
    ----------
    run : path-like
        Training run folder, or a model folder without ONNX files (exported before they
        existed): then only the ONNX files are added (``out`` may be ``run`` itself).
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
    out.mkdir(parents=True, exist_ok=True)
    if (run / "model.json").exists():  # a model folder: its weights as they are, plus the ONNX files
        import shutil

        for direction in ("xy", "yx") if with_inverse else ("xy",):
            export_onnx(load_torch_generator(run, direction), out / ONNX_FILES[direction])
        for name in ("model.json", *(WEIGHT_FILES[d] for d in (("xy", "yx") if with_inverse else ("xy",)))):
            if (run / name).resolve() != (out / name).resolve():
                shutil.copy(run / name, out / name)
        return out
    tensors, info = ckpt.read_checkpoint(run)
    for direction in ("xy", "yx") if with_inverse else ("xy",):
        export_onnx(load_torch_generator(run, direction), out / ONNX_FILES[direction])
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


