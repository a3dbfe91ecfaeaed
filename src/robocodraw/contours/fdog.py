"""Flow-based Difference of Gaussians (Kang, Lee & Chui 2007; Kang, Lee & Chui 2009)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from robocodraw.contours.etf import ETFConfig, TangentField, _as_unit_float, edge_tangent_flow
from robocodraw.errors import RobocodrawError


@dataclass(frozen=True)
class FDoGConfig:
    """Parameters of the (iterated) FDoG line filter.

    Attributes
    ----------
    sigma_c : float
        σ_c of the centre Gaussian of the DoG taken across the flow (gradient direction).
    sigma_s_ratio : float
        σ_s = ``sigma_s_ratio`` · σ_c, the surround Gaussian (1.6 in Kang et al.).
    rho : float
        ρ, weight of the surround Gaussian; below 1 so flat areas give a small positive response.
    sigma_m : float
        σ_m of the Gaussian that accumulates the DoG along the flow streamline, both ways.
    tau : float
        Threshold τ: a pixel is a line pixel when ``H < 0`` and ``1 + tanh(H) < τ``, where ``H``
        is the filter response on intensities scaled to [0, ``intensity_scale``].
    intensity_scale : float
        The value of white when ``H`` is computed (255 = Kang's 8-bit scale).
    iterations : int
        1 = plain FDoG; ``k`` > 1 pastes the lines of pass ``k − 1`` (black) onto the input image
        and filters again (iterated FDoG), which joins broken lines.
    step : float
        Streamline step length in pixels.
    etf : ETFConfig
        Parameters of the Edge Tangent Flow the filter follows.
    """

    sigma_c: float = 1.0
    sigma_s_ratio: float = 1.6
    rho: float = 0.99
    sigma_m: float = 3.0
    tau: float = 0.7
    intensity_scale: float = 255.0
    iterations: int = 2
    step: float = 1.0
    etf: ETFConfig = field(default_factory=ETFConfig)

    def __post_init__(self) -> None:
        if not (self.sigma_c > 0 and self.sigma_s_ratio > 1 and self.sigma_m > 0 and self.step > 0):
            raise RobocodrawError("FDoG needs sigma_c > 0, sigma_s_ratio > 1, sigma_m > 0 and step > 0")
        if not (0 < self.rho <= 1 and 0 < self.tau < 1 and self.intensity_scale > 0 and self.iterations >= 1):
            raise RobocodrawError("FDoG needs 0 < rho <= 1, 0 < tau < 1, intensity_scale > 0, iterations >= 1")


def fdog(gray: np.ndarray, config: FDoGConfig = FDoGConfig(), flow: TangentField | None = None) -> np.ndarray:
    """Line drawing of a grayscale image with the (iterated) FDoG filter.

    Parameters
    ----------
    gray : ndarray, shape (H, W)
        uint8 (0–255) or float (0–1) image, dark lines on light background or any photo.
    config : FDoGConfig
        Filter parameters.
    flow : TangentField, optional
        The image's edge tangent flow, when the caller has it (else made with ``config.etf``).

    Returns
    -------
    ndarray of bool, shape (H, W)
        True where a line pixel is.
    """
    img = _as_unit_float(gray)
    flow = flow if flow is not None else edge_tangent_flow(img, config.etf)
    return fdog_with_flow(img, flow, config)


def fdog_response(img: np.ndarray, flow: TangentField, config: FDoGConfig, streamline=None) -> np.ndarray:
    """The FDoG response ``H`` (before thresholding) of a [0, 1] float image along ``flow``.

    ``streamline`` is the output of :func:`streamline_maps` (computed here when omitted).
    """
    h, w = img.shape
    scaled = (img * np.float32(config.intensity_scale)).astype(np.float32)
    xs, ys = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    # 1-D DoG across the flow, along the gradient direction n = (ty, −tx).
    sigma_s = config.sigma_s_ratio * config.sigma_c
    half = max(1, int(math.ceil(3.0 * sigma_s)))
    offsets = np.arange(-half, half + 1, dtype=np.float64)
    centre = np.exp(-0.5 * (offsets / config.sigma_c) ** 2)
    surround = np.exp(-0.5 * (offsets / sigma_s) ** 2)
    kernel = centre / centre.sum() - config.rho * surround / surround.sum()
    across = np.zeros_like(scaled)
    for s, k in zip(offsets, kernel):
        if s == 0:
            across += np.float32(k) * scaled
            continue
        sample = cv2.remap(scaled, xs + np.float32(s) * flow.ty, ys - np.float32(s) * flow.tx,
                           cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        across += np.float32(k) * sample
    # Accumulate along the streamline through each pixel, both ways. A pixel without a tangent
    # has a streamline that stays put, so its response is the DoG value itself.
    if streamline is None:
        streamline = streamline_maps(flow, config)
    weights, (ys, xs), maps = streamline
    if len(ys) == 0:
        return across
    total = np.float32(weights[0]) * across[ys, xs]
    for wk, (mx, my) in zip(weights[1:], maps):
        sampled = cv2.remap(across, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        total += np.float32(wk) * sampled.ravel()[: len(ys)]
    response = across.copy()
    response[ys, xs] = total / np.float32(sum(weights))
    return response


def streamline_maps(flow: TangentField, config: FDoGConfig):
    """Sample positions along the flow streamline of every pixel that has a tangent, both directions.

    Tangents are looked up with nearest-neighbour sampling and flipped whenever they point
    against the direction travelled so far, so the trace keeps a consistent orientation;
    where the trace meets a pixel without a tangent it goes straight on.

    Returns
    -------
    (weights, (ys, xs), maps)
        ``weights[0]`` is the Gaussian weight of the pixel itself, then one weight per entry of
        ``maps``; ``ys, xs`` are the rows and columns of the traced pixels, and ``maps`` a list of
        ``(map_x, map_y)`` float32 blocks for :func:`cv2.remap` whose first ``len(ys)`` entries
        (in reading order) belong to those pixels.
    """
    h, w = flow.tx.shape
    steps = max(1, int(math.ceil(3.0 * config.sigma_m / config.step)))
    ys, xs = np.nonzero((flow.tx != 0) | (flow.ty != 0))
    if len(ys) == 0:
        return [1.0], (ys, xs), []
    field_xy = np.dstack([flow.tx, flow.ty]).astype(np.float32)
    # cv2.remap wants maps under 32767 columns: lay the traced pixels out as a block.
    start_x, start_y = _as_block(xs.astype(np.float32)), _as_block(ys.astype(np.float32))
    tan_x, tan_y = _as_block(flow.tx[ys, xs]), _as_block(flow.ty[ys, xs])
    weights = [1.0]
    maps = []
    for sign in (1.0, -1.0):
        px, py = start_x, start_y
        dx, dy = np.float32(sign) * tan_x, np.float32(sign) * tan_y
        for k in range(1, steps + 1):
            px = np.clip(px + np.float32(config.step) * dx, 0, w - 1)
            py = np.clip(py + np.float32(config.step) * dy, 0, h - 1)
            maps.append((px, py))
            weights.append(math.exp(-0.5 * (k * config.step / config.sigma_m) ** 2))
            if k == steps:
                break
            t = cv2.remap(field_xy, px, py, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
            nx, ny = t[..., 0], t[..., 1]
            flip = np.where(nx * dx + ny * dy < 0, np.float32(-1), np.float32(1))
            nx, ny = nx * flip, ny * flip
            keep = (nx == 0) & (ny == 0)
            dx, dy = np.where(keep, dx, nx), np.where(keep, dy, ny)
    return weights, (ys, xs), maps


_BLOCK_COLUMNS = 4096


def _as_block(values: np.ndarray) -> np.ndarray:
    """A 1-D array as a float32 ``(rows, ≤ 4096)`` block, zero-padded at the end."""
    n = len(values)
    cols = min(_BLOCK_COLUMNS, max(n, 1))
    rows = -(-n // cols)
    block = np.zeros(rows * cols, np.float32)
    block[:n] = values
    return block.reshape(rows, cols)


def fdog_with_flow(img: np.ndarray, flow: TangentField, config: FDoGConfig) -> np.ndarray:
    """Iterated FDoG of a [0, 1] float image along a precomputed tangent field."""
    streamline = streamline_maps(flow, config)
    current = img
    lines = np.zeros(img.shape, dtype=bool)
    for _ in range(config.iterations):
        response = fdog_response(current, flow, config, streamline)
        lines = (response < 0) & (1.0 + np.tanh(response) < config.tau)
        current = np.where(lines, np.float32(0), img)
    return lines
