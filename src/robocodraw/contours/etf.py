"""Edge Tangent Flow (Kang, Lee & Chui 2007): a smooth field of edge tangents."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from robocodraw.errors import RobocodrawError


@dataclass(frozen=True)
class ETFConfig:
    """Parameters of the Edge Tangent Flow.

    Attributes
    ----------
    radius : int
        Radius μ of the disk that each refinement pass averages over (w_s), in pixels.
    passes : int
        Number of refinement passes (Kang et al. use 2–3).
    eta : float
        Steepness η of the magnitude weight w_m = (1 + tanh(η (ĝ(y) − ĝ(x)))) / 2.
    presmooth : float
        σ of a Gaussian applied before the Sobel gradients (0 = none).
    """

    radius: int = 5
    passes: int = 3
    eta: float = 1.0
    presmooth: float = 0.0

    def __post_init__(self) -> None:
        if self.radius < 1 or self.passes < 0 or self.eta <= 0 or self.presmooth < 0:
            raise RobocodrawError("ETF needs radius >= 1, passes >= 0, eta > 0 and presmooth >= 0")


@dataclass
class TangentField:
    """Unit edge tangents ``(tx, ty)`` (x = column, y = row) and the normalised gradient magnitude.

    Pixels without any gradient have a zero tangent.
    """

    tx: np.ndarray
    ty: np.ndarray
    magnitude: np.ndarray


def _disk_offsets(radius: int) -> list[tuple[int, int]]:
    r = int(radius)
    return [(dy, dx) for dy in range(-r, r + 1) for dx in range(-r, r + 1) if dx * dx + dy * dy <= r * r]


def edge_tangent_flow(gray: np.ndarray, config: ETFConfig = ETFConfig()) -> TangentField:
    """Compute the Edge Tangent Flow of a grayscale image.

    Tangents start as the Sobel gradient rotated by 90°; each pass replaces a tangent by
    the sum over a disk of radius μ of ``φ w_m w_d t(y)``, where ``w_d = |t(x)·t(y)|``,
    ``φ = sign(t(x)·t(y))`` (so opposite tangents reinforce instead of cancelling) and
    ``w_m`` favours neighbours with a stronger gradient, then renormalises.

    Parameters
    ----------
    gray : ndarray, shape (H, W)
        Image; uint8 (0–255) or float (0–1).
    config : ETFConfig
        Radius, passes and weights.

    Returns
    -------
    TangentField
    """
    img = _as_unit_float(gray)
    if config.presmooth > 0:
        img = cv2.GaussianBlur(img, (0, 0), config.presmooth)
    gx = cv2.Sobel(img, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(img, cv2.CV_32F, 0, 1, ksize=3)
    mag = np.sqrt(gx * gx + gy * gy)
    top = float(mag.max())
    norm = mag / top if top > 0 else mag
    inv = np.where(mag > 1e-6, 1.0 / np.maximum(mag, 1e-12), 0.0).astype(np.float32)
    tx, ty = -gy * inv, gx * inv
    for _ in range(config.passes):
        tx, ty = _refine(tx, ty, norm, config)
    return TangentField(tx, ty, norm)


def _refine(tx: np.ndarray, ty: np.ndarray, norm: np.ndarray, config: ETFConfig):
    """One refinement pass. Pixels with a zero tangent keep it (every term has ``t(x)·t(y)``),
    so when few pixels have a tangent only those are computed."""
    active = (tx != 0) | (ty != 0)
    if active.mean() < 0.5:
        return _refine_sparse(tx, ty, norm, config, active)
    return _refine_dense(tx, ty, norm, config)


def _padded(a: np.ndarray, r: int) -> np.ndarray:
    return cv2.copyMakeBorder(a, r, r, r, r, cv2.BORDER_CONSTANT, value=0)


# The magnitude weight w_m = (1 + tanh(η(ĝ(y) − ĝ(x)))) / 2 equals E(y) / (E(x) + E(y)) with
# E = exp(2η ĝ): one exponential per pass and one division per neighbour. Together with
# φ w_d t(y) = (t(x)·t(y)) t(y), a pair of pixels x, y shares q = (t(x)·t(y)) / (E(x) + E(y)):
# x receives q E(y) t(y) and y receives q E(x) t(x).


def _refine_dense(tx: np.ndarray, ty: np.ndarray, norm: np.ndarray, config: ETFConfig):
    """Every pixel: each pair of neighbours is visited once (half the disk) and feeds both."""
    r = config.radius
    h, w = tx.shape
    energy = np.exp(np.float32(2.0 * config.eta) * norm).astype(np.float32)
    ux, uy = energy * tx, energy * ty
    ptx, pty, pe = _padded(tx, r), _padded(ty, r), _padded(energy, r)
    pux, puy = _padded(ux, r), _padded(uy, r)
    acc_x = np.zeros_like(ptx)
    acc_y = np.zeros_like(pty)
    centre = (slice(r, r + h), slice(r, r + w))
    acc_x[centre] += 0.5 * tx  # the pixel itself: q E t = t / 2
    acc_y[centre] += 0.5 * ty
    for dy, dx in _disk_offsets(r):
        if (dy, dx) <= (0, 0):  # visit each pair once: (dy, dx) > (0, 0) in lexicographic order
            continue
        sl = (slice(r + dy, r + dy + h), slice(r + dx, r + dx + w))
        sx, sy = ptx[sl], pty[sl]
        q = (tx * sx + ty * sy) / (energy + pe[sl])
        acc_x[centre] += q * pux[sl]
        acc_y[centre] += q * puy[sl]
        acc_x[sl] += q * ux
        acc_y[sl] += q * uy
    return _normalised(acc_x[centre], acc_y[centre])


def _refine_sparse(tx: np.ndarray, ty: np.ndarray, norm: np.ndarray, config: ETFConfig, active: np.ndarray):
    """Only pixels with a tangent, each gathering from its whole disk."""
    r = config.radius
    width = tx.shape[1] + 2 * r
    energy = np.exp(np.float32(2.0 * config.eta) * norm).astype(np.float32)
    ptx, pty, pe = _padded(tx, r).ravel(), _padded(ty, r).ravel(), _padded(energy, r).ravel()
    pux, puy = ptx * pe, pty * pe
    ys, xs = np.nonzero(active)
    base = (ys + r) * width + (xs + r)
    cx, cy, ce = ptx[base], pty[base], pe[base]
    acc_x = np.zeros_like(cx)
    acc_y = np.zeros_like(cy)
    for dy, dx in _disk_offsets(r):
        near = base + (dy * width + dx)
        q = (cx * ptx[near] + cy * pty[near]) / (ce + pe[near])
        acc_x += q * pux[near]
        acc_y += q * puy[near]
    nx, ny = _normalised(acc_x, acc_y)
    out_x, out_y = np.zeros_like(tx), np.zeros_like(ty)
    out_x[ys, xs], out_y[ys, xs] = nx, ny
    return out_x, out_y


def _normalised(vx: np.ndarray, vy: np.ndarray):
    length = np.sqrt(vx * vx + vy * vy)
    inv = np.where(length > 1e-9, 1.0 / np.maximum(length, 1e-12), 0.0).astype(np.float32)
    return vx * inv, vy * inv


def _as_unit_float(gray: np.ndarray) -> np.ndarray:
    """A 2-D float32 image in [0, 1] (uint8 and uint16 are scaled, floats taken as they are)."""
    arr = np.asarray(gray)
    if arr.ndim != 2 or arr.size == 0:
        raise RobocodrawError(f"expected a non-empty 2-D grayscale image, got shape {arr.shape}")
    if arr.dtype == np.uint8:
        return arr.astype(np.float32) / 255.0
    if arr.dtype == np.uint16:
        return arr.astype(np.float32) / 65535.0
    if arr.dtype == bool:
        return arr.astype(np.float32)
    out = arr.astype(np.float32)
    if not np.isfinite(out).all():
        raise RobocodrawError("grayscale image has NaN or infinite values")
    return out
