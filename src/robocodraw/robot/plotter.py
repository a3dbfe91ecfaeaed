"""Pen plotters as robots: the plotter's motion-time model, its presets, and the streamed G-code program.

A plotter draws each stroke pen-down after a pen-up travel to its start. The time model follows
GRBL's planner: every segment has a trapezoidal speed profile with one acceleration; the speed
through a corner is capped by GRBL's junction deviation ``δ``: ``v² = a δ sin(θ/2) / (1 - sin(θ/2))``
(``θ`` the angle between the segments, 180° straight on); the pen stops at each stroke's ends
and every pen lift and drop takes a fixed time (the servo, or the G-code dwell that waits for it).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from robocodraw.errors import RobocodrawError
from robocodraw.robot import limits
from robocodraw.robot.curves import segments, turn_cosines
from robocodraw.robot.export import END_MARK, LAYER_MARK, STROKE_MARK, GcodeSettings, PageLayout, gcode_text, page_transform, plan_document
from robocodraw.robot.motion import profile_seconds, trapezoid_seconds
from robocodraw.robot.plan import PlanStrokes
from robocodraw.robot.program import TimeEstimate
from robocodraw.validation import finite_float

#: GRBL's longest line (its line buffer holds 80 characters, the newline included).
MAX_LINE_CHARS = 79


class PlotterPreset(str, Enum):
    """Plotters with a built-in motion model."""

    GRBL = "grbl"  # a GRBL pen plotter with a servo pen
    AXIDRAW = "axidraw"  # an AxiDraw-class machine at its default speed settings


@dataclass
class PlotterModel:
    """Speeds, acceleration, cornering, pen delays and bed size of a pen plotter (mm, s).

    Attributes
    ----------
    draw_speed, travel_speed : float
        Pen-down and pen-up speed, mm/s (the G-code feed rates / 60).
    accel : float
        Acceleration, mm/s² (GRBL ``$120``/``$121``).
    junction_deviation_mm : float
        GRBL's ``$11``: how fast corners are taken (0 stops at every waypoint).
    pen_lift_s, pen_drop_s : float
        Time of a pen lift and of a pen drop (servo travel, or the dwell after the pen command).
    width_mm, height_mm : float
        The machine's travel from its origin (bottom-left corner): the page must fit inside.
    calibration : float
        Factor applied to every estimated time (measured / estimated of one real run).
    """

    draw_speed: float = 2000.0 / 60
    travel_speed: float = 5000.0 / 60
    accel: float = 500.0
    junction_deviation_mm: float = 0.01
    pen_lift_s: float = 0.15
    pen_drop_s: float = 0.15
    width_mm: float = 300.0
    height_mm: float = 300.0
    calibration: float = 1.0

    def __post_init__(self) -> None:
        for name in ("draw_speed", "travel_speed"):
            setattr(self, name, finite_float(getattr(self, name), f"plotter {name} (mm/s)", 0.0, limits.MAX_PLOTTER_SPEED_MM_S, low_open=True))
        self.accel = finite_float(self.accel, "plotter accel (mm/s²)", 0.0, limits.MAX_PLOTTER_ACCEL_MM_S2, low_open=True)
        self.junction_deviation_mm = finite_float(self.junction_deviation_mm, "plotter junction_deviation_mm", 0.0, 10.0)
        for name in ("pen_lift_s", "pen_drop_s"):
            setattr(self, name, finite_float(getattr(self, name), f"plotter {name}", 0.0, limits.MAX_PEN_DELAY_S))
        for name in ("width_mm", "height_mm"):
            setattr(self, name, finite_float(getattr(self, name), f"plotter {name}", 0.0, limits.MAX_BED_MM, low_open=True))
        self.calibration = finite_float(self.calibration, "plotter calibration", 0.0, 100.0, low_open=True)

    @classmethod
    def preset(cls, preset: PlotterPreset | str) -> PlotterModel:
        """The model of a :class:`PlotterPreset`."""
        return dataclasses.replace(PRESETS[PlotterPreset(preset)])

    def to_dict(self) -> dict[str, float]:
        """JSON form (kept in ``job.json``)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Any, source: str = "plotter") -> PlotterModel:
        """Inverse of :meth:`to_dict` (checked; missing keys keep the GRBL preset's values)."""
        if not isinstance(data, dict) or set(data) - {f.name for f in dataclasses.fields(cls)}:
            raise RobocodrawError(f"{source}: expected a table of {', '.join(f.name for f in dataclasses.fields(cls))}")
        return cls(**data)


