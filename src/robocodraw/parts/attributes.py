"""What the photo has that a drawing must show: a beard (:func:`beard_score`) and glasses (:func:`glasses_score`).

Both are simple measures of the aligned photo, its face mesh and its line image (texture and
darkness below the nose, a cheek shut in by a frame); :mod:`robocodraw.parts.likeness` draws the
beard's and the frames' strokes when they are found.
"""

from __future__ import annotations

import cv2
import numpy as np

from robocodraw.face import mesh as fm

#: Where a beard grows, as pairs of mesh points and how far from the first to the second: the
#: upper lip (moustache), the chin and the lower cheeks beside the mouth.
BEARD_PATCHES = {"lip": ((2, 0, 0.5), (98, 39, 0.5), (327, 269, 0.5)),
                 "chin": ((17, 152, 0.5), (84, 148, 0.5), (314, 377, 0.5)),
                 "jaw": ((61, 172, 0.5), (291, 397, 0.5), (61, 136, 0.5), (291, 365, 0.5))}
#: Mesh points on the upper cheeks, whose skin the beard patches are compared with.
CHEEK_PATCHES = (118, 347, 101, 330)
#: Least cheek texture (grey levels) that the beard's is divided by.
CHEEK_TEXTURE_FLOOR = 3.0
#: Mesh points on the nose's bridge and the forehead's middle: skin where no beard grows. A full beard
#: can grow up the cheeks (their texture is then the beard's), so the beard's texture is divided by
#: the smoother of the cheeks' and these.
BRIDGE_PATCHES = (6, 197, 168, 9, 151)


#: The scale (Gaussian sigma, pixels) whose detail counts as fine texture: hairs and stubble, not
#: the shading of the face.
FINE_TEXTURE_SIGMA = 1.5


def fine_texture(image: np.ndarray) -> np.ndarray:
    """How much each pixel differs from its blurred neighbourhood (float32): the fine texture of hair."""
    image = image.astype(np.float32)
    return np.abs(image - cv2.GaussianBlur(image, (0, 0), FINE_TEXTURE_SIGMA))


def _patch_mean(image: np.ndarray, point: np.ndarray, radius: int = 3) -> float:
    x, y = np.clip(np.round(point).astype(int), 0, np.array(image.shape[::-1]) - 1)
    return float(image[max(0, y - radius) : y + radius + 1, max(0, x - radius) : x + radius + 1].mean())


def beard_score(gray: np.ndarray, mesh) -> float:
    """How bearded a face looks: the fine texture where a beard grows against the upper cheeks', and
    the upper lip's darkness.

    The mean, over the upper lip, the chin and the lower cheeks, of the ratio of their fine texture
    (mean absolute difference from a Gaussian blur of σ 1.5 px) to the skin's (the smoother of the
    upper cheeks and the nose's bridge: a full beard grows up the cheeks), plus how much darker than
    the cheeks the upper lip is (a share). On 93 labelled training photos (neutral) a shaven
    face scores 1.0 to 2.4, a beard, moustache, goatee or heavy stubble 1.7 to 4.5 (AUC 0.98); on the
    same people smiling (77 photos) AUC 0.95, a shaven face up to 2.7, and 3.4 with the mouth open
    (press photos of people speaking showed it:
    :class:`~robocodraw.parts.likeness.LikenessConfig` asks more then).

    Parameters
    ----------
    gray : ndarray of uint8, shape (S, S)
        The aligned photo.
    mesh : FaceMesh
        Its landmarks in the frame.

    Returns
    -------
    float
    """
    image = gray.astype(np.float32)
    texture = fine_texture(image)
    xy = mesh.points[:, :2]

    def where(a: int, b: int, t: float) -> np.ndarray:
        return xy[a] * (1 - t) + xy[b] * t

    cheek_grey = float(np.median([_patch_mean(image, xy[i]) for i in CHEEK_PATCHES]))
    # floored near the 5th percentile of 93 training photos' cheeks (2.7): a made-up, very smooth cheek
    # would otherwise make any texture below the nose look like a beard
    skin_texture = max(min(float(np.median([_patch_mean(texture, xy[i]) for i in patches]))
                           for patches in (CHEEK_PATCHES, BRIDGE_PATCHES)), CHEEK_TEXTURE_FLOOR)
    ratios = [np.mean([_patch_mean(texture, where(*p)) for p in patches]) / skin_texture for patches in BEARD_PATCHES.values()]
    lip_dark = 1.0 - np.mean([_patch_mean(image, where(*p)) for p in BEARD_PATCHES["lip"]]) / max(cheek_grey, 1.0)
    return round(float(np.mean(ratios) + lip_dark), 3)


