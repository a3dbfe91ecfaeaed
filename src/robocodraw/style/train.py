# Over 450 lines: the configuration, losses, trainer and checkpoints of one training loop (networks and data are apart).
"""AvatarGAN training: two-stream CycleGAN (whole image + fixed facial area), or vanilla CycleGAN.

L = alpha (L_adv(whole) + lambda L_cyc(whole)) + (1 - alpha) (L_adv(face) + lambda L_cyc(face))
(the authors' code; ``stream_weighted_adversarial=False`` gives the paper's
L = L_adv(whole) + L_adv(face) + lambda (alpha L_cyc(whole) + (1 - alpha) L_cyc(face))),
with G_XY / G_YX shared by both streams and four discriminators D_X0, D_Y0 (whole) and D_X1, D_Y1
(facial area). With the facial stream off, L = L_adv(whole) + lambda * L_cyc(whole): CycleGAN.
"""

from __future__ import annotations

import csv
import dataclasses
import enum
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as nnf
from torch import nn

from robocodraw.errors import RobocodrawError
from robocodraw.face.align import AlignConfig, facial_crop
from robocodraw.style import checkpoints as ckpt
from robocodraw.style.data import align_photos, cached_frames, image_grid, list_images, load_frames, split_people
from robocodraw.style.networks import GeneratorConfig, PatchDiscriminator, ResnetGenerator, Upsample, init_weights

CHECKPOINT_FORMAT = "robocodraw-avatargan-checkpoint-1"
DISCRIMINATORS = ("D_X0", "D_Y0", "D_X1", "D_Y1")


class GanLoss(enum.Enum):
    """Adversarial loss: least squares (LSGAN, default) or the paper's log form (vanilla GAN)."""

    LSGAN = "lsgan"
    VANILLA = "vanilla"


class Preset(enum.Enum):
    """Network sizes: ``paper`` (256², 9 blocks, ngf 64), ``small`` (sized for 2 CPU cores), ``tiny`` (tests)."""

    PAPER = "paper"
    SMALL = "small"
    TINY = "tiny"


@dataclass(frozen=True)
class TrainConfig:
    """Everything that defines a training run (stored in its checkpoints and the exported model).

    Attributes
    ----------
    size : int
        Network input side (multiple of 4).
    ngf, ndf : int
        Generator / discriminator base filters.
    n_blocks : int
        Residual blocks in each generator.
    steps : int
        Training steps (batch 1 per process); the learning rate decays linearly over the second half.
    facial_stream : bool
        AvatarGAN's facial-area stream; off gives vanilla CycleGAN.
    alpha, lam : float
        Weight of the whole-image cycle loss against the facial one, and of cycle against adversarial.
    gan_loss : str
        ``"lsgan"`` or ``"vanilla"`` (:class:`GanLoss` values).
    stream_weighted_adversarial : bool
        Weight each stream's adversarial loss like its cycle loss (alpha, 1 - alpha), as the
        authors' code does: ``alpha (adv0 + lam cyc0) + (1 - alpha) (adv1 + lam cyc1)``. Off: the
        paper's ``adv0 + adv1 + lam (alpha cyc0 + (1 - alpha) cyc1)``, where the whole-image
        adversarial term weighs ``1 / alpha`` times more against its cycle term than in the
        authors' form. Ignored without the facial stream.
    pool_size : int
        Image pool of generated images shown to each discriminator.
    lr, beta1 : float
        Adam settings.
    jitter : float
        Images are resized to ``round(size * jitter)`` and randomly cropped back to ``size``.
    n_test_people : int
        People held out of training for evaluation.
    seed : int
    bf16 : bool
        bf16 autocast (CPU with AMX, recent GPUs).
    threads : int
        torch CPU threads (0: torch's default).
    log_every, sample_every, checkpoint_every : int
        Steps between loss rows, sample grids and checkpoints.
    upsample : str
        Generator upsampling, an :class:`Upsample` value: ``"nearest"`` (+ conv, no checkerboard)
        or ``"transpose"`` (CycleGAN's transposed convolution; the default, the shipped model's).
    snapshot_every : int
        Steps between generator snapshots kept in ``snapshots/`` (for choosing a checkpoint by
        evaluation); 0 keeps none.
    """

    size: int = 128
    ngf: int = 32
    ndf: int = 32
    n_blocks: int = 4
    steps: int = 5000
    facial_stream: bool = True
    alpha: float = 0.2
    lam: float = 10.0
    gan_loss: str = GanLoss.LSGAN.value
    stream_weighted_adversarial: bool = True
    pool_size: int = 50
    lr: float = 2e-4
    beta1: float = 0.5
    jitter: float = 1.12
    n_test_people: int = 24
    seed: int = 0
    bf16: bool = True
    threads: int = 0
    log_every: int = 25
    sample_every: int = 250
    checkpoint_every: int = 250
    upsample: str = Upsample.TRANSPOSE.value
    snapshot_every: int = 1000

    def generator_config(self) -> GeneratorConfig:
        """Shape of G_XY and G_YX."""
        return GeneratorConfig(ngf=self.ngf, n_blocks=self.n_blocks, upsample=Upsample(self.upsample))


