"""Evaluation of photo -> avatar models: the paper's Table 1 cycle losses, likeness, Fig. 7 grid."""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
import torch

from robocodraw.errors import RobocodrawError
from robocodraw.face.align import AlignConfig, facial_crop
from robocodraw.style.data import align_photos, image_grid, list_images, person_id
from robocodraw.style.inference import photo_to_avatar
from robocodraw.style.model_files import AvatarModel
from robocodraw.style.train import to_tensor


@dataclass(frozen=True)
class CycleLosses:
    """Mean L1 cycle-consistency loss on [0, 1] intensities, per input domain (paper's Table 1)."""

    face: float
    avatar: float
    real_facial_area: float
    avatar_facial_area: float


@dataclass(frozen=True)
class Likeness:
    """Matching N held-out photos to their N avatars by Hungarian assignment on a similarity.

    Attributes
    ----------
    top1 : float
        Fraction of avatars assigned to their own photo.
    n : int
        Number of people.
    chance : float
        1 / n.
    mean_rank : float
        Mean rank (1 = best) of the true photo among all photos for each avatar.
    """

    top1: float
    n: int
    chance: float
    mean_rank: float


@torch.inference_mode()
def _cycle_l1(first: torch.nn.Module, second: torch.nn.Module, images: torch.Tensor, batch: int = 8) -> float:
    total = 0.0
    # bfloat16 where loaded so (load_generator)
    first_dtype, second_dtype = next(first.parameters()).dtype, next(second.parameters()).dtype
    for start in range(0, len(images), batch):
        x = images[start : start + batch]
        back = second(first(x.to(first_dtype)).to(second_dtype)).float()
        total += float((back - x).abs().mean(dim=(1, 2, 3)).sum()) / 2.0  # [-1, 1] -> [0, 1]
    return total / len(images)


def cycle_losses(g_xy: AvatarModel, g_yx: AvatarModel, photos: np.ndarray, avatars: np.ndarray) -> CycleLosses:
    """Table 1: x -> G_XY -> G_YX -> x (and y -> G_YX -> G_XY -> y) on whole frames and facial areas.

    Parameters
    ----------
    g_xy, g_yx : AvatarModel
        Both generators of one model, loaded with PyTorch
        (:func:`~robocodraw.style.torch_generator.load_torch_generator`).
    photos, avatars : ndarray of uint8, shape (N, S, S)
        Aligned held-out photos and avatars not used in training.
    """
    size = g_xy.size
    a, b = g_xy.generator.module, g_yx.generator.module
    return CycleLosses(
        face=_cycle_l1(a, b, to_tensor(photos, size)),
        avatar=_cycle_l1(b, a, to_tensor(avatars, size)),
        real_facial_area=_cycle_l1(a, b, to_tensor(facial_crop(photos), size)),
        avatar_facial_area=_cycle_l1(b, a, to_tensor(facial_crop(avatars), size)),
    )


