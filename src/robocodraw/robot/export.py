"""Pen-plotter exports of a plan through vpype: SVG in mm on a page, GRBL G-code, HPGL."""

from __future__ import annotations

import io
import os
import re
import shlex
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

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
            self.size_mm = finite_float(self.size_mm, "--size-mm", 0.0, MAX_PAGE_MM, low_open=True)
        self.margin_mm = finite_float(self.margin_mm, "--margin-mm", 0.0, MAX_PAGE_MM)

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
                raise RobocodrawError(f"unknown page '{self.page}': use {', '.join(k for k in vpype.PAGE_SIZES if k != 'tight')} or WIDTHxHEIGHT in mm") from None
            w = finite_float(w, f"page '{self.page}' width (mm)", 0.0, MAX_PAGE_MM, low_open=True)
            h = finite_float(h, f"page '{self.page}' height (mm)", 0.0, MAX_PAGE_MM, low_open=True)
        return (max(w, h), min(w, h)) if self.landscape else (w, h)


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
        Pause after each pen command (``G4 P..``), 0 for none.
    """

    pen_up: str = "G0 Z5"
    pen_down: str = "G1 Z0 F1000"
    draw_feed: float = 2000.0
    travel_feed: float = 5000.0
    dwell_s: float = 0.1

    def __post_init__(self) -> None:
        self.draw_feed = finite_float(self.draw_feed, "--draw-feed", 0.0, MAX_FEED, low_open=True)
        self.travel_feed = finite_float(self.travel_feed, "--travel-feed", 0.0, MAX_FEED, low_open=True)
        self.dwell_s = finite_float(self.dwell_s, "--dwell", 0.0, MAX_DWELL_S)

    def profile(self) -> dict[str, object]:
        """The vpype-gcode ``gwrite`` profile."""

        def command(text: str) -> str:
            text = text.replace("{", "{{").replace("}", "}}").replace("\\n", "\n").strip()
            return text + "\n" + (f"G4 P{self.dwell_s:g}\n" if self.dwell_s > 0 else "")

        return {
            "document_start": "; robocodraw G-code (GRBL, mm)\nG21\nG90\n" + command(self.pen_up),
            "segment_first": f"G1 X{{x:.3f}} Y{{y:.3f}} F{self.travel_feed:g}\n" + command(self.pen_down),
            "segment": f"G1 X{{x:.3f}} Y{{y:.3f}} F{self.draw_feed:g}\n",
            "line_end": command(self.pen_up),
            "document_end": f"G1 X0 Y0 F{self.travel_feed:g}\nM2\n",
            "unit": "mm",
            "vertical_flip": True,
        }


def plan_document(plan: PlanStrokes, layout: PageLayout):
    """The plan as a one-layer ``vpype.Document`` on the page, in drawing order.

    Raises
    ------
    RobocodrawError
        If the drawing does not fit the page inside the margins.
    """
    import vpype

    page_w, page_h = layout.page_mm()
    room_w, room_h = page_w - 2 * layout.margin_mm, page_h - 2 * layout.margin_mm
    fit = min(room_w / plan.width, room_h / plan.height)
    scale = fit if layout.size_mm is None else layout.size_mm / max(plan.width, plan.height)
    if room_w <= 0 or room_h <= 0 or scale > fit * (1 + 1e-9):
        raise RobocodrawError(f"the drawing does not fit the {page_w:.0f} × {page_h:.0f} mm page with {layout.margin_mm:g} mm margins; lower --size-mm or --margin-mm")
    offset = np.array([page_w - scale * plan.width, page_h - scale * plan.height]) / 2
    points = np.vstack(plan.strokes) * scale + offset
    if not np.isfinite(points).all() or points.min(initial=0) < 0 or (points.max(axis=0, initial=0) > (page_w, page_h)).any():
        raise RobocodrawError(f"the plan's strokes leave the {page_w:.0f} × {page_h:.0f} mm page: a stroke lies far outside its "
                              f"{plan.width} × {plan.height} px image")
    lines = vpype.LineCollection()
    for stroke in plan.strokes:
        mm = stroke * scale + offset
        if len(mm) == 1:
            mm = np.vstack([mm, mm])
        lines.append((mm[:, 0] + 1j * mm[:, 1]) * MM)
    document = vpype.Document(page_size=(page_w * MM, page_h * MM))
    document.add(lines, 1)
    return document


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
            vpype.write_hpgl(buffer, document, page_size=layout.page.lower(), landscape=layout.landscape, center=False, device=hpgl_device, velocity=None, quiet=True)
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
    import tempfile

    import vpype
    import vpype_cli

    vpype.config_manager.config.setdefault("gwrite", {})[GWRITE_PROFILE] = settings.profile()
    with tempfile.TemporaryDirectory() as tmp:
        tmp_file = Path(tmp) / "plan.gcode"
        vpype_cli.execute(f"gwrite --profile {GWRITE_PROFILE} {shlex.quote(str(tmp_file))}", document=document)
        text = tmp_file.read_text()
    check_gcode(text, *page_mm)
    return write_atomic(out, text)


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
                raise RobocodrawError(f"refused: G-code line {number} '{line.strip()[:40]}' has {letter}{value}, off the {width_mm:g} × {height_mm:g} mm page or not finite")