#: Fields that checkpoints written before they existed lack, with the behaviour those runs had.
LEGACY_DEFAULTS: dict[str, Any] = {"upsample": Upsample.TRANSPOSE.value, "snapshot_every": 0}

#: Options that earlier versions had and no shipped model used, with the value that turned each
#: off. A checkpoint that stores one at that value resumes without it; any other value is refused
#: (this version cannot train it). docs/avatargan.md, "Training notes", says what they did.
RETIRED_OPTIONS: dict[str, Any] = {"diff_augment": False, "edge_fakes": 0.0, "likeness": 0.0, "whole_likeness": 0.0}


PRESETS: dict[Preset, dict[str, int]] = {
    Preset.PAPER: {"size": 256, "ngf": 64, "ndf": 64, "n_blocks": 9},
    Preset.SMALL: {"size": 128, "ngf": 32, "ndf": 32, "n_blocks": 4},
    Preset.TINY: {"size": 32, "ngf": 4, "ndf": 4, "n_blocks": 1},
}


def preset_config(preset: Preset, **overrides: Any) -> TrainConfig:
    """A :class:`TrainConfig` with a preset's network sizes and any other fields overridden."""
    return TrainConfig(**{**PRESETS[preset], **overrides})


@dataclass
class Domains:
    """Training images as float tensors in [-1, 1], shape (N, 1, L, L) at the jitter load size."""

    photos: torch.Tensor
    photo_faces: torch.Tensor
    avatars: torch.Tensor
    avatar_faces: torch.Tensor
    test_photos: np.ndarray
    test_people: list[str]


def to_tensor(frames: np.ndarray, side: int) -> torch.Tensor:
    """uint8 frames (N, S, S) -> float tensor (N, 1, side, side) in [-1, 1]."""
    x = torch.from_numpy(np.ascontiguousarray(frames)).float().div_(127.5).sub_(1.0).unsqueeze(1)
    if x.shape[-1] != side:
        x = nnf.interpolate(x, size=(side, side), mode="bilinear", align_corners=False, antialias=True)
    return x


def to_uint8(x: torch.Tensor) -> np.ndarray:
    """Tensor (..., H, W) in [-1, 1] -> uint8 array (H, W) of the first image."""
    image = x.detach().float().reshape(-1, *x.shape[-2:])[0]
    return ((image.clamp(-1, 1) + 1.0) * 127.5).round().byte().cpu().numpy()


def load_domains(faces: Path, avatars: Path, config: TrainConfig, cache: Path | None, log: Callable[[str], None]) -> Domains:
    """Align the training photos (person-based split), load the avatars, and build the four image sets."""
    align = AlignConfig()
    photo_paths = list_images(faces, "face photo")
    train_paths, test_paths, test_people = split_people(photo_paths, faces, config.n_test_people, config.seed)

    def build(paths: list[Path]) -> Callable[[], tuple[np.ndarray, list[str]]]:
        def run() -> tuple[np.ndarray, list[str]]:
            frames, kept = align_photos(paths, align)
            return frames, [str(p) for p in kept]

        return run

    key = f"landmarks-s{config.seed}-t{config.n_test_people}-{len(photo_paths)}"
    if cache is None:
        train_frames, _ = build(train_paths)()
        test_frames, _ = build(test_paths)()
    else:
        train_frames, _ = cached_frames(cache / f"photos-train-{key}.npz", build(train_paths))
        test_frames, _ = cached_frames(cache / f"photos-test-{key}.npz", build(test_paths))
    avatar_frames = load_frames(list_images(avatars, "avatar"), align.size)
    log(
        f"{len(train_frames)} training photos ({len(train_paths) - len(train_frames)} without a usable face), "
        f"{len(test_frames)} held-out photos of {len(test_people)} people, {len(avatar_frames)} avatars"
    )
    load = round(config.size * config.jitter) // 2 * 2
    return Domains(
        photos=to_tensor(train_frames, load),
        photo_faces=to_tensor(facial_crop(train_frames), load),
        avatars=to_tensor(avatar_frames, load),
        avatar_faces=to_tensor(facial_crop(avatar_frames), load),
        test_photos=test_frames,
        test_people=test_people,
    )


