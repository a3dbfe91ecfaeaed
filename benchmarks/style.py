"""Benchmark of the style stage: alignment and avatar inference per photo, training step times.

Run: ``.venv/bin/python benchmarks/style.py [--threads 2] [--skip-training]``; writes the
``style`` section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import git_revision, machine, write_section  # noqa: E402

from robocodraw.face import AlignConfig, align_face  # noqa: E402
from robocodraw.images import load_rgb  # noqa: E402
from robocodraw.style import AvatarPostProcessing, load_default_model, photo_to_avatar  # noqa: E402
from robocodraw.style.inference import default_model_dir, model_summary  # noqa: E402
from robocodraw.style.torch_generator import load_torch_generator, native_bfloat16  # noqa: E402
from robocodraw.style.train import Domains, Preset, Trainer, build_models, preset_config  # noqa: E402

PHOTO = Path(__file__).resolve().parent.parent.parent / "shared/data/faces/london/neutral/001_03.jpg"


def _median_ms(run, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append((time.perf_counter() - start) * 1000.0)
    return statistics.median(times)


def _step_seconds(preset: Preset, facial_stream: bool, steps: int) -> float:
    """Median seconds of one bf16 training step on random images (batch 1)."""
    config = preset_config(preset, steps=1000, facial_stream=facial_stream)
    side = round(config.size * config.jitter) // 2 * 2
    rand = torch.rand(8, 1, side, side) * 2 - 1
    domains = Domains(rand, rand, rand, rand, np.zeros((1, 256, 256), np.uint8), [])
    trainer = Trainer(config, build_models(config, torch.device("cpu")), domains, torch.device("cpu"))
    trainer.step(0)
    times = []
    for step in range(1, steps + 1):
        start = time.perf_counter()
        trainer.step(step)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--skip-training", action="store_true", help="Only measure inference.")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    header = machine()
    photo = load_rgb(PHOTO) if PHOTO.exists() else None
    start = time.perf_counter()
    model = load_default_model()
    load_ms = (time.perf_counter() - start) * 1000.0
    frame = align_face(photo).image if photo is not None else np.full((256, 256), 200, np.uint8)
    rows = [("load shipped model (once per process)", f"{load_ms:.0f} ms")]
    photo_to_avatar(frame, model)
    infer_ms = _median_ms(lambda: photo_to_avatar(frame, model), args.repeats)
    rows.append((f"photo_to_avatar, 256² frame, ONNX Runtime, 1 thread (the default), median of {args.repeats}", f"{infer_ms:.1f} ms"))
    one_pass = AvatarPostProcessing(facial_detail=False)
    one_pass_ms = _median_ms(lambda: photo_to_avatar(frame, model, post=one_pass), args.repeats)
    rows.append(("  the same, one pass (AvatarPostProcessing(facial_detail=False))", f"{one_pass_ms:.1f} ms"))
    torch.set_num_threads(1)
    exact = load_torch_generator(default_model_dir())
    photo_to_avatar(frame, exact)
    rows.append(("photo_to_avatar with the PyTorch generator, 1 thread", f"{_median_ms(lambda: photo_to_avatar(frame, exact), args.repeats):.1f} ms"))
    fast = load_torch_generator(default_model_dir(), bfloat16=True)
    photo_to_avatar(frame, fast)
    bf16_ms = _median_ms(lambda: photo_to_avatar(frame, fast), args.repeats)
    native = "native on this CPU" if native_bfloat16() else "emulated: this CPU lacks bfloat16 instructions"
    rows.append((f"photo_to_avatar in bfloat16 (load_torch_generator(bfloat16=True), {native}), threads=1", f"{bf16_ms:.1f} ms"))
    torch.set_num_threads(args.threads)
    if photo is not None:
        rows.append(("align_face (face models + segmentation, 675² photo)", f"{_median_ms(lambda: align_face(photo), 5):.0f} ms"))
        no_bg = AlignConfig(remove_background=False)
        rows.append(("align_face without background removal", f"{_median_ms(lambda: align_face(photo, config=no_bg), 5):.0f} ms"))
    if not args.skip_training:
        for preset in (Preset.SMALL,):
            for facial, name in ((True, "AvatarGAN (two streams)"), (False, "CycleGAN (one stream)")):
                seconds = _step_seconds(preset, facial, 5)
                rows.append((f"training step, {preset.value} preset, {name}, bf16, {args.threads} threads", f"{seconds:.2f} s"))
    table = "\n".join(f"| {name} | {value} |" for name, value in rows)
    body = (
        "## style\n\n"
        f"`benchmarks/style.py` at {git_revision()}; {header}.\n"
        f"Shipped model: {model_summary(model)}.\n"
        "Timings on a machine shared with other jobs are pessimistic.\n\n"
        "| measurement | time |\n|---|---|\n" + table + "\n\nTarget: photo_to_avatar ≤ 100 ms per photo on one thread.\n"
    )
    print(body)
    write_section("style", body)


if __name__ == "__main__":
    main()
