"""Training and evaluation data: photo folders, person-based split, aligned frames, grids."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.face.align import AlignConfig, align_face

IMAGE_SUFFIXES = {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp"}


def list_images(folder: str | os.PathLike, what: str = "image") -> list[Path]:
    """All image files under ``folder`` (recursively), sorted.

    Raises
    ------
    RobocodrawError
        The folder is missing or holds no images.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise RobocodrawError(f"{what} folder not found: {folder}")
    paths = sorted(p for p in folder.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
    if not paths:
        raise RobocodrawError(f"no {what} files (.jpg, .png, ...) in {folder}")
    return paths


def person_id(path: Path, root: Path) -> str:
    """The person a photo shows: first sub-folder under ``root`` plus the file stem up to its first ``_``.

    ``london/neutral/001_03.jpg`` and ``london/smiling/001_08.jpg`` are both ``london/001``;
    ``canada/003f.jpg`` is ``canada/003f``; a flat folder's ``anna_1.jpg`` is ``anna``.
    """
    relative = path.relative_to(root)
    top = relative.parts[0] + "/" if len(relative.parts) > 1 else ""
    return top + path.stem.split("_")[0]


def split_people(paths: list[Path], root: Path, n_test: int, seed: int = 0) -> tuple[list[Path], list[Path], list[str]]:
    """Split photos into train and test by person, never by file.

    Parameters
    ----------
    paths : list of Path
    root : Path
        The folder ``paths`` were listed from (for :func:`person_id`).
    n_test : int
        Number of held-out people.
    seed : int
        The same seed gives the same split.

    Returns
    -------
    train_paths, test_paths, test_people
    """
    people = sorted({person_id(p, root) for p in paths})
    if n_test >= len(people):
        raise RobocodrawError(f"cannot hold out {n_test} people: the photos show only {len(people)}")
    # a stable order independent of the platform: hash of (seed, person)
    ranked = sorted(people, key=lambda s: hashlib.sha256(f"{seed}:{s}".encode()).hexdigest())
    test_people = sorted(ranked[:n_test])
    held = set(test_people)
    train = [p for p in paths if person_id(p, root) not in held]
    test = [p for p in paths if person_id(p, root) in held]
    return train, test, test_people


def align_photos(
    paths: list[Path],
    config: AlignConfig = AlignConfig(),
    progress: Callable[[int, int], None] | None = None,
) -> tuple[np.ndarray, list[Path]]:
    """Align every photo in which a usable face is found.

    Returns
    -------
    frames : ndarray of uint8, shape (N, size, size)
    kept : list of Path
        The photos that gave the frames (photos without a usable face are skipped).
    """
    from robocodraw.images import load_rgb

    frames, kept = [], []
    for i, path in enumerate(paths):
        try:
            frames.append(align_face(load_rgb(path), config=config).image)
            kept.append(path)
        except RobocodrawError:
            pass
        if progress is not None:
            progress(i + 1, len(paths))
    if not frames:
        raise RobocodrawError(f"no usable face found in any of the {len(paths)} photos")
    return np.stack(frames), kept


def load_frames(paths: list[Path], size: int) -> np.ndarray:
    """Load images as grayscale ``size`` x ``size`` frames (avatars: already square, on white)."""
    from robocodraw.images import load_gray

    frames = []
    for path in paths:
        image = load_gray(path)
        if image.shape != (size, size):
            side = min(image.shape)
            top, left = (image.shape[0] - side) // 2, (image.shape[1] - side) // 2
            image = cv2.resize(image[top : top + side, left : left + side], (size, size), interpolation=cv2.INTER_AREA)
        frames.append(image)
    return np.stack(frames)


def cached_frames(cache: Path, build: Callable[[], tuple[np.ndarray, list[str]]]) -> tuple[np.ndarray, list[str]]:
    """Frames and their names from an ``.npz`` cache (no pickles), building and saving them if absent."""
    if cache.exists():
        try:
            with np.load(cache, allow_pickle=False) as data:
                return data["frames"], [str(n) for n in data["names"]]
        except (OSError, ValueError, KeyError):
            pass
    frames, names = build()
    cache.parent.mkdir(parents=True, exist_ok=True)
    tmp = cache.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, frames=frames, names=np.array(names, dtype=str))
    os.replace(tmp, cache)
    return frames, names


def image_grid(rows: list[list[np.ndarray]], cell: int, gap: int = 2) -> np.ndarray:
    """Tile uint8 gray images into a grid (each resized to ``cell``), white gaps between cells."""
    n_rows, n_cols = len(rows), max(len(r) for r in rows)
    grid = np.full((n_rows * (cell + gap) - gap, n_cols * (cell + gap) - gap), 255, np.uint8)
    for r, row in enumerate(rows):
        for c, image in enumerate(row):
            if image.shape != (cell, cell):
                interp = cv2.INTER_AREA if image.shape[0] > cell else cv2.INTER_CUBIC
                image = cv2.resize(image, (cell, cell), interpolation=interp)
            grid[r * (cell + gap) : r * (cell + gap) + cell, c * (cell + gap) : c * (cell + gap) + cell] = image
    return grid