class ImagePool:
    """The CycleGAN history of generated images (Shrivastava et al.): half the time an old one."""

    def __init__(self, size: int):
        self.size = size
        self.images: list[torch.Tensor] = []

    def query(self, image: torch.Tensor, rng: np.random.Generator) -> torch.Tensor:
        """Store ``image`` and return it or, with probability 0.5 once full, a stored one it replaces."""
        image = image.detach()
        if self.size == 0:
            return image
        if len(self.images) < self.size:
            self.images.append(image.clone())
            return image
        if rng.random() < 0.5:
            index = int(rng.integers(self.size))
            old = self.images[index]
            self.images[index] = image.clone()
            return old
        return image


def gan_loss(prediction: torch.Tensor, real: bool, kind: GanLoss) -> torch.Tensor:
    """Adversarial loss of discriminator logits against an all-real or all-fake target."""
    prediction = prediction.float()
    target = torch.ones_like(prediction) if real else torch.zeros_like(prediction)
    if kind is GanLoss.LSGAN:
        return nnf.mse_loss(prediction, target)
    return nnf.binary_cross_entropy_with_logits(prediction, target)


@dataclass
class Models:
    """Both generators, the discriminators in use and their optimisers."""

    g_xy: ResnetGenerator
    g_yx: ResnetGenerator
    discriminators: dict[str, PatchDiscriminator]
    opt_g: torch.optim.Adam
    opt_d: torch.optim.Adam

    def tensors(self) -> dict[str, torch.Tensor]:
        """All weights and optimiser tensors, prefixed by network name."""
        out = {**ckpt.module_tensors("G_XY", self.g_xy), **ckpt.module_tensors("G_YX", self.g_yx)}
        for name, disc in self.discriminators.items():
            out.update(ckpt.module_tensors(name, disc))
        return out


def build_models(config: TrainConfig, device: torch.device) -> Models:
    """Networks initialised from ``config.seed``, on ``device``."""
    torch.manual_seed(config.seed)
    g_xy, g_yx = ResnetGenerator(config.generator_config()), ResnetGenerator(config.generator_config())
    names = DISCRIMINATORS if config.facial_stream else DISCRIMINATORS[:2]
    discriminators = {name: PatchDiscriminator(config.ndf) for name in names}
    for net in (g_xy, g_yx, *discriminators.values()):
        init_weights(net)
        net.to(device)
    betas = (config.beta1, 0.999)
    opt_g = torch.optim.Adam([*g_xy.parameters(), *g_yx.parameters()], lr=config.lr, betas=betas)
    opt_d = torch.optim.Adam([p for d in discriminators.values() for p in d.parameters()], lr=config.lr, betas=betas)
    return Models(g_xy, g_yx, discriminators, opt_g, opt_d)


def learning_rate(config: TrainConfig, step: int) -> float:
    """Constant for the first half of the steps, then linear decay towards zero."""
    half = config.steps // 2
    if step < half:
        return config.lr
    return config.lr * max(0.0, (config.steps - step) / max(1, config.steps - half + 1))


def _sample(images: torch.Tensor, size: int, rng: np.random.Generator, device: torch.device) -> torch.Tensor:
    """One random image, randomly cropped to ``size`` and flipped with probability 0.5."""
    image = images[int(rng.integers(len(images)))]
    load = image.shape[-1]
    top, left = (int(rng.integers(load - size + 1)) for _ in range(2))
    image = image[:, top : top + size, left : left + size]
    if rng.random() < 0.5:
        image = image.flip(-1)
    return image.unsqueeze(0).to(device)