#: The presets: a GRBL servo-pen plotter at the G-code export's default feeds (2000 / 5000 mm/min,
#: 0.15 s per pen move, an A3-class 300 × 300 mm bed), and an AxiDraw V3 at its default settings
#: (pen-down 25 % and pen-up 75 % of about 380 mm/s, a servo lift of about 0.25 s, 300 × 218 mm).
#: Both are starting points: time one run and set ``calibration``.
PRESETS = {
    PlotterPreset.GRBL: PlotterModel(),
    PlotterPreset.AXIDRAW: PlotterModel(draw_speed=95.0, travel_speed=285.0, accel=1500.0, junction_deviation_mm=0.05,
                                        pen_lift_s=0.25, pen_drop_s=0.25, width_mm=300.0, height_mm=218.0),
}


@dataclass
class PlotterConfig:
    """Everything a plotter job needs: the machine, the page and the G-code pen commands.

    Attributes
    ----------
    machine : PlotterModel
        Motion model and bed size.
    layout : PageLayout
        Page and placement of the drawing (the page's bottom-left corner is the machine origin).
    gcode : GcodeSettings
        Pen commands; its feeds and dwell are the machine's (:meth:`streamed_gcode`).
    """

    machine: PlotterModel = dataclasses.field(default_factory=PlotterModel)
    layout: PageLayout = dataclasses.field(default_factory=PageLayout)
    gcode: GcodeSettings = dataclasses.field(default_factory=GcodeSettings)

    def streamed_gcode(self) -> GcodeSettings:
        """The G-code settings at the machine's speeds, without a pause command (the host pauses)."""
        m = self.machine
        return dataclasses.replace(self.gcode, draw_feed=60 * m.draw_speed, travel_feed=60 * m.travel_speed,
                                   dwell_s=max(m.pen_lift_s, m.pen_drop_s), pen_change="")

    def to_dict(self) -> dict[str, Any]:
        """JSON form (kept in ``job.json``)."""
        return {"machine": self.machine.to_dict(), "layout": self.layout.to_dict(), "gcode": self.gcode.to_dict()}

    @classmethod
    def from_dict(cls, data: Any, source: str = "plotter") -> PlotterConfig:
        """Inverse of :meth:`to_dict` (checked)."""
        if not isinstance(data, dict) or not {"machine", "layout", "gcode"} <= set(data):
            raise RobocodrawError(f"{source}: expected machine, layout and gcode")
        return cls(PlotterModel.from_dict(data["machine"], f"{source} machine"), PageLayout.from_dict(data["layout"], f"{source} layout"),
                   GcodeSettings.from_dict(data["gcode"], f"{source} gcode"))


def plotter_strokes_mm(plan: PlanStrokes, config: PlotterConfig) -> list[np.ndarray]:
    """The drawn strokes in machine millimetres (origin at the page's bottom-left corner, y up).

    Raises
    ------
    RobocodrawError
        If the drawing does not fit the page, or the page does not fit the machine: checked before anything moves.
    """
    page_w, page_h = config.layout.page_mm()
    m = config.machine
    if page_w > m.width_mm + 1e-9 or page_h > m.height_mm + 1e-9:
        turned = page_h <= m.width_mm + 1e-9 and page_w <= m.height_mm + 1e-9
        fix = "turn the page (`landscape=True`)" if turned else "choose a smaller `page` or give the machine's `bed` size"
        raise RobocodrawError(f"refused: the {page_w:g} × {page_h:g} mm page is larger than the plotter's {m.width_mm:g} × "
                              f"{m.height_mm:g} mm travel; {fix}")
    scale, offset = page_transform(plan, config.layout)
    out = []
    for stroke in plan.strokes:
        mm = stroke * scale + offset
        out.append(np.column_stack([mm[:, 0], page_h - mm[:, 1]]))
    return out


