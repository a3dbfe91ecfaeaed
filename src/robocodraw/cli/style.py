"""Commands of the style stage: ``make-avatars``, ``train``, ``eval-gan``, ``avatar``."""

from __future__ import annotations

from pathlib import Path

import click

from robocodraw.cli.options import SEED, FiniteFloat, WholeNumber
from robocodraw.cli.output import debug, info, progress_bar
from robocodraw.errors import RobocodrawError

_PRESETS = ("paper", "small", "tiny")


@click.command("make-avatars")
@click.option("--n", "count", type=WholeNumber(1, 1_000_000), default=852, show_default=True, help="Number of avatars.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True, help="Output folder.")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Sampling seed.")
@click.option("--size", type=WholeNumber(16, 2048), default=256, show_default=True, help="Side in pixels.")
def make_avatars_command(count: int, out: Path, seed: int, size: int) -> None:
    """Render random photo-like Avataaars, grayscale on white, as PNG files."""
    from robocodraw.style.avatars import make_avatars

    with progress_bar("avatars", count) as update:
        paths = make_avatars(count, out, seed=seed, size=size, progress=update)
    info(f"wrote {len(paths)} avatars to {out}")


@click.command("train")
@click.option("--faces", type=click.Path(path_type=Path), required=True, help="Folder of face photos.")
@click.option("--avatars", type=click.Path(path_type=Path), required=True, help="Folder of avatar images.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True, help="Run folder.")
@click.option("--preset", type=click.Choice(_PRESETS), default="small", show_default=True, help="Network sizes.")
@click.option("--steps", type=WholeNumber(1, 10_000_000), default=5000, show_default=True, help="Training steps (batch 1 per process).")
@click.option("--cyclegan", is_flag=True, help="Turn the facial stream off: vanilla CycleGAN.")
@click.option("--gan-loss", type=click.Choice(["lsgan", "vanilla"]), default="lsgan", show_default=True)
@click.option(
    "--paper-loss",
    is_flag=True,
    help="Sum both streams' adversarial losses unweighted (the paper's formula) instead of weighting them by alpha (the authors' code).",
)
@click.option("--alpha", type=FiniteFloat(0.0, 1e6), default=0.2, show_default=True, help="Weight of the whole-image stream.")
@click.option("--lam", "lam", type=FiniteFloat(0.0, 1e6), default=10.0, show_default=True, help="Weight of the cycle loss.")
@click.option("--test-people", type=WholeNumber(0, 100_000), default=24, show_default=True, help="People held out for evaluation.")
@click.option("--seed", type=SEED, default=0, show_default=True)
@click.option("--threads", type=WholeNumber(0, 1024), default=0, help="CPU threads (0: all).")
@click.option("--no-bf16", is_flag=True, help="Train in fp32 instead of bf16 autocast.")
@click.option("--upsample", type=click.Choice(["nearest", "transpose"]), default="transpose", show_default=True,
              help="Generator upsampling: nearest-neighbour + conv (no checkerboard) or transposed conv (the shipped model's).")
@click.option("--snapshot-every", type=click.IntRange(0), default=1000, show_default=True,
              help="Steps between generator snapshots in RUN/snapshots/ (0: none).")
@click.option("--resume", is_flag=True, help="Continue from the run folder's checkpoint.")
def train_command(
    faces: Path,
    avatars: Path,
    out: Path,
    preset: str,
    steps: int,
    cyclegan: bool,
    gan_loss: str,
    paper_loss: bool,
    alpha: float,
    lam: float,
    test_people: int,
    seed: int,
    threads: int,
    no_bf16: bool,
    upsample: str,
    snapshot_every: int,
    resume: bool,
) -> None:
    """Train AvatarGAN (or CycleGAN) from photos and avatars; several processes via torchrun."""
    from robocodraw.style.train import Preset, preset_config, train

    if not resume and (out / "checkpoint.json").exists():
        raise RobocodrawError(f"{out} already holds a checkpoint; pass --resume to continue or choose another --out")
    config = preset_config(
        Preset(preset),
        steps=steps,
        facial_stream=not cyclegan,
        gan_loss=gan_loss,
        stream_weighted_adversarial=not paper_loss,
        alpha=alpha,
        lam=lam,
        n_test_people=test_people,
        seed=seed,
        threads=threads,
        bf16=not no_bf16,
        upsample=upsample,
        snapshot_every=snapshot_every,
    )
    with progress_bar("training", steps) as update:
        result = train(config, faces, avatars, out, resume=resume, progress=update, log=debug)
    from robocodraw.style.torch_generator import export_model

    model = export_model(out, out / "model")
    info(f"trained {result['steps']} steps in {result['seconds'] / 60:.1f} min; checkpoint in {out}; "
         f"the model to draw with (--model) in {model}")


@click.command("export-model")
@click.argument("run", type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Model folder to write (default: RUN/model).")
@click.option("--no-inverse", is_flag=True, help="Leave out G_YX (eval-gan needs it for the cycle losses).")
def export_model_command(run: Path, out: Path | None, no_inverse: bool) -> None:
    """Write a training run's generators as a model folder: ONNX files to draw with (no torch), safetensors, model.json."""
    try:
        from robocodraw.style.torch_generator import export_model
    except ImportError:
        raise RobocodrawError("export-model needs PyTorch: pip install 'robocodraw[train]'") from None
    target = out or run / "model"
    export_model(run, target, with_inverse=not no_inverse)
    info(f"wrote {target}: g_xy.onnx{'' if no_inverse else ', g_yx.onnx'} (robocodraw draw --model {target}), safetensors, model.json")


@click.command("eval-gan")
@click.option("--model", type=click.Path(path_type=Path), default=None, help="Model or run folder (default: shipped).")
@click.option("--baseline", type=click.Path(path_type=Path), default=None, help="CycleGAN model or run folder to compare.")
@click.option("--faces", type=click.Path(path_type=Path), required=True, help="Face photos (held-out people are used).")
@click.option("--avatars", type=click.Path(path_type=Path), required=True, help="Avatars not used in training.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("eval-gan"), show_default=True)
@click.option("--max-avatars", type=WholeNumber(1, 1_000_000), default=200, show_default=True)
@click.option("--rows", type=WholeNumber(1, 100), default=8, show_default=True, help="People in the Fig. 7 grid.")
def eval_gan_command(model: Path | None, baseline: Path | None, faces: Path, avatars: Path, out: Path, max_avatars: int, rows: int) -> None:
    """Table 1 cycle losses, likeness top-1 and a grid like the paper's Figure 7 for a model (and a CycleGAN)."""
    import dataclasses

    import numpy as np

    from robocodraw.evaluation import gan as ev
    from robocodraw.files import write_json
    from robocodraw.images import save_gray
    from robocodraw.style.data import list_images, load_frames
    from robocodraw.style.inference import default_model_dir
    from robocodraw.style.torch_generator import load_torch_generator

    model = model or default_model_dir()
    models = [("model", model)] + ([("baseline", baseline)] if baseline else [])
    loaded = {name: (load_torch_generator(path, "xy"), load_torch_generator(path, "yx")) for name, path in models}
    test_people = loaded["model"][0].info.get("test_people", [])
    photos, people = ev.held_out_photos(faces, test_people)
    others, with_other = ev.second_photos(faces, people)
    avatar_frames = load_frames(list_images(avatars, "avatar")[:max_avatars], photos.shape[-1])
    info(f"{len(people)} held-out people, {len(avatar_frames)} avatars")
    report, outputs = {"people": people}, {}
    for name, (g_xy, g_yx) in loaded.items():
        generated = ev.translate(photos, g_xy)
        outputs[name] = generated
        cycles = ev.cycle_losses(g_xy, g_yx, photos, avatar_frames)
        like = ev.likeness(photos, generated)
        like_face = ev.likeness(photos, generated, facial_area=True)
        report[name] = {"path": str(dict(models)[name]), **ev.metrics_dict(cycles, like, like_face)}
        if len(with_other) >= 2:
            like_other = ev.likeness(others, generated[with_other])
            report[name]["likeness_other_photo"] = dataclasses.asdict(like_other)
            info(f"{name}: likeness top-1 against each person's other photo {like_other.top1:.0%} of {like_other.n}")
        info(
            f"{name}: cycle L1 face {cycles.face:.4f} avatar {cycles.avatar:.4f} "
            f"real facial area {cycles.real_facial_area:.4f} avatar facial area {cycles.avatar_facial_area:.4f}; "
            f"likeness top-1 {like.top1:.0%} (facial area {like_face.top1:.0%}) of {like.n} "
            f"(chance {like.chance:.0%}), mean rank {like.mean_rank:.1f}"
        )
    picked = np.linspace(0, len(photos) - 1, min(rows, len(photos))).round().astype(int)
    columns = [outputs["baseline"][picked]] if "baseline" in outputs else []
    columns += [outputs["model"][picked], ev.contour_images(outputs["model"][picked])]
    labels = ["photo", *(["baseline"] if "baseline" in outputs else []), "model", "FDoG of model"]
    grid = ev.figure_grid(photos[picked], columns, labels)
    save_gray(out / "fig7.png", grid)
    write_json(out / "metrics.json", report)
    info(f"wrote {out / 'metrics.json'} and {out / 'fig7.png'}")


@click.command("avatar")
@click.argument("photo", type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=Path("avatar.png"), show_default=True)
@click.option("--model", type=click.Path(path_type=Path), default=None, help="Model or run folder (default: shipped).")
@click.option("--no-align", is_flag=True, help="Use the whole (centre-cropped) image; no face detection.")
@click.option("--aligned-out", type=click.Path(dir_okay=False, path_type=Path), default=None, help="Also save the aligned face.")
def avatar_command(photo: Path, out: Path, model: Path | None, no_align: bool, aligned_out: Path | None) -> None:
    """Turn a face photo into a cartoon avatar (grayscale PNG)."""
    from robocodraw.face import align_face, prepare_unaligned
    from robocodraw.images import load_rgb, save_gray
    from robocodraw.style import load_default_model, load_generator, photo_to_avatar

    image = load_rgb(photo)
    net = load_generator(model) if model else load_default_model()
    frame = prepare_unaligned(image) if no_align else align_face(image).image
    if aligned_out:
        save_gray(aligned_out, frame)
    save_gray(out, photo_to_avatar(frame, net))
    info(f"wrote {out}")
