"""Checkpoints without pickles: tensors in safetensors, everything else in JSON."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch
from torch import nn

from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json, write_atomic, write_json


def load_tensors(path: str | os.PathLike, what: str = "checkpoint") -> dict[str, torch.Tensor]:
    """Read a safetensors file, turning every failure into a one-line error naming the file."""
    from safetensors import SafetensorError
    from safetensors.torch import load

    path = Path(path)
    if not path.is_file():
        raise RobocodrawError(f"{what} not found: {path}")
    try:
        return load(path.read_bytes())
    except (SafetensorError, ValueError, RuntimeError, OSError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise RobocodrawError(f"{path} is not a valid safetensors {what} ({reason})") from None


def save_tensors(path: str | os.PathLike, tensors: dict[str, torch.Tensor], metadata: dict[str, str] | None = None) -> Path:
    """Write tensors to a safetensors file atomically."""
    from safetensors.torch import save

    tensors = {k: v.detach().contiguous().cpu() for k, v in tensors.items()}
    return write_atomic(path, save(tensors, metadata=metadata))


def module_tensors(prefix: str, module: nn.Module) -> dict[str, torch.Tensor]:
    """A module's state dict with ``prefix.`` before every key."""
    return {f"{prefix}.{k}": v for k, v in module.state_dict().items()}


def load_module(module: nn.Module, tensors: dict[str, torch.Tensor], prefix: str, source: Path) -> None:
    """Load ``prefix.*`` tensors into ``module``; a missing, extra or misshapen tensor is a one-line error."""
    own = module.state_dict()
    picked = {k[len(prefix) + 1 :]: v for k, v in tensors.items() if k.startswith(prefix + ".")}
    missing = sorted(set(own) - set(picked))
    if missing:
        raise RobocodrawError(f"{source} does not match the model: {len(missing)} tensors missing, e.g. {prefix}.{missing[0]}")
    for key, value in picked.items():
        if key not in own:
            raise RobocodrawError(f"{source} does not match the model: unexpected tensor {prefix}.{key}")
        if tuple(own[key].shape) != tuple(value.shape):
            raise RobocodrawError(
                f"{source} does not match the model: {prefix}.{key} has shape {tuple(value.shape)}, expected {tuple(own[key].shape)}"
            )
    module.load_state_dict({k: v.to(own[k].dtype) for k, v in picked.items()})


def optimizer_state(prefix: str, optimizer: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Split an optimizer's state into tensors (for safetensors) and plain values (for JSON)."""
    state = optimizer.state_dict()
    tensors: dict[str, torch.Tensor] = {}
    plain: dict[str, Any] = {"param_groups": state["param_groups"], "state": {}}
    for index, entry in state["state"].items():
        plain["state"][str(index)] = {}
        for key, value in entry.items():
            if isinstance(value, torch.Tensor):
                tensors[f"{prefix}.{index}.{key}"] = value
            else:
                plain["state"][str(index)][key] = value
    return tensors, plain


def load_optimizer_state(
    optimizer: torch.optim.Optimizer, prefix: str, tensors: dict[str, torch.Tensor], plain: dict[str, Any], source: Path
) -> None:
    """Restore an optimizer from :func:`optimizer_state`'s two halves."""
    state: dict[int, dict[str, Any]] = {}
    try:
        for index, values in plain["state"].items():
            state[int(index)] = dict(values)
        for key, value in tensors.items():
            if key.startswith(prefix + "."):
                index, name = key[len(prefix) + 1 :].split(".", 1)
                state.setdefault(int(index), {})[name] = value
        optimizer.load_state_dict({"state": state, "param_groups": plain["param_groups"]})
    except (KeyError, ValueError, TypeError) as exc:
        raise RobocodrawError(f"{source}: optimizer state does not match the model ({exc})") from None


def save_checkpoint(folder: Path, tensors: dict[str, torch.Tensor], info: dict[str, Any]) -> None:
    """Write ``checkpoint.safetensors`` then ``checkpoint.json`` (the JSON names the step of the tensors)."""
    save_tensors(folder / "checkpoint.safetensors", tensors, metadata={"step": str(info["step"])})
    write_json(folder / "checkpoint.json", info)


def read_checkpoint(folder: Path) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Read a run's checkpoint pair, checking that both halves belong to the same step."""
    from safetensors import safe_open

    info = read_json(folder / "checkpoint.json", "checkpoint description")
    path = folder / "checkpoint.safetensors"
    tensors = load_tensors(path)
    with safe_open(str(path), framework="pt") as handle:
        step = (handle.metadata() or {}).get("step")
    if not isinstance(info, dict) or "step" not in info or str(info["step"]) != step:
        raise RobocodrawError(f"{folder}: checkpoint.json and checkpoint.safetensors are from different steps; start again with `resume=False`")
    return tensors, info
