"""Thinning a binary line image to a 1-px, 8-connected skeleton that stays in the middle of each line."""

from __future__ import annotations

import ctypes
from functools import lru_cache

import cv2
import numpy as np

from robocodraw.errors import RobocodrawError


def _patterns() -> np.ndarray:
    """The 512 3×3 neighbourhoods, bit ``k`` = pixel ``k`` in reading order (4 = centre)."""
    bits = (np.arange(512)[:, None] >> np.arange(9)[None, :]) & 1
    return bits.reshape(512, 3, 3).astype(bool)


@lru_cache(maxsize=1)
def _tables() -> tuple[np.ndarray, np.ndarray]:
    """(keep, cornerness): which centres must stay (deleting them would change the topology, or they
    end a line), and 9 − ink count of each neighbourhood."""
    def pieces(pattern: np.ndarray) -> int:
        return cv2.connectedComponents(pattern.astype(np.uint8), connectivity=8)[0] - 1

    keep = np.zeros(512, np.uint8)
    for index, pattern in enumerate(_patterns()):
        if not pattern[1, 1]:
            continue
        without = pattern.copy()
        without[1, 1] = False
        # As scikit-image's medial_axis: keep a pixel whose deletion changes the number of
        # 8-connected pieces around it, or that has fewer than two ink neighbours (a line end).
        changes = pieces(pattern) != pieces(without)
        keep[index] = 1 if changes or pattern.sum() < 3 else 0
    cornerness = 9 - _patterns().reshape(512, 9).sum(axis=1)
    return keep, cornerness


def _neighbourhood_index(mask: np.ndarray) -> np.ndarray:
    padded = np.pad(mask.astype(np.int32), 1)
    h, w = mask.shape
    index = np.zeros((h, w), np.int32)
    for k in range(9):
        dy, dx = divmod(k, 3)
        index |= padded[dy : dy + h, dx : dx + w] << k
    return index


def medial_thin(mask: np.ndarray) -> np.ndarray:
    """Medial-axis thinning: peel pixels in order of increasing distance to the background.

    The result is 1 px wide and 8-connected like a Zhang–Suen skeleton, but it runs along the
    ridge of the distance transform, so it stays in the middle of wide lines and reaches into
    line ends instead of stopping short of them. Deterministic (ties broken by position).

    Parameters
    ----------
    mask : ndarray of bool, shape (H, W)

    Returns
    -------
    ndarray of bool, shape (H, W)
    """
    ink = np.ascontiguousarray(mask, dtype=bool)
    if not ink.any():
        return ink.copy()
    table, cornerness = _tables()
    distance = cv2.distanceTransform(ink.astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    corner = cornerness[_neighbourhood_index(ink)]
    ys, xs = np.nonzero(ink)
    order = np.lexsort((np.arange(len(ys)), corner[ys, xs], distance[ys, xs])).astype(np.int64)
    result = ink.astype(np.uint8)
    ys, xs = ys.astype(np.int64), xs.astype(np.int64)
    table = np.ascontiguousarray(table, np.uint8)
    pointer = lambda a, kind: a.ctypes.data_as(ctypes.POINTER(kind))  # noqa: E731
    done = _library().rc_thin_loop(pointer(result, ctypes.c_uint8), result.shape[0], result.shape[1],
                                   pointer(ys, ctypes.c_int64), pointer(xs, ctypes.c_int64), pointer(order, ctypes.c_int64),
                                   len(order), pointer(table, ctypes.c_uint8))
    if done < 0:
        raise RobocodrawError("thinning: a pixel index outside the image (a bug)")
    return result.astype(bool)


@lru_cache(maxsize=1)
def _library() -> ctypes.CDLL:
    """The compiled thinning loop (``_thin.c``, built at install)."""
    from robocodraw.native import load_library

    lib = load_library("robocodraw.strokes._thin", "the stroke stage's compiled part")
    u8, i64 = ctypes.POINTER(ctypes.c_uint8), ctypes.POINTER(ctypes.c_int64)
    lib.rc_thin_loop.argtypes = [u8, ctypes.c_int64, ctypes.c_int64, i64, i64, i64, ctypes.c_int64, u8]
    lib.rc_thin_loop.restype = ctypes.c_int64
    return lib