def _allreduce(parameters: list[nn.Parameter]) -> None:
    """Average gradients over DDP processes (no-op when training in one process)."""
    import torch.distributed as dist

    if not (dist.is_available() and dist.is_initialized()):
        return
    world = dist.get_world_size()
    for p in parameters:
        if p.grad is not None:
            dist.all_reduce(p.grad)
            p.grad.div_(world)


@dataclass
class Trainer:
    """One run: models, data, pools; :meth:`step` does one generator and one discriminator update."""

    config: TrainConfig
    models: Models
    domains: Domains
    device: torch.device
    rank: int = 0

    def __post_init__(self) -> None:
        self.pools = {name: ImagePool(self.config.pool_size) for name in self.models.discriminators}
        self.kind = GanLoss(self.config.gan_loss)

    def _autocast(self):
        return torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=self.config.bf16)

    def step(self, step: int) -> dict[str, float]:
        """Train on one random photo and one random avatar (and their facial areas); returns the losses."""
        cfg, m = self.config, self.models
        rng = np.random.default_rng([cfg.seed, self.rank, step])
        lr = learning_rate(cfg, step)
        for opt in (m.opt_g, m.opt_d):
            for group in opt.param_groups:
                group["lr"] = lr
        streams = [("0", self.domains.photos, self.domains.avatars)]
        if cfg.facial_stream:
            streams.append(("1", self.domains.photo_faces, self.domains.avatar_faces))
        batches = {s: (_sample(xs, cfg.size, rng, self.device), _sample(ys, cfg.size, rng, self.device)) for s, xs, ys in streams}

        for disc in m.discriminators.values():
            disc.requires_grad_(False)
        losses: dict[str, float] = {}
        fakes: dict[str, tuple[torch.Tensor, torch.Tensor]] = {}
        with self._autocast():
            advs: dict[str, torch.Tensor] = {}
            cycles: dict[str, torch.Tensor] = {}
            for s, (x, y) in batches.items():
                fake_y, fake_x = m.g_xy(x), m.g_yx(y)
                adv = gan_loss(m.discriminators["D_Y" + s](fake_y), True, self.kind) + gan_loss(
                    m.discriminators["D_X" + s](fake_x), True, self.kind
                )
                cyc = (m.g_yx(fake_y).float() - x).abs().mean() + (m.g_xy(fake_x).float() - y).abs().mean()
                advs[s], cycles[s] = adv, cyc
                fakes[s] = (fake_x, fake_y)
                losses[f"adv_{s}"], losses[f"cyc_{s}"] = adv.item(), cyc.item()
            if not cfg.facial_stream:
                loss_g = advs["0"] + cfg.lam * cycles["0"]
            elif cfg.stream_weighted_adversarial:
                loss_g = cfg.alpha * (advs["0"] + cfg.lam * cycles["0"]) + (1 - cfg.alpha) * (advs["1"] + cfg.lam * cycles["1"])
            else:
                loss_g = advs["0"] + advs["1"] + cfg.lam * (cfg.alpha * cycles["0"] + (1 - cfg.alpha) * cycles["1"])
        m.opt_g.zero_grad(set_to_none=True)
        loss_g.backward()
        g_params = [p for group in m.opt_g.param_groups for p in group["params"]]
        _allreduce(g_params)
        m.opt_g.step()
        losses["G"] = loss_g.item()

        for disc in m.discriminators.values():
            disc.requires_grad_(True)
        m.opt_d.zero_grad(set_to_none=True)
        with self._autocast():
            loss_d = 0.0
            for s, (x, y) in batches.items():
                fake_x, fake_y = fakes[s]
                for name, real, fake in (("D_X" + s, x, fake_x), ("D_Y" + s, y, fake_y)):
                    disc = m.discriminators[name]
                    pooled = self.pools[name].query(fake, rng)
                    fake_loss = gan_loss(disc(pooled), False, self.kind)
                    d = 0.5 * (gan_loss(disc(real), True, self.kind) + fake_loss)
                    losses[name] = d.item()
                    loss_d = loss_d + d
        loss_d.backward()
        _allreduce([p for group in m.opt_d.param_groups for p in group["params"]])
        m.opt_d.step()
        losses["lr"] = lr
        return losses

    @torch.inference_mode()
    def sample_grid(self, count: int = 6) -> np.ndarray:
        """Held-out photos, G_XY(photo), G_YX(G_XY(photo)); training avatars, G_YX(avatar), cycle."""
        m = self.models
        m.g_xy.eval(), m.g_yx.eval()
        size = self.config.size
        photos = to_tensor(self.domains.test_photos[:count], size).to(self.device)
        avatars = nnf.interpolate(self.domains.avatars[:count], size=(size, size), mode="bilinear", antialias=True).to(self.device)
        rows: list[list[np.ndarray]] = [[], [], [], [], [], []]
        for i in range(min(count, len(photos))):
            x = photos[i : i + 1]
            fy = m.g_xy(x)
            rows[0].append(to_uint8(x)), rows[1].append(to_uint8(fy)), rows[2].append(to_uint8(m.g_yx(fy)))
        for i in range(min(count, len(avatars))):
            y = avatars[i : i + 1]
            fx = m.g_yx(y)
            rows[3].append(to_uint8(y)), rows[4].append(to_uint8(fx)), rows[5].append(to_uint8(m.g_xy(fx)))
        m.g_xy.train(), m.g_yx.train()
        return image_grid(rows, size)

    def checkpoint_tensors_and_info(self, step: int) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
        """Everything needed to resume after ``step`` steps, split into tensors and JSON."""
        m = self.models
        tensors = m.tensors()
        opt_info = {}
        for name, opt in (("opt_G", m.opt_g), ("opt_D", m.opt_d)):
            t, plain = ckpt.optimizer_state(name, opt)
            tensors.update(t)
            opt_info[name] = plain
        for name, pool in self.pools.items():
            if pool.images:
                tensors[f"pool.{name}"] = torch.cat(pool.images)
        return tensors, {**self.checkpoint_info(step), "optimizers": opt_info}

    def checkpoint_info(self, step: int) -> dict[str, Any]:
        """The JSON part of a checkpoint after ``step`` steps, without optimizer state."""
        return {
            "format": CHECKPOINT_FORMAT,
            "step": step,
            "config": dataclasses.asdict(self.config),
            "optimizers": {},
            "test_people": self.domains.test_people,
        }

    def restore(self, tensors: dict[str, torch.Tensor], info: dict[str, Any], source: Path) -> int:
        """Load a checkpoint made by :meth:`checkpoint_tensors_and_info`; returns its step."""
        m = self.models
        ckpt.load_module(m.g_xy, tensors, "G_XY", source)
        ckpt.load_module(m.g_yx, tensors, "G_YX", source)
        for name, disc in m.discriminators.items():
            ckpt.load_module(disc, tensors, name, source)
        for name, opt in (("opt_G", m.opt_g), ("opt_D", m.opt_d)):
            ckpt.load_optimizer_state(opt, name, tensors, info["optimizers"][name], source)
        for name, pool in self.pools.items():
            stored = tensors.get(f"pool.{name}")
            pool.images = [] if stored is None else [img.unsqueeze(0).to(self.device) for img in stored]
        return int(info["step"])