def glasses_score(lines: np.ndarray, mesh) -> int:
    """How many eyes (0, 1 or 2) are shut in by the photo's lines just below the lower lid, as a frame shuts them in.

    The upper cheek a quarter of an eye width under each lower lid is flood-filled within the
    photo's line image (lines widened by a pixel), inside a box of 1.3 eye widths beside the eye;
    without glasses the fill runs out of the box down the cheek, with a frame round the eye it
    stays inside. On 59 training photos (none with glasses) no eye was shut in; with thin frames
    drawn onto them (:func:`robocodraw.evaluation.attributes.with_glasses`) nearly all had one
    (a seed 0.18 eye widths under the lid found 57 % of them, 0.25 nearly all, with no false one).
    Where that seed falls on a line (a thick frame's rim), one in the lens just under the lid counts
    when what shuts it in is as wide as a lens (:data:`GLASSES_LENS_AREA`).

    Parameters
    ----------
    lines : ndarray of bool, shape (S, S)
        The aligned photo's line image.
    mesh : FaceMesh

    Returns
    -------
    int
    """
    xy = mesh.points[:, :2]
    walls = cv2.dilate(lines.astype(np.uint8), np.ones((3, 3), np.uint8))
    h, w = lines.shape
    count = 0
    for eye, (_, lower) in ((fm.EYE_IMAGE_LEFT, fm.LIDS_IMAGE_LEFT), (fm.EYE_IMAGE_RIGHT, fm.LIDS_IMAGE_RIGHT)):
        points = mesh.part(eye)
        width, centre = float(np.ptp(points[:, 0])), points.mean(axis=0)
        x0, x1 = int(max(0, centre[0] - 1.3 * width)), int(min(w, centre[0] + 1.3 * width))
        y0, y1 = int(max(0, centre[1] - 1.0 * width)), int(min(h, centre[1] + 1.1 * width))
        box = walls[y0:y1, x0:x1]
        shut = _shut_in(box, xy[lower] + np.array([0.0, 0.25 * width]) - [x0, y0])  # a quarter of the eye width under the lid
        if shut is None:  # on a line there, as on a thick frame's lower rim: the lens above it, if it is a wide one
            lens = _shut_in(box, xy[lower] + np.array([0.0, GLASSES_LENS_SEED * width]) - [x0, y0])
            shut = lens is not None and lens >= GLASSES_LENS_AREA * width**2
        count += bool(shut)
    return count


#: Where a thick frame's lower rim lies under the seed, a seed this share of the eye's width under the
#: lower lid (in the lens) is tried; its shut-in area counts as a lens from this many eye widths²
#: up. Under bare eyes such a seed is shut in by the lid and a fold at most 0.28 eye widths² on the
#: 157 labelled and press photos; a real pair's lens (one press photo with thick frames) 0.5 and 0.72.
GLASSES_LENS_SEED, GLASSES_LENS_AREA = 0.1, 0.4


def _shut_in(walls: np.ndarray, seed: np.ndarray) -> float | bool | None:
    """The area (pixels) that a flood fill from ``seed`` covers when the walls shut it in, False when
    it runs out to the box's edge, None when the seed lies on a wall or outside the box."""
    sx, sy = int(round(float(seed[0]))), int(round(float(seed[1])))
    if not (0 <= sx < walls.shape[1] and 0 <= sy < walls.shape[0]) or walls[sy, sx]:
        return None
    fill = np.zeros((walls.shape[0] + 2, walls.shape[1] + 2), np.uint8)
    cv2.floodFill(walls.copy(), fill, (sx, sy), 2, flags=4)
    filled = fill[1:-1, 1:-1].astype(bool)
    if filled[0].any() or filled[-1].any() or filled[:, 0].any() or filled[:, -1].any():
        return False
    return float(filled.sum())


#: Gaussian scale (pixels of the 256² frame) over which the hair's local orientation is averaged.
COHERENCE_SIGMA = 4.0
#: Fewest hair-zone pixels worth measuring (a bald head's zone is a thin band: nothing to say).
MIN_HAIR_PIXELS = 200
#: Hair whose coherence (weighted by the gradients' energy) is under this is curly. On the labelled
#: training photos curls scored 0.43 to 0.62 (all but one under 0.60), straight, wavy and cropped
#: hair 0.61 to 0.9 (held-out: curls 0.53 to 0.63, the rest 0.64 and up); the threshold lies between.
CURLY_COHERENCE = 0.605
#: Curls show as hair darker than the skin (under this share of the skin's median grey) over at
#: least :data:`CURL_DARK_SHARE` of the hair zone; curly heads on the labelled photos 0.34 to 0.76.
#: Thin white hair on a light background is flat: its noise turns every way, as curls do.
CURL_DARK, CURL_DARK_SHARE = 0.8, 0.25


