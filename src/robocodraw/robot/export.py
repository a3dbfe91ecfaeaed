"""Pen-plotter exports of a plan through vpype: SVG in mm on a page with Inkscape layers, GRBL G-code, HPGL.

A plan's layers (contours, shading) become vpype layers; G-code pauses for a pen change between
them (``M0``) and HPGL selects the next pen (``SP``).
"""

from __future__ import annotations

import io
import os
import re
import shlex
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from robocodraw.drawing import layer_hex, layer_name
from robocodraw.errors import RobocodrawError
from robocodraw.files import write_atomic
from robocodraw.robot.plan import PlanStrokes
from robocodraw.validation import finite_float

MM = 96.0 / 25.4  # vpype works in CSS pixels
GWRITE_PROFILE = "robocodraw_grbl"
MAX_PAGE_MM = 5000.0  # longest page side (A0 is 1189 mm)
MAX_FEED = 100_000.0  # mm/min
MAX_DWELL_S = 60.0


class ExportFormat(str, Enum):
    """Plotter file formats."""

    SVG = "svg"
    GCODE = "gcode"
    HPGL = "hpgl"


@dataclass
class PageLayout:
    """Where the drawing goes on the plotter's page.

    Attributes
    ----------
    page : str
        A vpype page name (a4, a3, letter, ...) or ``WIDTHxHEIGHT`` in mm, e.g. ``200x200``.
    landscape : bool
        Swap the page's width and height.
    size_mm : float or None
        Longer side of the drawing; ``None`` fits the page inside the margins.
    margin_mm : float
        Margin on every side.
    """

    page: str = "a4"
    landscape: bool = False
    size_mm: float | None = None
    margin_mm: float = 15.0

    def __post_init__(self) -> None:
        if self.size_mm is not None:
            self.size_mm = finite_float(self.size_mm, "`size_mm`", 0.0, MAX_PAGE_MM, low_open=True)
        self.margin_mm = finite_float(self.margin_mm, "`margin_mm`", 0.0, MAX_PAGE_MM)

    def page_mm(self) -> tuple[float, float]:
        """Page width and height in mm."""
        import vpype

        name = self.page.lower()
        if name in vpype.PAGE_SIZES:
            w, h = (v / MM for v in vpype.PAGE_SIZES[name])
        else:
            try:
                w, h = (float(v) for v in name.split("x"))
            except ValueError:
                known = ", ".join(k for k in vpype.PAGE_SIZES if k != "tight")
                raise RobocodrawError(f"unknown page '{self.page}': use {known} or WIDTHxHEIGHT in mm") from None
            w = finite_float(w, f"page '{self.page}' width (mm)", 0.0, MAX_PAGE_MM, low_open=True)
            h = finite_float(h, f"page '{self.page}' height (mm)", 0.0, MAX_PAGE_MM, low_open=True)
        return (max(w, h), min(w, h)) if self.landscape else (w, h)

    def scale(self, width: float, height: float) -> float:
        """Millimetres per pixel of a ``width`` × ``height`` px image placed on the page.

        Raises
        ------
        RobocodrawError
            If the drawing does not fit the page inside the margins.
        """
        page_w, page_h = self.page_mm()
        room_w, room_h = page_w - 2 * self.margin_mm, page_h - 2 * self.margin_mm
        fit = min(room_w / width, room_h / height)
        scale = fit if self.size_mm is None else self.size_mm / max(width, height)
        if room_w <= 0 or room_h <= 0 or scale > fit * (1 + 1e-9):
            raise RobocodrawError(f"the drawing does not fit the {page_w:.0f} × {page_h:.0f} mm page with {self.margin_mm:g} mm margins; "
                                  "lower `size_mm` or `margin_mm`")
        return scale

    def to_dict(self) -> dict[str, Any]:
        """JSON form (kept in ``job.json``)."""
        return {"page": self.page, "landscape": self.landscape, "size_mm": self.size_mm, "margin_mm": self.margin_mm}

    @classmethod
    def from_dict(cls, data: Any, source: str = "layout") -> PageLayout:
        """Inverse of :meth:`to_dict` (checked)."""
        if not isinstance(data, dict) or not isinstance(data.get("page", "a4"), str) or not isinstance(data.get("landscape", False), bool):
            raise RobocodrawError(f"{source}: expected page (text), landscape (true/false), size_mm and margin_mm")
        layout = cls(data.get("page", "a4"), data.get("landscape", False), data.get("size_mm"), data.get("margin_mm", 15.0))
        layout.page_mm()
        return layout


#: Comments that the G-code profile writes before each stroke, each layer and the end; they split
#: the file into the blocks that ``robocodraw run --robot grbl:PORT`` streams and resumes.
STROKE_MARK = "; stroke"
LAYER_MARK = "; layer"
END_MARK = "; end"


