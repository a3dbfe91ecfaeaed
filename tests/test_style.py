"""Style stage: face alignment, avatars, AvatarGAN training, checkpoints, inference, evaluation."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import SAMPLE_PHOTO, run_cli

from robocodraw.errors import RobocodrawError
from robocodraw.evaluation.gan import likeness
from robocodraw.face import AlignConfig, align_face, facial_crop
from robocodraw.images import load_gray, load_rgb, save_gray
from robocodraw.style import AvatarPostProcessing, load_default_model, load_generator, photo_to_avatar
from robocodraw.style.avatars import make_avatars
from robocodraw.style.data import person_id, split_people
from robocodraw.style.torch_generator import export_model, load_torch_generator
from robocodraw.style.train import Preset, preset_config, train

FACES = ("london/neutral/001_03.jpg", "london/smiling/005_08.jpg", "canada/003f.jpg")


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory, shared_dir) -> tuple[Path, Path]:
    """Five photos of three people (two of them twice) and four avatars."""
    root = tmp_path_factory.mktemp("style-data")
    faces = root / "faces"
    for name in (*FACES, "london/neutral/005_03.jpg", "london/smiling/001_08.jpg"):
        (faces / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(shared_dir / "data/faces" / name, faces / name)
    make_avatars(4, root / "avatars", seed=3)
    return faces, root / "avatars"


@pytest.mark.parametrize("name", FACES)
def test_align_puts_eyes_and_nose_on_the_avatar_positions(shared_dir, name):
    config = AlignConfig()
    aligned = align_face(load_rgb(shared_dir / "data/faces" / name), config=config)
    assert aligned.image.shape == (config.size, config.size) and aligned.image.dtype == np.uint8
    eyes = aligned.to_frame(aligned.landmarks.eyes)
    target = np.array([config.eye_left, config.eye_right]) * config.size
    # eyes within 4 px of the avatar's, level; the nose between the avatar's nose and mouth
    assert np.abs(eyes - target).max() < 4.0
    nose = aligned.to_frame(aligned.landmarks.nose)[0]
    assert abs(nose[0] - config.nose[0] * config.size) < 4 and config.nose[1] * config.size - 2 < nose[1] < 150
    # the pupils marked by hand in the .tem file (neutral photos) land within 6 px of the avatar's eyes
    tem_path = (shared_dir / "data/faces" / name).with_suffix(".tem")
    tem = tem_path.read_text().split("\n") if tem_path.exists() else ["", "0 0", "0 0"]
    pupils = aligned.to_frame(np.array([[float(v) for v in tem[i].split()] for i in (1, 2)]))
    pupils = pupils[np.argsort(pupils[:, 0])]
    assert not tem_path.exists() or np.abs(pupils - target).max() < 6.0
    # the face is found again where it was put: the alignment is consistent
    again = align_face(aligned.image, config=AlignConfig(remove_background=False))
    assert np.abs(again.to_frame(again.landmarks.eyes) - target).max() < 4.0  # the mesh on the small gray frame: within 4 px
    # background to white: the top corners are white, the face centre is not
    img = aligned.image
    assert img[:10, :10].mean() > 250 and img[:10, -10:].mean() > 250
    x, y, w, h = aligned.box
    assert img[y + h // 2, x + w // 2] < 230
    assert facial_crop(img).shape == (112, 112)


def test_similarity_transform_recovers_a_known_one():
    from robocodraw.face.align import similarity_transform

    rng = np.random.default_rng(0)
    source = rng.uniform(0, 500, (3, 2))
    angle, scale, shift = 0.3, 0.47, np.array([12.0, -30.0])
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    target = source @ (scale * rotation).T + shift
    matrix = similarity_transform(source, target, np.array([1.0, 1.0, 0.5]))
    np.testing.assert_allclose(matrix[:, :2], scale * rotation, atol=1e-9)
    np.testing.assert_allclose(matrix[:, 2], shift, atol=1e-7)


def test_no_face_and_small_face_errors():
    rng = np.random.default_rng(0)
    with pytest.raises(RobocodrawError, match="no face"):
        align_face(rng.integers(0, 255, (300, 300), dtype=np.uint8))
    photo = load_gray(SAMPLE_PHOTO)
    import cv2

    canvas = np.full((400, 400), 200, np.uint8)
    canvas[100:300, 100:300] = cv2.resize(photo, (200, 200), interpolation=cv2.INTER_AREA)
    with pytest.raises(RobocodrawError, match="too small"):
        align_face(canvas, config=AlignConfig(min_face=120))


def test_person_split_keeps_both_photos_of_a_person_together(tiny_data):
    faces, _ = tiny_data
    paths = sorted(faces.rglob("*.jpg"))
    assert person_id(faces / "london/neutral/005_03.jpg", faces) == person_id(faces / "london/smiling/005_08.jpg", faces)
    for seed in range(6):
        train_paths, test_paths, people = split_people(paths, faces, 1, seed)
        assert len(people) == 1 and len(train_paths) + len(test_paths) == len(paths)
        assert not {person_id(p, faces) for p in train_paths} & set(people)


def test_avatars_are_gray_on_white_and_differ(tiny_data):
    _, avatars = tiny_data
    images = [load_gray(p) for p in sorted(avatars.glob("*.png"))]
    assert len(images) == 4 and all(i.shape == (256, 256) for i in images)
    assert all(i[:8, :8].min() == 255 for i in images)
    assert min(np.abs(images[0].astype(int) - i).mean() for i in images[1:]) > 5


def test_training_losses_finite_checkpoint_roundtrip_and_resume(tiny_data, tmp_path):
    faces, avatars = tiny_data
    config = preset_config(Preset.TINY, steps=4, n_test_people=1, log_every=2, sample_every=2, checkpoint_every=2, seed=1)
    straight = train(config, faces, avatars, tmp_path / "a", log=lambda _: None)
    assert straight["steps"] == 4 and all(math.isfinite(v) for v in straight["last"].values())
    assert (tmp_path / "a/samples/step_000004.png").exists()
    assert len((tmp_path / "a/losses.csv").read_text().splitlines()) == 3

    def interrupt(done: int, total: int) -> None:
        if done == 3:
            raise KeyboardInterrupt

    shutil.copytree(tmp_path / "a/cache", tmp_path / "b/cache")  # the same aligned photos, aligned once
    with pytest.raises(KeyboardInterrupt):
        train(config, faces, avatars, tmp_path / "b", progress=interrupt, log=lambda _: None)
    assert json.loads((tmp_path / "b/checkpoint.json").read_text())["step"] == 2
    train(config, faces, avatars, tmp_path / "b", resume=True, log=lambda _: None)
    a = load_torch_generator(tmp_path / "a").generator.module.state_dict()
    b = load_torch_generator(tmp_path / "b").generator.module.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a), "resuming must continue exactly where the run stopped"
    # the exported model runs on ONNX Runtime (no torch) and gives nearly the same avatar as the fp32 checkpoint
    model = export_model(tmp_path / "a", tmp_path / "model")
    assert (model / "g_xy.onnx").exists() and (model / "g_yx.onnx").exists()
    exported = load_generator(model)
    assert type(exported.generator).__name__ == "OnnxGenerator"
    frame = np.random.default_rng(0).integers(0, 255, (64, 64), dtype=np.uint8)
    out16 = photo_to_avatar(frame, exported).astype(int)
    out32 = photo_to_avatar(frame, load_generator(tmp_path / "a")).astype(int)
    assert out16.shape == (64, 64) and np.abs(out16 - out32).mean() < 2.0


def test_corrupt_and_mismatched_checkpoints_give_one_line_errors(tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(load_default_model().source.parent, bad)
    (bad / "g_xy.safetensors").write_bytes(b"\x00garbage" * 10)
    (bad / "g_xy.onnx").unlink()  # a torch-only folder: loaded with PyTorch
    with pytest.raises(RobocodrawError, match="g_xy.safetensors"):
        load_generator(bad)
    mismatched = tmp_path / "mismatched"
    shutil.copytree(load_default_model().source.parent, mismatched)
    info = json.loads((mismatched / "model.json").read_text())
    info["config"]["ngf"] = info["config"]["ngf"] * 2
    (mismatched / "model.json").write_text(json.dumps(info))
    with pytest.raises(RobocodrawError, match="does not match") as excinfo:
        load_torch_generator(mismatched)
    assert "\n" not in str(excinfo.value)
    result = run_cli("avatar", str(tmp_path / "x.png"), "--model", str(bad))
    assert result.returncode == 2


def test_default_model_avatar_differs_per_person_and_is_mostly_white(shared_dir):
    model = load_default_model()
    avatars = [
        photo_to_avatar(align_face(load_rgb(shared_dir / "data/faces" / name)).image, model) for name in FACES
    ]
    for avatar in avatars:
        assert avatar.shape == (256, 256) and avatar.dtype == np.uint8
        corners = np.concatenate([avatar[:16, :48], avatar[:16, -48:]])
        assert corners.mean() > 200, "the top corners of the frame (background) should stay light"
    assert np.abs(avatars[0].astype(int) - avatars[2]).mean() > 5


def test_likeness_is_perfect_for_identity_and_near_chance_for_a_collapsed_model(shared_dir):
    names = (*FACES, "london/neutral/002_03.jpg", "london/neutral/003_03.jpg", "canada/008f.jpg")
    frames = np.stack([align_face(load_rgb(shared_dir / "data/faces" / n)).image for n in names])
    assert likeness(frames, frames).top1 == 1.0
    collapsed = np.repeat(frames[:1], len(frames), axis=0)
    assert likeness(frames, collapsed).top1 <= 0.5


def test_cli_avatar_and_errors(tmp_path, shared_dir):
    out = tmp_path / "avatar.png"
    result = run_cli("avatar", shared_dir / "data/faces/canada/003f.jpg", "--out", out)
    assert result.returncode == 0, result.stderr
    assert load_gray(out).shape == (256, 256)
    noise = tmp_path / "noise.png"
    save_gray(noise, np.random.default_rng(1).integers(0, 255, (200, 200), dtype=np.uint8))
    result = run_cli("avatar", noise, "--out", tmp_path / "n.png")
    assert result.returncode == 2 and "no face" in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    result = run_cli("avatar", noise, "--out", tmp_path / "n.png", "--no-align")
    assert result.returncode == 0, result.stderr


def test_cli_eval_gan_writes_metrics_and_grid(tiny_data, tmp_path):
    faces, avatars = tiny_data
    out = tmp_path / "eval"
    result = run_cli("eval-gan", "--baseline", load_default_model().source.parent, "--faces", faces, "--avatars", avatars, "--out", out)
    assert result.returncode == 0, result.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["model"]["likeness"]["n"] == 3  # none of the model's held-out people: every person is used
    for name in ("model", "baseline"):
        cycles = metrics[name]["cycle_losses"]
        assert all(0.0 <= v < 1.0 for v in cycles.values())
    assert metrics["model"]["cycle_losses"] == metrics["baseline"]["cycle_losses"]
    grid = load_gray(out / "fig7.png")
    assert grid.shape[1] == 4 * 128 + 3 * 2 and grid.shape[0] > 3 * 128


@pytest.mark.parametrize("facial, weighted", [(True, True), (True, False), (False, True)])
def test_generator_loss_combines_streams_as_configured(facial, weighted):
    from robocodraw.style.train import Domains, Trainer, build_models

    config = preset_config(Preset.TINY, steps=10, facial_stream=facial, stream_weighted_adversarial=weighted, bf16=False)
    images = torch.rand(3, 1, 36, 36) * 2 - 1
    domains = Domains(images, images, images.flip(-1), images.flip(-1), np.zeros((1, 64, 64), np.uint8), [])
    trainer = Trainer(config, build_models(config, torch.device("cpu")), domains, torch.device("cpu"))
    losses = trainer.step(0)
    assert all(math.isfinite(v) for v in losses.values())
    a, lam = config.alpha, config.lam
    if not facial:
        expected = losses["adv_0"] + lam * losses["cyc_0"]
        assert "D_X1" not in losses
    elif weighted:
        expected = a * (losses["adv_0"] + lam * losses["cyc_0"]) + (1 - a) * (losses["adv_1"] + lam * losses["cyc_1"])
    else:
        expected = losses["adv_0"] + losses["adv_1"] + lam * (a * losses["cyc_0"] + (1 - a) * losses["cyc_1"])
    assert losses["G"] == pytest.approx(expected, rel=1e-5)


def test_retired_training_options_resume_only_at_their_neutral_value(tmp_path):
    from robocodraw.style.train import RETIRED_OPTIONS, TrainConfig, stored_config

    source = tmp_path / "checkpoint.json"
    old = {**dataclasses.asdict(TrainConfig(steps=7)), **RETIRED_OPTIONS}
    assert stored_config(old, source) == TrainConfig(steps=7)
    for name, neutral in RETIRED_OPTIONS.items():
        used = {**old, name: 0.5 if neutral is not False else True}
        with pytest.raises(RobocodrawError, match=f"retired option {name}="):
            stored_config(used, source)
    with pytest.raises(RobocodrawError, match="cannot read"):
        stored_config({**old, "no_such_option": 1}, source)


def test_post_processing_refuses_a_sharpening_outside_its_range():
    for amount in (-0.1, 5.5, float("nan")):
        with pytest.raises(RobocodrawError, match="sharpen must be between 0 and 5"):
            AvatarPostProcessing(sharpen=amount)


def test_retired_training_flags_are_gone_from_the_command_line(tiny_data, tmp_path):
    faces, avatars = tiny_data
    result = run_cli("train", "--faces", faces, "--avatars", avatars, "--out", tmp_path / "run", "--preset", "tiny",
                     "--steps", "2", "--likeness", "0.5")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "--likeness" in result.stderr


@pytest.fixture(autouse=True, scope="module")
def _one_torch_thread():
    """Tiny networks run fastest on one thread, and a loaded 2-core machine makes two spin."""
    before, env = torch.get_num_threads(), os.environ.get("OMP_NUM_THREADS")
    torch.set_num_threads(1)
    os.environ["OMP_NUM_THREADS"] = "1"  # for the command-line subprocesses
    yield
    torch.set_num_threads(before)
    if env is None:
        os.environ.pop("OMP_NUM_THREADS", None)
    else:
        os.environ["OMP_NUM_THREADS"] = env


def test_second_photos_pair_each_person_with_another_photo(tiny_data):
    from robocodraw.evaluation.gan import held_out_photos, second_photos

    faces, _ = tiny_data
    first, people = held_out_photos(faces, [])
    others, index = second_photos(faces, people)
    assert people == ["canada/003f", "london/001", "london/005"]
    assert [people[i] for i in index] == ["london/001", "london/005"] and len(others) == 2
    # a person's two photos look more alike than two people's (the basis of the identity test)
    assert likeness(others, first[index]).top1 == 1.0


def test_several_faces_align_the_largest(shared_dir):
    import cv2

    big = load_rgb(shared_dir / "data/faces/london/neutral/001_03.jpg")
    small = load_rgb(shared_dir / "data/faces/canada/003f.jpg")
    canvas = np.full((460, 760, 3), 255, np.uint8)
    canvas[10:450, 10:450] = cv2.resize(big, (440, 440), interpolation=cv2.INTER_AREA)
    canvas[150:410, 500:695] = cv2.resize(small, (195, 260), interpolation=cv2.INTER_AREA)
    from robocodraw.face import detect_faces

    assert len(detect_faces(canvas)) == 2
    aligned = align_face(canvas, config=AlignConfig(remove_background=False))
    x, _, w, _ = aligned.source_box
    assert x + w <= 450 and w > 150, "the larger (left) face must be the one aligned"
    assert aligned.landmarks.faces == 2


def test_sharp_upscaling_keeps_a_flat_cartoon_crisp():
    import cv2

    from robocodraw.style.inference import upscale_sharp

    image = np.full((128, 128), 230, np.uint8)
    cv2.circle(image, (64, 64), 30, 40, -1)
    cubic = cv2.resize(image, (256, 256), interpolation=cv2.INTER_CUBIC).astype(np.float32)
    sharp = upscale_sharp(image, 256).astype(np.float32)

    def p99(x):
        return np.percentile(np.hypot(cv2.Sobel(x, cv2.CV_32F, 1, 0), cv2.Sobel(x, cv2.CV_32F, 0, 1)), 99)

    assert p99(sharp) > 1.1 * p99(cubic)
    assert np.abs(sharp - cubic).mean() < 3.0  # flat areas stay as they were


def test_facial_detail_changes_only_the_facial_area():
    from robocodraw.face.align import FACE_AREA

    frame = align_face(load_rgb(SAMPLE_PHOTO)).image
    model = load_default_model()
    bare = AvatarPostProcessing(auto_levels=False, flatten=False, flatten_face_skin=False)
    plain = photo_to_avatar(frame, model, post=dataclasses.replace(bare, facial_detail=False))
    detailed = photo_to_avatar(frame, model, post=bare)
    x0, y0, x1, y1 = (round(v * frame.shape[0]) for v in FACE_AREA)
    outside = np.ones(frame.shape, bool)
    outside[y0:y1, x0:x1] = False
    assert np.array_equal(plain[outside], detailed[outside])
    inner = (slice(y0 + 20, y1 - 20), slice(x0 + 20, x1 - 20))
    assert np.abs(plain[inner].astype(int) - detailed[inner]).mean() > 2


def test_instance_norm_computes_what_torch_instance_norm_does():
    from robocodraw.style.networks import InstanceNorm

    x = torch.randn(3, 16, 20, 24) * 4 + 2
    assert torch.allclose(InstanceNorm(16)(x), torch.nn.InstanceNorm2d(16)(x), atol=1e-5)
    y = InstanceNorm(16)(x)
    assert torch.allclose(y.mean(dim=(2, 3)), torch.zeros(3, 16), atol=1e-5)


def test_bfloat16_inference_gives_nearly_the_float32_avatar():
    from robocodraw.style.inference import default_model_dir

    frame = align_face(load_rgb(SAMPLE_PHOTO)).image
    fast = load_torch_generator(default_model_dir(), bfloat16=True)
    exact = load_torch_generator(default_model_dir())
    assert next(fast.generator.module.parameters()).dtype == torch.bfloat16 and fast.generator.bfloat16
    assert next(exact.generator.module.parameters()).dtype == torch.float32 and not exact.generator.bfloat16
    bare = AvatarPostProcessing(auto_levels=False, flatten=False, flatten_face_skin=False)
    a = photo_to_avatar(frame, fast, post=bare).astype(int)
    b = photo_to_avatar(frame, exact, post=bare).astype(int)
    assert a.dtype == b.dtype and a.shape == b.shape == (256, 256)
    assert 0 < np.abs(a - b).mean() < 1.0 and np.percentile(np.abs(a - b), 99) <= 4


def test_the_shipped_onnx_generator_draws_the_torch_avatars(shared_dir):
    """The inference file against the PyTorch weights it was exported from, on held-out photos, after post-processing."""
    from robocodraw.style.inference import default_model_dir

    onnx, reference = load_generator(default_model_dir()), load_torch_generator(default_model_dir())
    assert type(onnx.generator).__name__ == "OnnxGenerator" and onnx.source.name == "g_xy.onnx"
    for name in ("london/neutral/007_03.jpg", "london/smiling/013_08.jpg", "canada/020f.jpg"):
        frame = align_face(load_rgb(shared_dir / "data/faces" / name)).image
        difference = np.abs(photo_to_avatar(frame, onnx).astype(int) - photo_to_avatar(frame, reference))
        assert difference.max() <= 2, (name, difference.max())


def test_bad_inference_files_give_one_line_naming_the_file(tmp_path):
    from robocodraw.style.inference import default_model_dir

    broken = tmp_path / "broken"
    shutil.copytree(default_model_dir(), broken)
    data = (broken / "g_xy.onnx").read_bytes()
    (broken / "g_xy.onnx").write_bytes(data[: len(data) // 3])
    with pytest.raises(RobocodrawError, match="g_xy.onnx.*export-model") as excinfo:
        load_generator(broken)
    assert "\n" not in str(excinfo.value)
    resized = tmp_path / "resized"
    shutil.copytree(default_model_dir(), resized)
    info = json.loads((resized / "model.json").read_text())
    info["config"]["size"] = 64
    (resized / "model.json").write_text(json.dumps(info))
    with pytest.raises(RobocodrawError, match="takes input"):
        load_generator(resized)
    result = run_cli("avatar", str(tmp_path / "x.png"), "--model", str(broken))
    assert result.returncode == 2


def test_levels_keep_white_and_darken_the_darkest_tones():
    from robocodraw.style.inference import stretch_levels

    image = np.linspace(100, 255, 256 * 64).reshape(64, 256).round().astype(np.uint8)
    out = stretch_levels(image)
    assert out.max() == 255 and abs(float(np.percentile(out, 1)) - 30) < 2
    assert np.all(np.diff(out.astype(int), axis=1) >= 0)  # the order of tones is kept
    dark = np.full((8, 8), 10, np.uint8)
    assert stretch_levels(dark) is dark


def test_flattening_smooths_texture_outside_the_face_and_keeps_the_face_and_edges():
    import cv2

    from robocodraw.face.align import FACE_AREA
    from robocodraw.style.inference import flatten_surroundings

    rng = np.random.default_rng(0)
    image = np.clip(200 + rng.normal(0, 8, (256, 256)), 0, 255).astype(np.uint8)  # textured
    image[:, 20:40] = 40  # a hair edge far outside the face
    out = flatten_surroundings(image)
    x0, y0, x1, y1 = (round(v * 256) for v in FACE_AREA)
    assert np.array_equal(out[y0 + 10 : y1 - 10, x0 + 10 : x1 - 10], image[y0 + 10 : y1 - 10, x0 + 10 : x1 - 10])
    texture = (slice(0, 30), slice(200, 256))
    assert out[texture].std() < 0.5 * image[texture].std()
    gradient = np.abs(cv2.Sobel(out.astype(np.float32), cv2.CV_32F, 1, 0))[100:150, 15:45].max()
    assert gradient > 0.8 * np.abs(cv2.Sobel(image.astype(np.float32), cv2.CV_32F, 1, 0))[100:150, 15:45].max()


def test_skin_flattening_smooths_forehead_texture_and_keeps_the_features_and_strong_edges():
    import cv2

    from robocodraw.style.inference import AVATAR_SKIN_AREAS, flatten_skin

    rng = np.random.default_rng(1)
    image = np.clip(190 + rng.normal(0, 5, (256, 256)), 0, 255).astype(np.uint8)  # faint skin texture
    image[66:70, 90:166] = 60  # a strong line across the forehead (a fringe's edge) stays
    out = flatten_skin(image)
    x0, y0, x1, y1 = (round(v * 256) for v in AVATAR_SKIN_AREAS[0])
    skin = (slice(y0 + 4, 64), slice(x0 + 6, x1 - 6))
    assert out[skin].std() < 0.6 * image[skin].std()
    eyes = (slice(94, 102), slice(95, 160))  # between the skin areas: as it was, to a grey level
    assert np.abs(out[eyes].astype(int) - image[eyes]).max() <= 1
    edge = np.abs(cv2.Sobel(out.astype(np.float32), cv2.CV_32F, 0, 1))[60:76, 100:150].max()
    assert edge > 0.8 * np.abs(cv2.Sobel(image.astype(np.float32), cv2.CV_32F, 0, 1))[60:76, 100:150].max()
