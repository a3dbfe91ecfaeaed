"""The sketch stage: contours (:mod:`robocodraw.contours`) then strokes (:mod:`robocodraw.strokes`).

:func:`sketch_image` traces a grayscale image into a :class:`~robocodraw.drawing.Drawing` in
memory; :func:`write_sketch_outputs` writes what ``robocodraw sketch`` and ``robocodraw draw``
keep of it. Both are called by the commands, the pipeline and the benchmarks.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from robocodraw.errors import RobocodrawError


def avatar_fdog_config():
    """FDoG settings for avatars, chosen by the portrait evaluation (benchmarks/portrait_lines.py):
    ρ = 0.997 instead of Kang's 0.99 keeps the faint outlines of a cartoon face (its jaw and
    nose are a few grey levels off the skin)."""
    from robocodraw.contours import FDoGConfig

    return FDoGConfig(rho=0.997)


def avatar_short_stroke_config():
    """Short-stroke pruning for avatars (benchmarks/portrait_lines.py): strokes under 12 px are
    drawn only inside the facial area and on a clear contrast (a nostril, a pupil), not the stubs
    of hair and clothes texture."""
    from robocodraw.face.align import FACE_AREA
    from robocodraw.strokes.prune import ShortStrokeConfig

    return ShortStrokeConfig(min_length=12.0, detail_area=FACE_AREA, min_contrast=20.0)


def sketch_image(gray, *, edges="fdog", shading: bool = False, fdog_config=None, xdog_config=None,
                 hatch_config=None, stroke_config=None, centre_config=None, short_config=None,
                 source: str = "image", timings: dict | None = None, flow=None):
    """Contours and strokes of a grayscale image.

    Parameters
    ----------
    gray : ndarray of uint8, shape (H, W) gray or (H, W, 3) RGB, or path-like
        The image, or its image file (read as gray).
    edges : EdgeMethod or str
        ``"fdog"`` or ``"xdog"``.
    shading : bool
        Add hatch lines in dark regions, as a layer of their own (:attr:`Layer.SHADING`; the
        contours are :attr:`Layer.CONTOURS`).
    fdog_config, xdog_config, hatch_config, stroke_config, centre_config
        Parameters (defaults when None); ``centre_config`` says which thin dark features are
        drawn once along their centre (:class:`~robocodraw.contours.CentreLineConfig`).
    short_config : ShortStrokeConfig, optional
        Which strokes shorter than its ``min_length`` are kept
        (:func:`~robocodraw.strokes.prune.prune_short_strokes`; None: all of them).
    source : str
        Name of the image, for the error message.
    timings : dict, optional
        Filled with the seconds spent in ``"contours"`` and ``"strokes"``.
    flow : TangentField, optional
        The image's edge tangent flow for FDoG, when the caller has it (made from ``fdog_config`` otherwise).

    Returns
    -------
    (lines, drawing)
        The cleaned binary line image that the strokes trace (True = ink) and the :class:`Drawing`.

    Raises
    ------
    RobocodrawError
        If the image yields no stroke at all (e.g. a blank page).
    """
    import numpy as np

    from robocodraw.drawing import Drawing
    from robocodraw.images import as_gray
    from robocodraw.strokes import StrokeConfig, strokes_from_clean
    from robocodraw.strokes.prune import prune_short_strokes

    gray = as_gray(gray)
    stroke_config = stroke_config or StrokeConfig()
    start = time.perf_counter()
    cleaned = line_layers(gray, edges=edges, shading=shading, fdog_config=fdog_config, xdog_config=xdog_config,
                          hatch_config=hatch_config, stroke_config=stroke_config, centre_config=centre_config, flow=flow)
    lines = np.logical_or.reduce([ink for _, ink in cleaned])
    middle = time.perf_counter()
    from robocodraw.contours import CentreLineConfig
    from robocodraw.contours.centre import centre_on_dark_lines, missed_thin_ink, thin_dark_features
    from robocodraw.drawing import Layer

    centre_config = centre_config or CentreLineConfig()
    strokes, stroke_layers = [], []
    for layer, ink in cleaned:  # each layer traced on its own: hatching never joins a contour
        part = strokes_from_clean(ink, stroke_config).strokes
        if layer is Layer.CONTOURS and centre_config.max_width > 0:  # centre lines to a fraction of a pixel
            thin = thin_dark_features(gray, centre_config)
            part = centre_on_dark_lines(part, gray, thin)
            missed = missed_thin_ink(part, gray, thin, centre_config.missed_area)
            if missed.any():  # the sides of a band where two thin lines run together
                part += strokes_from_clean(missed, replace(stroke_config, speck_area=0, fragment_length=0)).strokes
        strokes += part
        stroke_layers += [int(layer)] * len(part)
    if short_config is not None:
        keep = prune_short_strokes(strokes, gray, short_config)
        strokes = [s for s, k in zip(strokes, keep) if k]
        stroke_layers = [layer for layer, k in zip(stroke_layers, keep) if k]
    drawing = Drawing(lines.shape[1], lines.shape[0], strokes, stroke_layers)
    end = time.perf_counter()
    if timings is not None:
        timings.update(contours=middle - start, strokes=end - middle)
    if len(drawing) == 0:
        raise RobocodrawError(f"no strokes found in {source}: the image has no lines (blank or too faint?)")
    return lines, drawing



def line_layers(gray, *, edges="fdog", shading: bool = False, fdog_config=None, xdog_config=None, hatch_config=None,
                stroke_config=None, centre_config=None, flow=None):
    """The cleaned line images of :func:`sketch_image`, one per layer, before tracing.

    Returns
    -------
    list of (Layer, ndarray of bool)
        :attr:`Layer.CONTOURS` first, then :attr:`Layer.SHADING` with ``shading``.
    """
    from robocodraw.contours import CentreLineConfig, EdgeMethod, FDoGConfig, HatchConfig, XDoGConfig, hatch_shading, line_image
    from robocodraw.drawing import Layer
    from robocodraw.strokes import StrokeConfig, clean_lines

    stroke_config = stroke_config or StrokeConfig()
    raw = line_image(gray, EdgeMethod(edges), False, fdog_config or FDoGConfig(), xdog_config or XDoGConfig(),
                     centre_config=centre_config or CentreLineConfig(), flow=flow)
    layers = [(Layer.CONTOURS, raw)] + ([(Layer.SHADING, hatch_shading(gray, hatch_config or HatchConfig()))] if shading else [])
    return [(layer, clean_lines(ink, stroke_config.speck_area, stroke_config.hole_area, stroke_config.blob_width))
            for layer, ink in layers]


def sketch_avatar(avatar, *, shading: bool = False, source: str = "the avatar", timings: dict | None = None):
    """:func:`sketch_image` of an avatar with the avatar settings (:func:`avatar_fdog_config`,
    :func:`avatar_short_stroke_config`), as ``draw``, ``eval-portrait`` and ``bench paper`` trace it.

    Returns
    -------
    (lines, drawing)
    """
    return sketch_image(avatar, shading=shading, fdog_config=avatar_fdog_config(),
                        short_config=avatar_short_stroke_config(), source=source, timings=timings)

def sketch_portrait(avatar, face=None, *, shading: bool = False, parts_config=None, timings: dict | None = None):
    """The line stage of ``draw``: the avatar's contours, then, given its aligned face, the part-aware drawing.

    Parameters
    ----------
    avatar : ndarray of uint8, shape (S, S)
    face : AlignedFace, optional
        The aligned photo of the avatar (its face mesh and silhouette). None: the paper's line
        stage, the avatar's traced contours as they are (:func:`sketch_avatar`).
    shading : bool
        Add the avatar's hatch lines as a layer of their own.
    parts_config : PartsConfig, optional
    timings : dict, optional
        Filled with the seconds of ``"contours"`` and ``"strokes"`` (the parts included).

    Returns
    -------
    (lines, drawing)
        The avatar's line image and the drawing (:class:`~robocodraw.drawing.Drawing`).
    """
    import numpy as np

    from robocodraw.drawing import Drawing, Layer
    from robocodraw.parts import PartsConfig, draw_parts
    from robocodraw.strokes import strokes_from_clean

    if face is None:
        return sketch_avatar(avatar, shading=shading, timings=timings)
    start = time.perf_counter()
    layers = dict(line_layers(avatar, shading=shading, fdog_config=avatar_fdog_config()))
    lines = np.logical_or.reduce(list(layers.values()))
    middle = time.perf_counter()
    parts = draw_parts(avatar, layers[Layer.CONTOURS], face, parts_config or PartsConfig())
    hatching = strokes_from_clean(layers[Layer.SHADING]).strokes if shading else []
    portrait = Drawing(avatar.shape[1], avatar.shape[0], parts.drawing.strokes + hatching,
                       parts.drawing.layers + [int(Layer.SHADING)] * len(hatching))
    if timings is not None:
        timings.update(contours=middle - start, strokes=time.perf_counter() - middle)
    return lines, portrait


def sketch_likeness(face, avatar=None, *, shading: bool = False, parts_config=None, likeness_config=None,
                    timings: dict | None = None):
    """The line stage of ``draw``: the part-aware drawing, then the photo's own lines that make it the person's.

    The photo's lines (FDoG of the aligned photo, traced as :func:`sketch_image` traces them)
    give the parts their shape and, selected by zone within a drawing-time budget, the hair,
    facial hair, glasses, clothes and expression (:func:`~robocodraw.parts.likeness.likeness_strokes`).

    Parameters
    ----------
    face : AlignedFace
        The aligned photo, its face mesh and silhouette.
    avatar : ndarray of uint8, shape (S, S), optional
        An AvatarGAN avatar of it: the parts then snap onto the avatar's lines, and its dark hair
        gives the hairline and a few strands (the paper's cartoon deciding the features). None: the
        photo's lines alone.
    shading : bool
        Also hatch dark clothes, as a layer of their own (:attr:`Layer.SHADING`); the hair is
        always drawn with strokes along its own flow.
    parts_config : PartsConfig, optional
        Defaults to :data:`~robocodraw.parts.likeness.LIKENESS_PARTS` (no lid creases: the photo's
        own lines draw the lids where they are strong).
    likeness_config : LikenessConfig, optional
    timings : dict, optional
        Filled with the seconds of ``"contours"`` and ``"strokes"``.

    Returns
    -------
    (lines, drawing, likeness)
        The photo's line image thinned to 1 px centre lines (what ``contours.png`` shows), the
        :class:`~robocodraw.drawing.Drawing` (part-aware strokes, then the likeness strokes) and the
        :class:`~robocodraw.parts.likeness.Likeness` found.
    """
    from robocodraw.contours import FDoGConfig, edge_tangent_flow
    from robocodraw.drawing import Drawing, Layer
    from robocodraw.parts import LIKENESS_PARTS, LikenessConfig, draw_parts, face_zones, likeness_strokes
    from robocodraw.parts.attributes import glasses_score
    from robocodraw.parts.curls import curl_hair_outline
    from robocodraw.parts.own import OWN_PARTS, own_features
    from robocodraw.parts.portrait import drawable_area
    from robocodraw.parts.zones import mouth_is_open
    from robocodraw.strokes import strokes_from_clean
    from robocodraw.strokes.thinning import medial_thin

    parts_config = parts_config or LIKENESS_PARTS
    start = time.perf_counter()
    own = {}
    flow = edge_tangent_flow(face.image, FDoGConfig().etf)  # one flow for the lines and the hair's strokes
    lines, photo = sketch_image(face.image, source="the aligned photo", timings=own, flow=flow)
    zones = face_zones(face.mesh, face.person)  # one set of zones for the parts, the curls and the likeness
    likeness_config = likeness_config or LikenessConfig()
    if avatar is not None:
        avatar_lines = dict(line_layers(avatar, fdog_config=avatar_fdog_config()))[Layer.CONTOURS]
        parts = draw_parts(avatar, avatar_lines, face, parts_config, zones=zones)
    else:
        parts = draw_parts(None, lines, face, parts_config, zones=zones)
        if likeness_config.own_features:  # the person's brows, nose and mouth from the photo's lines
            glasses = likeness_config.glasses and glasses_score(lines, face.mesh) >= 1  # their frames stay theirs
            # an open mouth keeps the template's lips and teeth: the photo's lines of a smile are a tangle
            kept = OWN_PARTS if not mouth_is_open(face.mesh) else tuple(p for p in OWN_PARTS if p != "mouth")
            parts = own_features(parts, photo.strokes, face.mesh, avoid=zones.eyes if glasses else None, replace=kept)
    drawn, coherence = curl_hair_outline(parts.drawing.strokes, parts.parts, face, zones, likeness_config)
    likeness = likeness_strokes(face, lines, photo.strokes, drawn, likeness_config,
                                allowed=drawable_area(face.inside, int(round(parts_config.border))), flow=flow, zones=zones)
    likeness.hair_coherence = coherence
    strokes = drawn + likeness.strokes
    layers = parts.drawing.layers + [int(Layer.CONTOURS)] * len(likeness.strokes)
    if shading:  # dark clothes hatched; the hair has its own strokes along its flow
        from robocodraw.contours import hatch_shading

        hatching = strokes_from_clean(hatch_shading(face.image) & zones.clothes).strokes
        strokes, layers = strokes + hatching, layers + [int(Layer.SHADING)] * len(hatching)
    drawing = Drawing(face.image.shape[1], face.image.shape[0], strokes, layers)
    if timings is not None:
        timings.update(contours=own.get("contours", 0.0), strokes=time.perf_counter() - start - own.get("contours", 0.0))
    return medial_thin(lines), drawing, likeness


def write_sketch_outputs(out_dir, gray, lines, drawing) -> dict[str, Path]:
    """Write ``contours.png``, ``strokes.json``, ``sketch.svg`` and ``preview.png`` into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Folder (made if missing).
    gray : ndarray of uint8, shape (H, W)
        The traced image, faded under the preview.
    lines, drawing
        What :func:`sketch_image` returned.

    Returns
    -------
    dict
        Name -> path of each written file.
    """
    import cv2

    from robocodraw.files import write_atomic
    from robocodraw.images import save_gray
    from robocodraw.strokes.render import drawing_to_svg, render_preview

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise RobocodrawError(f"{out} is a file, expected a folder for the sketch")
    preview = render_preview(gray, lines, drawing)
    ok, png = cv2.imencode(".png", cv2.cvtColor(preview, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RobocodrawError(f"could not encode {out / 'preview.png'}")
    try:
        out.mkdir(parents=True, exist_ok=True)
        return {
            "contours": save_gray(out / "contours.png", lines),
            "strokes": drawing.save(out / "strokes.json"),
            "svg": write_atomic(out / "sketch.svg", drawing_to_svg(drawing)),
            "preview": write_atomic(out / "preview.png", png.tobytes()),
        }
    except OSError as exc:
        raise RobocodrawError(f"cannot write the outputs to {out}: {exc.strerror or exc}") from None