def _distributed() -> tuple[int, int]:
    """Rank and world size, initialising torch.distributed when started by torchrun."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return 0, 1
    import torch.distributed as dist

    if not dist.is_initialized():
        dist.init_process_group(backend="nccl" if torch.cuda.is_available() else "gloo")
    return dist.get_rank(), world


def _load_domains_once(faces: Path, avatars: Path, config: TrainConfig, cache: Path, log, world: int) -> Domains:
    """Rank 0 aligns the photos into the cache first; the other processes then read it."""
    if world <= 1:
        return load_domains(faces, avatars, config, cache, log)
    import torch.distributed as dist

    if dist.get_rank() == 0:
        domains = load_domains(faces, avatars, config, cache, log)
        dist.barrier()
        return domains
    dist.barrier()
    return load_domains(faces, avatars, config, cache, log)


def _device(rank: int) -> torch.device:
    if torch.cuda.is_available():
        local = int(os.environ.get("LOCAL_RANK", rank))
        torch.cuda.set_device(local)
        return torch.device("cuda", local)
    return torch.device("cpu")


def stored_config(stored: Any, source: Path) -> TrainConfig:
    """The training configuration stored in a checkpoint, as this version runs it.

    Fields that the checkpoint's version did not have yet take their :data:`LEGACY_DEFAULTS`;
    :data:`RETIRED_OPTIONS` at their neutral value are dropped.

    Parameters
    ----------
    stored : dict
        The ``"config"`` entry of ``checkpoint.json``.
    source : Path
        The file it comes from, for the error messages.

    Returns
    -------
    TrainConfig

    Raises
    ------
    RobocodrawError
        A retired option at any other value (the run cannot be continued the way it was
        trained), or fields this version does not know.
    """
    if not isinstance(stored, dict):
        raise RobocodrawError(f"{source} has a configuration this version cannot read")
    fields = dict(stored)
    for name, neutral in RETIRED_OPTIONS.items():
        value = fields.pop(name, neutral)
        if value != neutral:
            raise RobocodrawError(f"{source} was trained with the retired option {name}={value}; "
                                  "this version cannot resume it (train a new run in another folder)")
    try:
        return TrainConfig(**{**LEGACY_DEFAULTS, **fields})
    except TypeError:
        raise RobocodrawError(f"{source} has a configuration this version cannot read") from None


def check_config(config: TrainConfig) -> None:
    """Refuse configurations the networks cannot run with, in one line."""
    if config.size < 16 or config.size % 4:
        raise RobocodrawError(f"network size must be a multiple of 4 and at least 16, got {config.size}")
    if config.steps <= 0:
        raise RobocodrawError(f"steps must be positive, got {config.steps}")
    if not 0.0 <= config.alpha <= 1.0:
        raise RobocodrawError(f"alpha must be in [0, 1], got {config.alpha}")
    if config.jitter < 1.0:
        raise RobocodrawError(f"jitter must be at least 1, got {config.jitter}")
    GanLoss(config.gan_loss)


def train(
    config: TrainConfig,
    faces: str | os.PathLike,
    avatars: str | os.PathLike,
    out: str | os.PathLike,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Train AvatarGAN (or CycleGAN with ``facial_stream=False``) and keep checkpoints in ``out``.

    Parameters
    ----------
    config : TrainConfig
    faces, avatars : path-like
        Folders of face photos (split by person) and avatar images.
    out : path-like
        Run folder: ``checkpoint.safetensors`` + ``checkpoint.json``, ``losses.csv``,
        ``samples/step_NNNNNN.png``, ``tensorboard/``, ``cache/`` (aligned photos).
    resume : bool
        Continue from the run folder's checkpoint: its configuration (read by
        :func:`stored_config`) wins, except ``steps`` (the new total; the learning-rate schedule
        follows it) and ``threads``.
    progress : callable, optional
        ``progress(step, total)`` after every step.
    log : callable
        Receives one line per ``log_every`` steps (losses, step time, time remaining).

    Returns
    -------
    dict
        ``{"steps": done, "seconds": wall time, "last": last losses}``.
    """
    out = Path(out)
    rank, world = _distributed()
    device = _device(rank)
    tensors = info = None
    if resume:
        tensors, info, config = _resumed(out, config)
    check_config(config)
    if config.threads > 0:
        torch.set_num_threads(config.threads)
    if device.type == "cuda":  # CPU kernels are deterministic already (and this import costs seconds)
        torch.use_deterministic_algorithms(True, warn_only=True)
    say = log if rank == 0 else (lambda _message: None)
    domains = _load_domains_once(Path(faces), Path(avatars), config, out / "cache", say, world)
    trainer = Trainer(config, build_models(config, device), domains, device, rank)
    start = 0
    if tensors is not None:
        start = trainer.restore(tensors, info, out / "checkpoint.safetensors")
        say(f"resumed from step {start}")
    if rank == 0:
        (out / "samples").mkdir(parents=True, exist_ok=True)
    writer = _tensorboard(out / "tensorboard") if rank == 0 else None
    csv_path = out / "losses.csv"
    sums: dict[str, float] = {}
    began = time.perf_counter()
    last: dict[str, float] = {}
    step = start
    try:
        for step in range(start, config.steps):
            last = trainer.step(step)
            for k, v in last.items():
                sums[k] = sums.get(k, 0.0) + v
            done = step + 1
            if progress is not None and rank == 0:
                progress(done, config.steps)
            if rank == 0 and (done % config.log_every == 0 or done == config.steps):
                n = config.log_every if done % config.log_every == 0 else done % config.log_every
                _log_losses(csv_path, writer, say, config, done, (time.perf_counter() - began) / (done - start), {k: v / n for k, v in sums.items()})
                sums = {}
            if rank == 0:
                _keep(out, trainer, writer, config, done)
    finally:
        if writer is not None:
            writer.close()
    done = config.steps if start < config.steps else start
    if not all(math.isfinite(v) for v in last.values()):
        raise RobocodrawError(f"training diverged (non-finite loss at step {step + 1}); lower the learning rate")
    return {"steps": done, "seconds": time.perf_counter() - began, "last": last}


