"""Choosing the likeness strokes within a drawing-time budget: candidates, their price, chains, the selection.

Each candidate line (:class:`Candidate`) is priced in seconds of arm time (:func:`price`, the model
:class:`~robocodraw.parts.likeness.LikenessConfig` fits to the UR5 estimate), hair and beard lines
are joined pen down where they meet (:func:`chained`), and :func:`select` buys the lines that say
most per second, counting only what each adds to what is already drawn.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import cv2
import numpy as np

from robocodraw.parts.zones import pixels
from robocodraw.robot.curves import segments, turn_cosines
from robocodraw.strokes.extract import polyline_length, resample_polyline


@dataclass
class Candidate:
    """A line that may join the drawing: its points, its part and how much it says (its score)."""

    points: np.ndarray
    part: str
    score: float


#: A chain of hair (or beard) strokes stops growing at this length (pixels): longer, it would be one
#: tangle bought whole or not at all, where its pieces should compete for the budget one by one.
CHAIN_MAX_LENGTH = 150.0


def chained(candidates: list[Candidate], zone: np.ndarray, reach: float) -> list[Candidate]:
    """Candidates joined end to end, pen down, where an end lies within ``reach`` of another's and the
    straight join runs inside ``zone`` (the hair, the beard): one stroke where there were several.

    Longest first, each chain grows at its tail, then at its head, by the nearest free end, up to
    :data:`CHAIN_MAX_LENGTH`; a chain keeps its first stroke's part.
    """
    pool = sorted(candidates, key=lambda c: polyline_length(c.points), reverse=True)
    free = [True] * len(pool)
    ends = np.array([[c.points[0], c.points[-1]] for c in pool], np.float64).reshape(-1, 2, 2)
    out = []
    for i, seed in enumerate(pool):
        if not free[i]:
            continue
        free[i] = False
        chain, score = np.asarray(seed.points, np.float64), seed.score
        for _ in range(2):  # the tail, then (reversed) the head
            while True:
                gaps = np.linalg.norm(ends - chain[-1], axis=2)
                gaps[~np.array(free)] = np.inf
                j, side = np.unravel_index(int(np.argmin(gaps)), gaps.shape)
                if not np.isfinite(gaps[j, side]) or gaps[j, side] > reach:
                    break
                nxt = np.asarray(pool[j].points, np.float64)
                nxt = nxt if side == 0 else nxt[::-1]
                bridge = np.linspace(chain[-1], nxt[0], max(2, int(np.ceil(gaps[j, side])) + 1))
                if not zone[pixels(bridge, zone.shape)].all() or polyline_length(chain) + polyline_length(nxt) > CHAIN_MAX_LENGTH:
                    break
                chain, score = np.vstack([chain, nxt]), score + pool[j].score
                free[j] = False
            chain = chain[::-1]
        out.append(Candidate(chain, seed.part, score))
    return out


def turning(stroke: np.ndarray) -> float:
    """Total absolute turn (radians) along a polyline (its zero-length steps skipped)."""
    length, unit = segments(np.asarray(stroke, np.float64))
    return float(np.arccos(turn_cosines(unit[length > 1e-9])).sum())


def price(strokes: list[np.ndarray], stroke_s: float, pixel_s: float, turn_s: float) -> float:
    """Estimated seconds of drawing some strokes: ``stroke_s`` a stroke (lift, travel, lowering),
    ``pixel_s`` a pixel of pen-down line and ``turn_s`` a radian it turns (the arm slows in curves)."""
    return sum(stroke_s + pixel_s * polyline_length(s) + turn_s * turning(s) for s in strokes)


#: A candidate is worth only its share farther than this (pixels) from the strokes drawn or chosen
#: before it: a second line beside the first says little more (the telling lines of each region,
#: not the densest region's every line, as a ponytail or a collar beside a crown of texture).
NOVELTY_PX = 4.0
#: A candidate with less than this share of it new is left out (it would repeat what is drawn).
MIN_NOVELTY = 0.25


def select(ranked: list[Candidate], costs: dict[int, float], budget: float, quotas: dict[str, int],
            reserves: dict[str, float], near_drawn: np.ndarray, duplicate: float) -> tuple[list[Candidate], float]:
    """The candidates drawn, best new value per second first, and the seconds left of ``budget``.

    A candidate's value is its score times its share that is new (farther than ``duplicate`` from
    the strokes drawn, ``near_drawn`` being each pixel's distance to them, and than :data:`NOVELTY_PX`
    from those chosen before it), found lazily (a value only falls as more is chosen). First each
    reserve (the seconds a beard or glasses added to the budget) goes to its own part's candidates;
    then the best of each part in turn up to its quota (none crowded out by another part's long
    strokes); then the rest compete for what is left. ``costs`` holds each candidate's price in
    seconds, by ``id``.
    """
    covered = (near_drawn <= duplicate).astype(np.uint8)
    at = {id(c): pixels(resample_polyline(np.asarray(c.points, np.float64), 1.0), covered.shape) for c in ranked}
    chosen: list[Candidate] = []
    taken: set[int] = set()

    def ratio(candidate: Candidate) -> float:
        new = 1.0 - float(covered[at[id(candidate)]].mean())
        return candidate.score * new / costs[id(candidate)] if new >= MIN_NOVELTY else 0.0

    def pick(pool: list[Candidate], limit: float) -> Candidate | None:
        heap = [(-candidate.score / costs[id(candidate)], order, candidate) for order, candidate in enumerate(pool)
                if id(candidate) not in taken and costs[id(candidate)] <= limit]
        heapq.heapify(heap)
        while heap:
            _, order, candidate = heapq.heappop(heap)
            value = ratio(candidate)
            if value <= 0:
                continue
            if not heap or value >= -heap[0][0]:
                return candidate
            heapq.heappush(heap, (-value, order, candidate))
        return None

    def take(candidate: Candidate) -> None:
        nonlocal budget
        chosen.append(candidate)
        taken.add(id(candidate))
        budget -= costs[id(candidate)]
        cv2.polylines(covered, [np.round(candidate.points).astype(np.int32)], False, 1, int(2 * NOVELTY_PX + 1))

    for part, reserve in reserves.items():
        own = [c for c in ranked if c.part == part]
        while (candidate := pick(own, min(reserve, budget))) is not None:
            reserve -= costs[id(candidate)]
            take(candidate)
    by_part = {part: [c for c in ranked if c.part == part] for part in quotas}
    for turn in range(max(quotas.values())):
        for part, count in quotas.items():
            if turn < count and (candidate := pick(by_part[part], budget)) is not None:
                take(candidate)
    while (candidate := pick(ranked, budget)) is not None:
        take(candidate)
    return chosen, budget
