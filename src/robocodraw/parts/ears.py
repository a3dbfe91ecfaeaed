"""Ears: where the silhouette beside the face runs round an ear, drawn as an ear joined to the jaw.

The person's silhouette passes outside the ears. Where hair covers them it is the hair's outline;
where it runs round a bare ear (near the jaw, with skin between), :func:`ear_pieces` draws that
run as an ear, one rounded C from the jaw and back, so a short-haired head does not read as hair
falling to the jaw.
"""

from __future__ import annotations

import numpy as np

from robocodraw.face import mesh as fm
from robocodraw.face.mesh import FaceMesh
from robocodraw.parts.zones import NOSE_WINGS, pixels
from robocodraw.strokes.extract import polyline_length, resample_polyline, smooth_polyline
from robocodraw.strokes.geometry import true_runs

#: One part's stroke before finishing: (points, part name).
Piece = tuple[np.ndarray, str]


#: An ear stands out of the jaw line at most this many eye distances (outer corners), between the
#: brows' height and :data:`EAR_LOBE` of the way from the nose's wings down to the chin.
EAR_OUT, EAR_LOBE = 0.4, 0.25
#: The band between the silhouette and the jaw there is an ear's skin, not hair: its median grey is
#: at least this share of the skin's, sampled from this share of the way in to that share (the
#: silhouette's and the jaw's own dark edges left out).
EAR_SKIN, EAR_BAND = 0.8, (0.2, 0.8)
#: Shortest run of silhouette (pixels) taken for an ear; shorter breaks in one (points) are closed.
MIN_EAR_RUN, EAR_GAP = 10.0, 6
#: Gaussian sigma (pixels) that rounds the ear's corners where it is joined to the jaw.
EAR_ROUND = 2.5


def ear_pieces(segment: np.ndarray, jaw: np.ndarray, jaw_distance: np.ndarray, mesh: FaceMesh, photo: np.ndarray,
               skin_grey: float) -> list[Piece]:
    """A piece of the hair's outline split where it runs round an ear (near the jaw, skin between).

    Parameters
    ----------
    segment : ndarray, shape (n, 2)
        A run of the silhouette above the chin (the frame's pixels).
    jaw : ndarray, shape (m, 2)
        The jaw's curve; ``jaw_distance`` is each pixel's distance to it.
    jaw_distance : ndarray of float, shape (S, S)
    mesh : FaceMesh
    photo : ndarray of uint8, shape (S, S)
        The aligned photo, whose grey between the silhouette and the jaw tells skin from hair.
    skin_grey : float
        The skin's median grey.

    Returns
    -------
    list of (points, part)
        The hair above and below each ear (``"hair"``) and each ear joined to the jaw at both its
        ends, one rounded C (``"ear"``); the whole segment as hair when it runs round no ear.
    """
    xy = mesh.points[:, :2]
    eye_distance = float(np.linalg.norm(xy[fm.OUTER_EYE_CORNERS[0]] - xy[fm.OUTER_EYE_CORNERS[1]]))
    top = float(xy[list(fm.BROW_IMAGE_LEFT) + list(fm.BROW_IMAGE_RIGHT), 1].mean())
    wing_y, chin_y = float(xy[list(NOSE_WINGS), 1].mean()), float(xy[fm.CHIN, 1])
    bottom = wing_y + EAR_LOBE * (chin_y - wing_y)
    rows, cols = pixels(segment, jaw_distance.shape)
    close = (segment[:, 1] >= top) & (segment[:, 1] <= bottom) & (jaw_distance[rows, cols] <= EAR_OUT * eye_distance)
    if not close.any():  # the crown, or hair far from the jaw: no ear to look for
        return [(segment, "hair")]
    dense_jaw = resample_polyline(np.asarray(jaw, np.float64), 1.0)
    nearest = dense_jaw[np.argmin(np.linalg.norm(segment[:, None, :] - dense_jaw[None, :, :], axis=2), axis=1)]
    t = np.linspace(*EAR_BAND, 5)[None, :, None]  # five samples across the band, its two edges left out
    between = segment[:, None, :] + t * (nearest - segment)[:, None, :]
    band = np.median(photo[pixels(between.reshape(-1, 2), photo.shape)].reshape(len(segment), -1), axis=1)
    ear = close & (band >= EAR_SKIN * skin_grey)
    for start, stop in true_runs(~ear):  # an ear's run broken for a few pixels is one ear
        if 0 < start and stop < len(ear) and stop - start <= EAR_GAP:
            ear[start:stop] = True
    pieces: list[Piece] = []
    done = 0
    for start, stop in true_runs(ear):
        if polyline_length(segment[start:stop]) < MIN_EAR_RUN:
            continue
        pieces.append((segment[done : start + 1], "hair"))
        joined = resample_polyline(np.vstack([nearest[start], segment[start:stop], nearest[stop - 1]]), 1.0)
        pieces.append((smooth_polyline(joined, EAR_ROUND), "ear"))
        done = stop - 1
    pieces.append((segment[done:], "hair"))
    return [(points, part) for points, part in pieces if len(points) >= 2]