def _resumed(out: Path, config: TrainConfig) -> tuple[dict, dict, TrainConfig]:
    """The checkpoint's tensors and info, and the stored configuration with ``config``'s steps and threads."""
    tensors, info = ckpt.read_checkpoint(out)
    if info.get("format") != CHECKPOINT_FORMAT:
        raise RobocodrawError(f"{out / 'checkpoint.json'} is not a robocodraw AvatarGAN checkpoint")
    stored = stored_config(info.get("config"), out / "checkpoint.json")
    if config.steps <= int(info["step"]):
        raise RobocodrawError(f"{out} is already at step {info['step']}; set steps above {info['step']} to train on")
    return tensors, info, dataclasses.replace(stored, steps=config.steps, threads=config.threads)


def _log_losses(csv_path: Path, writer, say: Callable[[str], None], config: TrainConfig, done: int, per_step: float,
                means: dict[str, float]) -> None:
    """One row of mean losses in ``losses.csv``, TensorBoard and the log."""
    _append_csv(csv_path, done, per_step, means)
    if writer is not None:
        for k, v in means.items():
            writer.add_scalar(f"loss/{k}" if k != "lr" else "lr", v, done)
    eta = per_step * (config.steps - done)
    say(
        f"step {done}/{config.steps}  G {means['G']:.3f}  cyc {means['cyc_0']:.3f}"
        + (f"/{means['cyc_1']:.3f}" if "cyc_1" in means else "")
        + f"  {per_step:.2f} s/step  ETA {eta / 60:.0f} min"
    )