def hair_coherence(gray: np.ndarray, hair: np.ndarray) -> float:
    """How much the hair runs one way: the coherence of the photo's structure tensor in the hair zone.

    Coherence is ``sqrt((Jxx - Jyy)² + 4 Jxy²) / (Jxx + Jyy)`` of the gradients' tensor averaged
    over :data:`COHERENCE_SIGMA`: 1 where every gradient points one way (straight or wavy hair
    combed in one direction), lower where the directions turn within a few pixels (curls, coils).
    Its mean over the zone is weighted by the tensor's energy ``Jxx + Jyy``: the hair's strands
    count, flat background and skin (whose noise points every way) hardly.

    Parameters
    ----------
    gray : ndarray of uint8, shape (S, S)
        The aligned photo.
    hair : ndarray of bool, shape (S, S)
        The hair zone (:attr:`~robocodraw.parts.zones.FaceZones.hair`).

    Returns
    -------
    float
        In [0, 1]; 1.0 when the hair zone has fewer than :data:`MIN_HAIR_PIXELS` pixels.
    """
    if int(hair.sum()) < MIN_HAIR_PIXELS:
        return 1.0
    image = gray.astype(np.float32)
    gx, gy = cv2.Sobel(image, cv2.CV_32F, 1, 0), cv2.Sobel(image, cv2.CV_32F, 0, 1)
    jxx, jyy, jxy = (cv2.GaussianBlur(a, (0, 0), COHERENCE_SIGMA) for a in (gx * gx, gy * gy, gx * gy))
    energy = jxx + jyy
    anisotropy = np.sqrt((jxx - jyy) ** 2 + 4 * jxy**2)  # coherence × energy
    return round(float(anisotropy[hair].sum() / (energy[hair].sum() + 1e-6)), 3)


def dark_hair_share(gray: np.ndarray, hair: np.ndarray, skin: np.ndarray) -> float:
    """The share of the hair zone darker than :data:`CURL_DARK` times the skin's median grey (0 when either is empty)."""
    if not hair.any() or not skin.any():
        return 0.0
    return float((gray[hair] < CURL_DARK * float(np.median(gray[skin]))).mean())


#: Gaussian scale (pixels) over which the beard's fine texture is averaged before it is thresholded.
BEARD_TEXTURE_SIGMA = 3.0
#: A beard pixel's texture is at least this multiple of the cheeks' (and above the midpoint between
#: the cheeks' median and the beard zone's upper quartile).
BEARD_TEXTURE_RATIO = 1.5
#: How far below the subnasale (pixels) the nostrils' shadow reaches: a beard is looked for below that.
NOSTRIL_SHADOW_PX = 3.0
#: Smallest beard patch kept (pixels of the 256² frame): nostril shadows and moles are smaller.
MIN_BEARD_AREA = 300


def beard_region(gray: np.ndarray, zones, mesh) -> tuple[np.ndarray, np.ndarray]:
    """Where the face's hair grows below the nose: the pixels of fine, dense texture, as patches.

    The fine texture (as :func:`beard_score` measures it) averaged over :data:`BEARD_TEXTURE_SIGMA`,
    thresholded between the cheeks' level and the beard zone's upper quartile, below the nostrils'
    shadow and away from the lips, opened and closed into patches of at least :data:`MIN_BEARD_AREA`.

    Parameters
    ----------
    gray : ndarray of uint8, shape (S, S)
    zones : FaceZones
    mesh : FaceMesh

    Returns
    -------
    (region, searched) : ndarray of bool, shape (S, S)
        The beard's patches, and where they were looked for: a patch's edge along the border of
        ``searched`` (the nostrils' line, the lips, the face oval) is that border, not the beard's.
    """
    image = gray.astype(np.float32)
    texture = cv2.GaussianBlur(fine_texture(image), (0, 0), BEARD_TEXTURE_SIGMA)
    rows = np.arange(gray.shape[0])[:, None]
    # below the nostrils' shadow (a clean upper lip's texture is the nostrils' edges) and away from the lips
    below_nose = (zones.face & (rows > mesh.points[fm.SUBNASALE, 1] + NOSTRIL_SHADOW_PX)
                  & ~cv2.dilate(zones.mouth.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool))
    if not below_nose.any() or not zones.cheeks.any() or not zones.beard.any():
        return np.zeros(gray.shape, bool), below_nose
    cheek, beard = float(np.median(texture[zones.cheeks])), float(np.percentile(texture[zones.beard], 75))
    region = (below_nose & (texture > max(BEARD_TEXTURE_RATIO * cheek, (cheek + beard) / 2))).astype(np.uint8)
    region = cv2.morphologyEx(region, cv2.MORPH_OPEN, np.ones((5, 5), np.uint8))
    region = cv2.morphologyEx(region, cv2.MORPH_CLOSE, np.ones((7, 7), np.uint8))
    count, labels, stats, _ = cv2.connectedComponentsWithStats(region)
    keep = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] >= MIN_BEARD_AREA)
    return np.isin(labels, keep[keep > 0]), below_nose