def likeness_features(gray: np.ndarray, side: int = 32) -> np.ndarray:
    """Blurred intensity, edge and silhouette maps of a frame, each z-scored, concatenated."""
    image = cv2.resize(gray, (128, 128), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
    edges = np.hypot(cv2.Sobel(image, cv2.CV_32F, 1, 0, ksize=3), cv2.Sobel(image, cv2.CV_32F, 0, 1, ksize=3))
    silhouette = (image < 0.94).astype(np.float32)
    parts = []
    for m in (image, edges, silhouette):
        m = cv2.resize(cv2.GaussianBlur(m, (0, 0), 3.0), (side, side), interpolation=cv2.INTER_AREA).ravel()
        parts.append((m - m.mean()) / (m.std() + 1e-6) / np.sqrt(m.size))
    return np.concatenate(parts)


def likeness(photos: np.ndarray, avatars: np.ndarray, facial_area: bool = False) -> Likeness:
    """Top-1 accuracy of matching each avatar to its photo (Hungarian assignment on correlation).

    Parameters
    ----------
    photos, avatars : ndarray of uint8, shape (N, S, S)
        ``avatars[i]`` was generated from ``photos[i]``.
    facial_area : bool
        Compare only the fixed facial areas (eyes, nose, mouth, face outline) instead of
        the whole frames (where hair and shoulders dominate).
    """
    from scipy.optimize import linear_sum_assignment

    n = len(photos)
    if n < 2 or len(avatars) != n:
        raise RobocodrawError(f"likeness needs at least 2 photos and as many avatars, got {n} and {len(avatars)}")
    if facial_area:
        photos, avatars = facial_crop(photos), facial_crop(avatars)
    fp = np.stack([likeness_features(p) for p in photos])
    fa = np.stack([likeness_features(a) for a in avatars])
    similarity = fa @ fp.T / 3.0  # rows: avatars, columns: photos
    # shuffle the photos first so that ties (a collapsed model) cannot match by position
    order = np.random.default_rng(0).permutation(n)
    rows, cols = linear_sum_assignment(-similarity[:, order])
    top1 = float(np.mean(order[cols[np.argsort(rows)]] == np.arange(n)))
    ranks = [1 + int(np.sum(similarity[i] > similarity[i, i])) for i in range(n)]
    return Likeness(top1=top1, n=n, chance=1.0 / n, mean_rank=float(np.mean(ranks)))


def photos_by_person(faces: str | os.PathLike, test_people: list[str]) -> dict[str, list[Path]]:
    """Sorted photos of each held-out person in ``faces`` (every person when none is held out there)."""
    root = Path(faces)
    paths = list_images(root, "face photo")
    wanted = set(test_people)
    by_person: dict[str, list[Path]] = {}
    for path in paths:
        by_person.setdefault(person_id(path, root), []).append(path)
    picked = {p: v for p, v in by_person.items() if p in wanted}
    return picked or by_person


def held_out_photos(faces: str | os.PathLike, test_people: list[str], config: AlignConfig = AlignConfig()) -> tuple[np.ndarray, list[str]]:
    """One aligned photo per held-out person (the first file in sorted order) from ``faces``.

    When none of ``test_people`` occurs in ``faces`` (a separate test folder), every person
    of ``faces`` is used.
    """
    by_person = photos_by_person(faces, test_people)
    people = sorted(by_person)
    frames, kept = align_photos([by_person[p][0] for p in people], config)
    kept_set = set(kept)
    return frames, [p for p in people if by_person[p][0] in kept_set]


def second_photos(faces: str | os.PathLike, people: list[str], config: AlignConfig = AlignConfig()) -> tuple[np.ndarray, list[int]]:
    """The second photo (sorted order) of each of ``people`` who has one, and their indices in ``people``.

    Matching avatars made from the first photos against these tests identity across photos
    (another expression, another day), not just the layout of one picture.
    """
    by_person = photos_by_person(faces, people)
    chosen = [(i, by_person[p][1]) for i, p in enumerate(people) if len(by_person.get(p, [])) > 1]
    if len(chosen) < 2:
        return np.zeros((0, config.size, config.size), np.uint8), []
    frames, kept = align_photos([path for _, path in chosen], config)
    kept_set = set(kept)
    return frames, [i for i, path in chosen if path in kept_set]


def translate(frames: np.ndarray, model: AvatarModel) -> np.ndarray:
    """G_XY of every frame."""
    return np.stack([photo_to_avatar(f, model) for f in frames])


def figure_grid(photos: np.ndarray, columns: list[np.ndarray], labels: list[str], cell: int = 128) -> np.ndarray:
    """Fig. 7: a header with ``labels``, then one row per person: photo, then each column's image."""
    rows = [[photos[i], *(c[i] for c in columns)] for i in range(len(photos))]
    grid = image_grid(rows, cell)
    header = np.full((22, grid.shape[1]), 255, np.uint8)
    for i, label in enumerate(labels):
        cv2.putText(header, label, (i * (cell + 2) + 4, 15), cv2.FONT_HERSHEY_SIMPLEX, 0.42, 0, 1, cv2.LINE_AA)
    return np.concatenate([header, grid])


def contour_images(avatars: np.ndarray) -> np.ndarray:
    """FDoG line drawings (black on white) of avatars, from the contours stage."""
    from robocodraw.contours import fdog

    return np.stack([np.where(fdog(a), 0, 255).astype(np.uint8) for a in avatars])


def metrics_dict(cycles: CycleLosses, like: Likeness, like_face: Likeness) -> dict:
    """Plain-JSON form of one model's metrics."""
    return {"cycle_losses": asdict(cycles), "likeness": asdict(like), "likeness_facial_area": asdict(like_face)}
