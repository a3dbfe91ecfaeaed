"""The ``robocodraw sketch`` command: its outputs, its options and its answers to bad input."""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ET
import zlib
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, run_cli
from PIL import Image

from robocodraw.drawing import Drawing

EXAMPLE = REPO / "src" / "robocodraw" / "data" / "examples" / "avatar.png"


def _assert_one_error_line(proc) -> str:
    assert proc.returncode != 0
    assert "Traceback" not in proc.stdout + proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    return lines[0]


def _png_claiming(width: int, height: int) -> bytes:
    """A PNG signature and IHDR chunk that claim ``width``×``height``, and no pixel data."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b"")


def _line_art(size=(160, 120)) -> np.ndarray:
    """A grey-level picture with a few dark curves, uint8, shape (h, w)."""
    w, h = size
    img = np.full((h, w), 255, np.uint8)
    yy, xx = np.mgrid[0:h, 0:w]
    img[np.abs(np.hypot(xx - w / 2, yy - h / 2) - min(w, h) / 3) < 1.5] = 0
    img[np.abs(yy - 0.3 * xx - 10) < 1.2] = 40
    return img


def test_sketch_writes_all_outputs(tmp_path):
    out = tmp_path / "out"
    proc = run_cli("sketch", EXAMPLE, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert "strokes:" in proc.stdout and " s" in proc.stdout  # progress with timings
    drawing = Drawing.load(out / "strokes.json")
    assert (drawing.width, drawing.height) == (256, 256)
    assert 10 <= len(drawing) <= 400
    contours = np.asarray(Image.open(out / "contours.png"))
    assert contours.shape == (256, 256) and set(np.unique(contours)) <= {0, 255}
    assert 0.01 < (contours == 0).mean() < 0.15
    svg = ET.parse(out / "sketch.svg").getroot()
    assert svg.get("viewBox") == "0 0 256 256"
    polylines = svg.findall(".//{http://www.w3.org/2000/svg}polyline")
    assert len(polylines) == len(drawing)
    first = np.array([p.split(",") for p in polylines[0].get("points").split()], float)
    assert np.allclose(first, drawing.strokes[0], atol=0.01)
    preview = Image.open(out / "preview.png")
    assert preview.mode == "RGB" and preview.size[1] == 512 and preview.size[0] > 1024
    assert len(np.unique(np.asarray(preview).reshape(-1, 3), axis=0)) > 20  # strokes in many colours


def test_sketch_options_xdog_shading_quiet(tmp_path):
    proc = run_cli("-q", "sketch", EXAMPLE, "--out", tmp_path / "x", "--edges", "xdog", "--shading",
                   "--hatch-spacing", "6", "--simplify", "0.5")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    shaded = Drawing.load(tmp_path / "x" / "strokes.json")
    plain = run_cli("-q", "sketch", EXAMPLE, "--out", tmp_path / "y", "--edges", "xdog")
    assert plain.returncode == 0
    assert len(shaded) > len(Drawing.load(tmp_path / "y" / "strokes.json")) + 10  # hatch lines in the hair


def test_sketch_help_lists_options():
    proc = run_cli("sketch", "--help")
    assert proc.returncode == 0
    for option in ("--out", "--edges", "--shading", "--tau", "--min-length", "--simplify"):
        assert option in proc.stdout


@pytest.mark.parametrize("case", ["missing", "not_an_image", "truncated", "all_white", "huge_header", "directory",
                                  "bad_parameter", "out_is_a_file", "out_under_a_file"])
def test_bad_input_gives_one_error_line(tmp_path, case):
    out = tmp_path / "out"
    args = None
    if case == "missing":
        args = [tmp_path / "nothing.png"]
    elif case == "not_an_image":
        (tmp_path / "notes.png").write_text("these are not pixels\n")
        args = [tmp_path / "notes.png"]
    elif case == "truncated":
        data = EXAMPLE.read_bytes()
        (tmp_path / "cut.png").write_bytes(data[: len(data) // 2])
        args = [tmp_path / "cut.png"]
    elif case == "all_white":
        Image.fromarray(np.full((64, 64), 255, np.uint8)).save(tmp_path / "white.png")
        args = [tmp_path / "white.png"]
    elif case == "huge_header":
        (tmp_path / "huge.png").write_bytes(_png_claiming(20000, 20000))
        args = [tmp_path / "huge.png"]
    elif case == "directory":
        args = [tmp_path]
    elif case == "bad_parameter":
        args = [EXAMPLE, "--tau", "1.5"]
    elif case == "out_is_a_file":
        out = tmp_path / "taken"
        out.write_text("x")
        args = [EXAMPLE]
    elif case == "out_under_a_file":
        (tmp_path / "taken").write_text("x")
        out = tmp_path / "taken" / "out"
        args = [EXAMPLE]
    line = _assert_one_error_line(run_cli("sketch", *args, "--out", out))
    if case == "all_white":
        assert "no strokes found" in line
    if case == "huge_header":
        assert "large" in line or "20000" in line


def _save_variants(tmp_path: Path) -> dict[str, tuple[Path, tuple[int, int]]]:
    art = _line_art()
    h, w = art.shape
    variants = {}
    Image.fromarray(art, "L").save(tmp_path / "gray.png")
    variants["gray"] = (tmp_path / "gray.png", (w, h))
    rgba = np.zeros((h, w, 4), np.uint8)
    rgba[..., 3] = 255 - art  # dark lines opaque, background transparent
    Image.fromarray(rgba, "RGBA").save(tmp_path / "rgba.png")
    variants["rgba"] = (tmp_path / "rgba.png", (w, h))
    Image.fromarray(art.astype(np.uint16) * 257).save(tmp_path / "deep.png")
    assert Image.open(tmp_path / "deep.png").mode.startswith("I")
    variants["16bit"] = (tmp_path / "deep.png", (w, h))
    exif = Image.Exif()
    exif[0x0112] = 6  # rotate 90° clockwise when displayed
    Image.fromarray(art).convert("RGB").save(tmp_path / "rotated.jpg", exif=exif, quality=95)
    variants["exif_rotated"] = (tmp_path / "rotated.jpg", (h, w))
    return variants


@pytest.mark.parametrize("variant", ["gray", "rgba", "16bit", "exif_rotated"])
def test_image_kinds_are_read(tmp_path, variant):
    path, (w, h) = _save_variants(tmp_path)[variant]
    proc = run_cli("sketch", path, "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    drawing = Drawing.load(tmp_path / "out" / "strokes.json")
    assert (drawing.width, drawing.height) == (w, h)
    assert 1 <= len(drawing) <= 10  # a ring and a line
    assert max(len(s) for s in drawing.strokes) > 10


def test_sketch_plan_option_writes_a_plan_no_worse_than_greedy(tmp_path):
    import json

    from robocodraw.planning import Solver, plan_drawing

    proc = run_cli("sketch", EXAMPLE, "--out", tmp_path, "--plan", "greedy-2opt")
    assert proc.returncode == 0, proc.stderr
    plan = json.loads((tmp_path / "plan.json").read_text())
    drawing = Drawing.load(tmp_path / "strokes.json")
    assert sorted(plan["order"]) == list(range(len(drawing)))
    assert plan["solver"] == "greedy-2opt"
    assert plan["cost"] <= plan_drawing(drawing, Solver.GREEDY).cost + 1e-6
    assert (tmp_path / "plan.svg").read_text().startswith("<")