@dataclass
class GcodeSettings:
    """G-code for GRBL-style plotters (absolute mm, origin at the page's bottom-left corner).

    Attributes
    ----------
    pen_up, pen_down : str
        Commands that raise and lower the pen (a servo ``M3 S..``, a Z move, ...).
    draw_feed, travel_feed : float
        Feed rates in mm/min for drawing and pen-up moves.
    dwell_s : float
        Pause after each pen command (``G4 P..``). Every stroke ends with one, ``G4 P0`` when 0:
        GRBL answers it only once the stroke is drawn.
    pen_change : str
        Command between layers, after the pen is up (``M0``: pause until cycle start, ``~``);
        empty for none.
    """

    pen_up: str = "G0 Z5"
    pen_down: str = "G1 Z0 F1000"
    draw_feed: float = 2000.0
    travel_feed: float = 5000.0
    dwell_s: float = 0.1
    pen_change: str = "M0"

    def __post_init__(self) -> None:
        self.draw_feed = finite_float(self.draw_feed, "`draw_feed`", 0.0, MAX_FEED, low_open=True)
        self.travel_feed = finite_float(self.travel_feed, "`travel_feed`", 0.0, MAX_FEED, low_open=True)
        self.dwell_s = finite_float(self.dwell_s, "`dwell`", 0.0, MAX_DWELL_S)

    def profile(self) -> dict[str, object]:
        """The vpype-gcode ``gwrite`` profile."""

        def command(text: str, dwell: bool = False) -> str:
            text = _escape(text)
            return text + "\n" + (f"G4 P{self.dwell_s:g}\n" if dwell or self.dwell_s > 0 else "")

        change = _escape(self.pen_change)
        return {
            "document_start": "; robocodraw G-code (GRBL, mm)\nG21\nG90\n" + command(self.pen_up),
            "layer_start": LAYER_MARK + " {layer_index1}: {vp_name}\n",
            "layer_join": (change + " ; change the pen\n") if change else "",
            "line_start": STROKE_MARK + " {lines_index1}\n",
            "segment_first": f"G1 X{{x:.3f}} Y{{y:.3f}} F{self.travel_feed:g}\n" + command(self.pen_down),
            "segment": f"G1 X{{x:.3f}} Y{{y:.3f}} F{self.draw_feed:g}\n",
            "line_end": command(self.pen_up, dwell=True),
            "document_end": f"{END_MARK}\nG1 X0 Y0 F{self.travel_feed:g}\nM2\n",
            "unit": "mm",
            "vertical_flip": True,
        }

    def to_dict(self) -> dict[str, object]:
        """JSON form (kept in ``job.json``)."""
        return {"pen_up": self.pen_up, "pen_down": self.pen_down, "draw_feed": self.draw_feed, "travel_feed": self.travel_feed,
                "dwell_s": self.dwell_s, "pen_change": self.pen_change}

    @classmethod
    def from_dict(cls, data: Any, source: str = "gcode") -> GcodeSettings:
        """Inverse of :meth:`to_dict` (checked)."""
        if not isinstance(data, dict) or not all(isinstance(data.get(k, ""), str) for k in ("pen_up", "pen_down", "pen_change")):
            raise RobocodrawError(f"{source}: expected pen_up, pen_down and pen_change texts and numbers draw_feed, travel_feed, dwell_s")
        known = {k: data[k] for k in ("pen_up", "pen_down", "draw_feed", "travel_feed", "dwell_s", "pen_change") if k in data}
        return cls(**known)


def _escape(text: str) -> str:
    r"""A pen command for a ``gwrite`` template: braces kept literally, ``\n`` separating lines."""
    return text.replace("{", "{{").replace("}", "}}").replace("\\n", "\n").strip()


def plan_document(plan: PlanStrokes, layout: PageLayout):
    """The plan as a ``vpype.Document`` on the page, in drawing order, with one layer per pen.

    Each run of consecutive drawn strokes on one layer becomes a vpype layer, numbered from 1 in
    drawing order (every plotter tool draws layers in ascending order), named after the
    drawing's layer (``contours``, ``shading``) and coloured as in the previews.

    Raises
    ------
    RobocodrawError
        If the drawing does not fit the page inside the margins.
    """
    import vpype

    page_w, page_h = layout.page_mm()
    scale, offset = page_transform(plan, layout)
    document = vpype.Document(page_size=(page_w * MM, page_h * MM))
    for number, (layer, first, end) in enumerate(plan.layer_runs(), 1):
        lines = vpype.LineCollection()
        for stroke in plan.strokes[first:end]:
            mm = stroke * scale + offset
            if len(mm) == 1:
                mm = np.vstack([mm, mm])
            lines.append((mm[:, 0] + 1j * mm[:, 1]) * MM)
        document.add(lines, number)
        document.layers[number].set_property("vp_name", layer_name(layer))
        document.layers[number].set_property("vp_color", layer_hex(layer))
    return document


