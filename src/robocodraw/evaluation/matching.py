"""The paper's user study as a tool: blind matching sheets of drawings and photos, and their scores.

A sheet shows N drawings numbered 1..N in one row and the N photos lettered A.. in a shuffled
order below; the key (which letter is each number's photo) is written to a separate file, so
that a person can match them blind and their answer file be scored afterwards.
"""

from __future__ import annotations

import os
import string
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from robocodraw.errors import RobocodrawError
from robocodraw.files import read_json, write_atomic, write_json


def _cell(image: np.ndarray, size: int) -> Image.Image:
    picture = Image.fromarray(np.asarray(image, np.uint8)).convert("RGB")
    return picture.resize((size, size), Image.LANCZOS)


def matching_sheet(drawings: list[np.ndarray], photos: list[np.ndarray], seed: int = 0,
                   cell: int = 200) -> tuple[np.ndarray, dict[str, str]]:
    """A blind matching sheet: drawings numbered in order, their photos lettered in a shuffled order.

    Parameters
    ----------
    drawings, photos : list of ndarray of uint8
        The i-th drawing is of the i-th photo's person (gray or RGB images, any size).
    seed : int
        Seed of the shuffle.
    cell : int
        Side of each picture on the sheet, in pixels.

    Returns
    -------
    (sheet, key)
        The sheet (RGB) and the key: number (``"1"``..) -> letter (``"A"``..).
    """
    n = len(drawings)
    if n == 0 or n != len(photos) or n > len(string.ascii_uppercase):
        raise RobocodrawError(f"a matching sheet needs as many photos as drawings (1 to 26), got {n} and {len(photos)}")
    order = np.random.default_rng(seed).permutation(n)  # order[k]: the person shown under letter k
    key = {str(i + 1): string.ascii_uppercase[int(np.flatnonzero(order == i)[0])] for i in range(n)}
    label, gap = 22, 8
    width = n * (cell + gap) + gap
    sheet = Image.new("RGB", (width, 2 * (cell + label + gap) + gap), "white")
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default()
    for row, (images, names) in enumerate(((drawings, [str(i + 1) for i in range(n)]),
                                           ([photos[i] for i in order], list(string.ascii_uppercase[:n])))):
        y = gap + row * (cell + label + gap)
        for k, (image, name) in enumerate(zip(images, names)):
            x = gap + k * (cell + gap)
            draw.text((x + cell // 2 - 4, y + 4), name, fill="black", font=font)
            sheet.paste(_cell(image, cell), (x, y + label))
    return np.asarray(sheet), key


def write_matching_sheet(out: str | os.PathLike, name: str, drawings: list[np.ndarray], photos: list[np.ndarray],
                         people: list[str], seed: int = 0) -> tuple[Path, Path]:
    """Write ``NAME.png`` (the sheet) and ``NAME-key.json`` (the key and who each number is) into ``out``.

    Returns
    -------
    (sheet path, key path)
    """
    sheet, key = matching_sheet(drawings, photos, seed)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    sheet_path = folder / f"{name}.png"
    Image.fromarray(sheet).save(sheet_path)
    key_path = write_json(folder / f"{name}-key.json", {"key": key, "people": dict(zip(key, people))})
    write_atomic(folder / f"{name}-answers.txt", "".join(f"{number} ?\n" for number in key))
    return sheet_path, key_path


def score_answers(key_file: str | os.PathLike, answers_file: str | os.PathLike) -> tuple[int, int]:
    """Score an answer file (one ``NUMBER LETTER`` per line) against a sheet's key.

    Blank lines, ``#`` comments and ``NUMBER ?`` (not answered: the template that
    :func:`write_matching_sheet` writes) are allowed; anything else that is not a drawing's number
    and a photo's letter of this sheet is refused, as is a drawing answered twice.

    Returns
    -------
    (correct, total)
    """
    key = read_json(Path(key_file), "matching key")
    if not isinstance(key, dict) or not isinstance(key.get("key"), dict):
        raise RobocodrawError(f"{key_file} is not a matching sheet's key (no 'key' object)")
    if not key["key"]:
        raise RobocodrawError(f"{key_file} is a matching sheet's key with no drawings in it")
    try:
        lines = Path(answers_file).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise RobocodrawError(f"cannot read the answers {answers_file}: {getattr(exc, 'strerror', None) or exc}") from None
    letters = set(key["key"].values())
    answers: dict[str, str] = {}
    for number, line in enumerate(lines, 1):
        parts = line.split("#")[0].split()
        if not parts or (len(parts) == 2 and parts[1] == "?"):
            continue
        where = f"{answers_file} line {number} ({line.strip()!r})"
        if len(parts) != 2 or parts[0] not in key["key"] or parts[1].upper() not in letters:
            raise RobocodrawError(f"{where}: expected 'NUMBER LETTER' with a drawing's number 1 to {len(key['key'])} "
                                  f"and a photo's letter {min(letters)} to {max(letters)}")
        if parts[0] in answers:
            raise RobocodrawError(f"{where}: drawing {parts[0]} is answered twice")
        answers[parts[0]] = parts[1].upper()
    return sum(answers.get(n) == letter for n, letter in key["key"].items()), len(key["key"])