def _keep(out: Path, trainer: Trainer, writer, config: TrainConfig, done: int) -> None:
    """The sample grid, checkpoint and snapshot that are due after ``done`` steps."""
    last = done == config.steps
    if done % config.sample_every == 0 or last:
        from robocodraw.images import save_gray

        grid = trainer.sample_grid()
        save_gray(out / "samples" / f"step_{done:06d}.png", grid)
        if writer is not None:
            writer.add_image("samples", grid, done, dataformats="HW")
    if done % config.checkpoint_every == 0 or last:
        ckpt.save_checkpoint(out, *trainer.checkpoint_tensors_and_info(done))
    if config.snapshot_every > 0 and done % config.snapshot_every == 0:
        save_snapshot(out, trainer, done)


def save_snapshot(out: Path, trainer: Trainer, step: int) -> Path:
    """Keep both generators after ``step`` steps as ``snapshots/step_NNNNNN/``, an exportable run folder."""
    folder = out / "snapshots" / f"step_{step:06d}"
    m = trainer.models
    generators = {**ckpt.module_tensors("G_XY", m.g_xy), **ckpt.module_tensors("G_YX", m.g_yx)}
    ckpt.save_checkpoint(folder, generators, trainer.checkpoint_info(step))
    return folder


def _append_csv(path: Path, step: int, per_step: float, means: dict[str, float]) -> None:
    fields = ["step", "seconds_per_step", "G", "adv_0", "cyc_0", "adv_1", "cyc_1", *DISCRIMINATORS, "lr"]
    new = not path.exists()
    if not new:  # a resumed run keeps the columns its file began with
        with path.open(newline="") as handle:
            fields = next(csv.reader(handle), fields)
    with path.open("a", newline="") as handle:
        writer = csv.writer(handle)
        if new:
            writer.writerow(fields)
        row = {"step": step, "seconds_per_step": round(per_step, 4), **means}
        writer.writerow(["" if row.get(f) is None else (f"{row[f]:.6g}" if isinstance(row[f], float) else row[f]) for f in fields])


def _tensorboard(folder: Path):
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        return None
    return SummaryWriter(str(folder))