def junction_speed_caps(points: np.ndarray, deviation_mm: float, accel: float, speed: float) -> np.ndarray:
    """GRBL's speed cap at each waypoint of a polyline ``(n + 1, 2)``: 0 at both ends, ``(n + 1,)``."""
    caps = np.zeros(len(points))
    if len(points) < 3:
        return caps
    length, unit = segments(points)
    cos_theta = -turn_cosines(unit)
    sin_half = np.sqrt(0.5 * (1.0 - cos_theta))
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.sqrt(accel * deviation_mm * sin_half / np.maximum(1.0 - sin_half, 1e-12))
    v = np.where(cos_theta > 0.999999, 0.0, v)  # a reversal stops
    v = np.where((length[:-1] > 0) & (length[1:] > 0), np.minimum(v, speed), 0.0)
    caps[1:-1] = v
    return caps


def stroke_seconds(points_mm: np.ndarray, model: PlotterModel) -> float:
    """Uncalibrated seconds to draw one stroke, pen down, from rest to rest."""
    points_mm = np.asarray(points_mm, dtype=float)
    if len(points_mm) < 2:
        return 0.0
    length = np.linalg.norm(np.diff(points_mm, axis=0), axis=1)
    caps = junction_speed_caps(points_mm, model.junction_deviation_mm, model.accel, model.draw_speed)
    n = len(length)
    return float(profile_seconds(length, caps, np.full(n, model.draw_speed), np.full(n, model.accel)).sum())


def estimate_plotter(strokes_mm: list[np.ndarray], model: PlotterModel, first_stroke: int = 0) -> TimeEstimate:
    """Estimated time of drawing ``strokes_mm[first_stroke:]`` from the origin and back.

    Each stroke: a rest-to-rest pen-up travel to its start, a pen drop, the pen-down run with
    junction speeds, a pen lift. Lengths in the estimate are metres.
    """
    here = np.zeros(2)
    drawing = travel = travel_mm = drawn_mm = 0.0
    strokes = strokes_mm[first_stroke:]
    for stroke in strokes:
        gap = float(np.hypot(*(stroke[0] - here)))
        travel += float(trapezoid_seconds(gap, model.travel_speed, model.accel))
        travel_mm += gap
        drawing += stroke_seconds(stroke, model)
        drawn_mm += float(np.linalg.norm(np.diff(stroke, axis=0), axis=1).sum())
        here = stroke[-1]
    home = float(np.hypot(*here))
    travel += float(trapezoid_seconds(home, model.travel_speed, model.accel))
    lifts = len(strokes) * (model.pen_lift_s + model.pen_drop_s)
    c = model.calibration
    return TimeEstimate(total_s=c * (drawing + travel + lifts), drawing_s=c * drawing, travel_s=c * travel, lifts_s=c * lifts,
                        n_strokes=len(strokes), n_lifts=len(strokes), n_waypoints=int(sum(len(s) for s in strokes)),
                        drawing_m=drawn_mm / 1000, travel_m=(travel_mm + home) / 1000)