def page_transform(plan: PlanStrokes, layout: PageLayout) -> tuple[float, np.ndarray]:
    """Scale (mm per pixel) and offset (mm) that place the plan's image on the page (y down, as SVG).

    Raises
    ------
    RobocodrawError
        If the drawing does not fit the page inside the margins, or a stroke leaves the page.
    """
    page_w, page_h = layout.page_mm()
    scale = layout.scale(plan.width, plan.height)
    offset = np.array([page_w - scale * plan.width, page_h - scale * plan.height]) / 2
    points = np.vstack(plan.strokes) * scale + offset
    if not np.isfinite(points).all() or points.min(initial=0) < 0 or (points.max(axis=0, initial=0) > (page_w, page_h)).any():
        raise RobocodrawError(f"the plan's strokes leave the {page_w:.0f} × {page_h:.0f} mm page: a stroke lies far outside its "
                              f"{plan.width} × {plan.height} px image")
    return scale, offset


def export_plan(
    plan: PlanStrokes,
    fmt: ExportFormat,
    out: str | os.PathLike,
    layout: PageLayout | None = None,
    gcode: GcodeSettings | None = None,
    hpgl_device: str = "hp7475a",
) -> Path:
    """Write the plan for a pen plotter.

    Parameters
    ----------
    plan : PlanStrokes
        Strokes in drawing order (kept: vpype sorting is not applied).
    fmt : ExportFormat
        SVG (mm page), G-code (GRBL) or HPGL.
    out : path-like
        Output file (written atomically).
    layout : PageLayout, optional
        Page and placement (A4 portrait, fitted, 15 mm margins by default).
    gcode : GcodeSettings, optional
        Pen commands and feeds for G-code.
    hpgl_device : str
        A vpype HPGL device (``hp7475a``, ``hp7440a``, ``dxy``, ...); the page must be one
        of its paper names.

    Returns
    -------
    Path
        The written file.
    """
    import vpype

    layout = layout or PageLayout()
    document = plan_document(plan, layout)
    buffer = io.StringIO()
    if fmt is ExportFormat.SVG:
        vpype.write_svg(buffer, document, page_size=document.page_size, source_string="robocodraw", set_date=False)
        return write_atomic(out, _svg_size_in_mm(buffer.getvalue(), *layout.page_mm()))
    if fmt is ExportFormat.HPGL:
        try:
            vpype.write_hpgl(buffer, document, page_size=layout.page.lower(), landscape=layout.landscape, center=False,
                             device=hpgl_device, velocity=None, quiet=True)
        except (ValueError, KeyError) as exc:
            raise RobocodrawError(f"HPGL for device '{hpgl_device}' on page '{layout.page}' failed: {' '.join(str(exc).split())}") from None
        return write_atomic(out, buffer.getvalue())
    return _write_gcode(document, Path(out), gcode or GcodeSettings(), layout.page_mm())


def _svg_size_in_mm(svg: str, width_mm: float, height_mm: float) -> str:
    """State the page size in mm on the root element (vpype writes cm; the viewBox is unchanged)."""

    def fix(match: re.Match) -> str:
        tag = re.sub(r' width="[^"]*"', f' width="{width_mm:g}mm"', match.group(0), count=1)
        return re.sub(r' height="[^"]*"', f' height="{height_mm:g}mm"', tag, count=1)

    return re.sub(r"<svg\b[^>]*>", fix, svg, count=1)


def _write_gcode(document, out: Path, settings: GcodeSettings, page_mm: tuple[float, float]) -> Path:
    text = gcode_text(document, settings, page_mm)
    return write_atomic(out, text)


def gcode_text(document, settings: GcodeSettings, page_mm: tuple[float, float]) -> str:
    """The document's G-code (through vpype-gcode's ``gwrite``), checked with :func:`check_gcode`."""
    import tempfile

    import vpype
    import vpype_cli

    vpype.config_manager.config.setdefault("gwrite", {})[GWRITE_PROFILE] = settings.profile()
    with tempfile.TemporaryDirectory() as tmp:
        tmp_file = Path(tmp) / "plan.gcode"
        vpype_cli.execute(f"gwrite --profile {GWRITE_PROFILE} {shlex.quote(str(tmp_file))}", document=document)
        text = tmp_file.read_text()
    check_gcode(text, *page_mm)
    return text


def check_gcode(text: str, width_mm: float, height_mm: float) -> None:
    """Refuse G-code with a non-finite number or an X/Y coordinate off the page.

    Raises
    ------
    RobocodrawError
        Naming the first bad line.
    """
    tol = 1e-3
    for number, line in enumerate(text.splitlines(), 1):
        code = line.split(";")[0]
        for letter, value in re.findall(r"\b([A-Za-z])\s*([-+]?(?:nan|inf|(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?))", code, flags=re.IGNORECASE):
            v = float(value)
            limit = {"X": width_mm, "Y": height_mm}.get(letter.upper())
            if not np.isfinite(v) or (limit is not None and not -tol <= v <= limit + tol):
                raise RobocodrawError(f"refused: G-code line {number} '{line.strip()[:40]}' has {letter}{value}, "
                                      f"off the {width_mm:g} × {height_mm:g} mm page or not finite")
