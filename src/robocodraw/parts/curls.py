"""Curly hair drawn as illustrators draw it: the hair's outline as a row of bumps.

:func:`~robocodraw.parts.attributes.hair_coherence` says whether the hair runs one way or curls;
:func:`curl_hair_outline` redraws a curly head's outline above the ears with :func:`scalloped`.
"""

from __future__ import annotations

import numpy as np

from robocodraw.face import mesh as fm
from robocodraw.parts.attributes import CURL_DARK_SHARE, CURLY_COHERENCE, dark_hair_share, hair_coherence
from robocodraw.parts.likeness import LikenessConfig
from robocodraw.strokes.extract import resample_polyline


def scalloped(points: np.ndarray, away_from: np.ndarray, width: float, height: float) -> np.ndarray:
    """A polyline redrawn as a row of bumps bulging away from a point (a curly outline).

    Parameters
    ----------
    points : ndarray, shape (n, 2)
    away_from : ndarray, shape (2,)
        The bumps bulge away from it (the face's centre).
    width, height : float
        Bump spacing along the line and height (pixels).

    Returns
    -------
    ndarray, shape (m, 2)
        The bumps, each a half sine wave from one point of the line to the next ``width`` along it;
        the line itself when it is shorter than two bumps.
    """
    line = resample_polyline(np.asarray(points, np.float64), width)
    if len(line) < 3:
        return np.asarray(points, np.float64)
    t = np.linspace(0.0, 1.0, 7)[:-1]
    out = []
    for a, b in zip(line[:-1], line[1:]):
        step = b - a
        normal = np.array([-step[1], step[0]]) / max(float(np.hypot(*step)), 1e-9)
        if np.dot(normal, (a + b) / 2 - away_from) < 0:
            normal = -normal
        out.append(a + t[:, None] * step + height * np.sin(np.pi * t)[:, None] * normal)
    return np.vstack(out + [line[-1:]])


def curl_hair_outline(strokes: list[np.ndarray], parts: list[str], face, zones,
                      config: LikenessConfig = LikenessConfig()) -> tuple[list[np.ndarray], float]:
    """The part-aware strokes with the hair's outline above the ears scalloped, when the hair is curly.

    Parameters
    ----------
    strokes, parts : list
        The part-aware drawing's strokes and their parts (:class:`~robocodraw.parts.PortraitParts`).
    face : AlignedFace
    zones : FaceZones
        The face's zones (:func:`~robocodraw.parts.zones.face_zones`): the hair's and the skin's.
    config : LikenessConfig

    Returns
    -------
    (strokes, coherence)
        The strokes (the same list when the hair is not curly or ``config.curls`` is off) and the
        hair's :func:`~robocodraw.parts.attributes.hair_coherence`. Curly is a coherence under
        :data:`~robocodraw.parts.attributes.CURLY_COHERENCE`, hair standing off the skull
        (:data:`MIN_CURL_HEIGHT`) and darker than the skin over a share of the zone
        (:data:`~robocodraw.parts.attributes.CURL_DARK_SHARE`).
    """
    coherence = hair_coherence(face.image, zones.hair)
    xy = face.mesh.points[:, :2]
    if (not config.curls or coherence >= CURLY_COHERENCE or _hair_height(face.person, xy) < MIN_CURL_HEIGHT
            or dark_hair_share(face.image, zones.hair, zones.skin) < CURL_DARK_SHARE):
        return strokes, coherence
    centre, ear_y = xy.mean(axis=0), float(xy[list(fm.EARS), 1].mean())
    out = []
    for stroke, part in zip(strokes, parts):
        if part != "hair":
            out.append(stroke)
            continue
        above = stroke[:, 1] < ear_y
        pieces, start = [], 0
        for i in range(1, len(stroke) + 1):  # runs above and below the ears, sharing their end points
            if i == len(stroke) or above[i] != above[start]:
                run = stroke[start : min(i + 1, len(stroke))]
                pieces.append(scalloped(run, centre, config.curl_width, config.curl_height) if above[start] else run)
                start = i
        out.append(np.vstack([pieces[0]] + [piece[1:] for piece in pieces[1:]]))
    return out, coherence


#: Curls stand off the skull: the hair above the forehead's top is at least this share of the face's
#: height (forehead to chin). On the labelled photos curly heads measured 0.42 to 0.58 and shaved or
#: bald ones 0.30 to 0.36 (whose stubble's texture turns as curls do).
MIN_CURL_HEIGHT = 0.38
def _hair_height(person: np.ndarray, xy: np.ndarray) -> float:
    """How far the silhouette rises above the forehead's top, as a share of the forehead-to-chin height."""
    column = int(np.clip(round(float(xy[fm.FOREHEAD, 0])), 0, person.shape[1] - 1))
    rows = np.flatnonzero(person[:, column] > 0.5)
    top = float(rows[0]) if len(rows) else float(xy[fm.FOREHEAD, 1])
    return (float(xy[fm.FOREHEAD, 1]) - top) / max(float(xy[fm.CHIN, 1] - xy[fm.FOREHEAD, 1]), 1.0)