def plotter_transition_cost(model: PlotterModel, mm_per_px: float):
    """The ``time`` planning objective on a plotter: seconds of a pen lift, the travel and a pen drop.

    Returns ``cost(from_xy_px (M, 2), to_xy_px (M, 2)) -> (M,)`` for :func:`robocodraw.planning.plan_drawing`
    (e.g. ``plotter_transition_cost(PlotterModel.preset("axidraw"), PageLayout().scale(width, height))``).
    """

    def cost(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        gap = np.hypot(*(np.asarray(b, float) - np.asarray(a, float)).reshape(-1, 2).T) * mm_per_px
        return model.calibration * (model.pen_lift_s + model.pen_drop_s + trapezoid_seconds(gap, model.travel_speed, model.accel))

    return cost


@dataclass
class PlotterProgram:
    """The G-code that a plotter job streams, split at the strokes so that a run can resume.

    Attributes
    ----------
    header, footer : list of str
        Lines before the first stroke (units, absolute mode, pen up) and after the last (home, end).
    blocks : list of list of str
        The lines of each drawn stroke of the plan (travel, pen down, draw, pen up, dwell).
    pen_changes : dict
        Drawn stroke index -> layer name, for every stroke but the first that starts a new layer.
    pen_up : list of str
        The pen-up command, sent after a stop.
    strokes_mm : list of ndarray
        Each drawn stroke in machine millimetres.
    first_stroke : int
        Strokes before this one are finished; the program draws the rest.
    """

    header: list[str]
    footer: list[str]
    blocks: list[list[str]]
    pen_changes: dict[int, str]
    pen_up: list[str]
    strokes_mm: list[np.ndarray]
    first_stroke: int = 0

    @property
    def n_strokes(self) -> int:
        """Strokes of the whole plan."""
        return len(self.blocks)


def gcode_lines(text: str) -> list[str]:
    """G-code lines as GRBL takes them: comments and blanks dropped, spaces trimmed."""
    out = []
    for line in text.splitlines():
        code = line.split(";")[0]
        while "(" in code and ")" in code:
            code = code[: code.index("(")] + code[code.index(")") + 1 :]
        code = code.strip()
        if code:
            out.append(code)
    return out


def build_plotter_program(plan: PlanStrokes, config: PlotterConfig, first_stroke: int = 0) -> PlotterProgram:
    """The checked G-code program that draws ``plan.strokes[first_stroke:]`` on the plotter.

    The G-code is the one ``robocodraw export --format gcode`` writes (vpype-gcode), at the
    machine's feeds; the pen changes between layers are left to the host. Every point is checked
    against the page and the machine's travel, and every line against GRBL's line length, before
    anything moves.

    Raises
    ------
    RobocodrawError
        A drawing off the page, a page larger than the machine, or a line GRBL cannot take.
    """
    strokes_mm = plotter_strokes_mm(plan, config)
    settings = config.streamed_gcode()
    text = gcode_text(plan_document(plan, config.layout), settings, config.layout.page_mm())
    header: list[str] = []
    footer: list[str] = []
    blocks: list[list[str]] = []
    changes: dict[int, str] = {}
    section = header
    for line in text.splitlines():
        if line.startswith(STROKE_MARK):
            blocks.append([])
            section = blocks[-1]
        elif line.startswith(LAYER_MARK):
            if blocks:
                changes[len(blocks)] = line.split(":", 1)[1].strip()
        elif line.startswith(END_MARK):
            section = footer
        else:
            section.extend(gcode_lines(line))
    if len(blocks) != len(plan.strokes):
        raise RobocodrawError(f"refused: the G-code holds {len(blocks)} strokes, the plan {len(plan.strokes)}")
    for line in header + footer + [line for block in blocks for line in block]:
        if len(line) > MAX_LINE_CHARS:
            raise RobocodrawError(f"refused: G-code line '{line[:40]}...' is longer than GRBL's {MAX_LINE_CHARS} characters")
    return PlotterProgram(header, footer, blocks, changes, gcode_lines(settings.pen_up.replace("\\n", "\n")), strokes_mm, first_stroke)


def parse_bed(text: str | None) -> tuple[float, float] | None:
    """``--bed WIDTHxHEIGHT`` (mm) as ``(width, height)``; ``None`` stays ``None`` (the preset's)."""
    if text is None:
        return None
    try:
        w, h = (float(v) for v in text.lower().split("x"))
    except ValueError:
        raise RobocodrawError(f"the `bed` must be WIDTHxHEIGHT in mm, e.g. 300x200; got {text!r}") from None
    return (finite_float(w, "the `bed` width (mm)", 0.0, limits.MAX_BED_MM, low_open=True),
            finite_float(h, "the `bed` height (mm)", 0.0, limits.MAX_BED_MM, low_open=True))


def plotter_config(preset: PlotterPreset | str = PlotterPreset.GRBL, layout: PageLayout | None = None,
                   gcode: GcodeSettings | None = None, bed: str | None = None) -> PlotterConfig:
    """A plotter job's settings: the preset's machine (with ``bed`` when given), the page, the pen commands.

    Without a ``layout`` the page is A4, turned to landscape where only that fits the machine's
    travel (the AxiDraw's 300 × 218 mm).

    Raises
    ------
    RobocodrawError
        An unknown preset, a bad bed size or page.
    """
    if preset not in PlotterPreset._value2member_map_ and not isinstance(preset, PlotterPreset):
        raise RobocodrawError(f"unknown plotter '{preset}': use {', '.join(p.value for p in PlotterPreset)}")
    machine = PlotterModel.preset(preset)
    size = parse_bed(bed)
    if size is not None:
        machine = dataclasses.replace(machine, width_mm=size[0], height_mm=size[1])
    if layout is None:
        layout = PageLayout()
        width, height = layout.page_mm()
        if (width > machine.width_mm or height > machine.height_mm) and height <= machine.width_mm and width <= machine.height_mm:
            layout = dataclasses.replace(layout, landscape=True)
    layout.page_mm()
    return PlotterConfig(machine, layout, gcode or GcodeSettings())
