"""Generated plans and a URScript parser shared by the robot tests."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

MOVE = re.compile(r"^\s*(movel|movej)\(p\[([^\]]*)\],\s*a=([^,]+),\s*v=([^,\)]+)(?:,\s*r=([^\)]+))?\)")


def random_strokes(n: int = 74, seed: int = 0, size: int = 256, step: float = 6.0) -> list[list[list[float]]]:
    """Random-walk polylines of 2-20 points inside a ``size`` square image (as the peers' instances)."""
    rng = np.random.default_rng(seed)
    strokes = []
    for _ in range(n):
        k = int(rng.integers(2, 21))
        start = rng.uniform(0.15 * size, 0.85 * size, 2)
        walk = np.clip(start + np.cumsum(rng.normal(0, step, (k, 2)), axis=0), 0, size - 1)
        strokes.append(walk.round(3).tolist())
    return strokes


def write_plan(folder: Path, strokes, width: int = 256, height: int = 256, order=None, reversed_=None, home=(0, 256)) -> Path:
    """Write a ``plan.json`` as the planner does (order/reversed default to a random permutation)."""
    rng = np.random.default_rng(len(strokes))
    order = list(rng.permutation(len(strokes)).tolist()) if order is None else list(order)
    reversed_ = [bool(b) for b in rng.integers(0, 2, len(order))] if reversed_ is None else list(reversed_)
    plan = {
        "solver": "test",
        "seed": 0,
        "seconds": 0.0,
        "cost": 0.0,
        "lifts": len(order),
        "travel_px": 0.0,
        "home": list(home),
        "order": order,
        "reversed": reversed_,
        "width": width,
        "height": height,
        "strokes": strokes,
    }
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "plan.json"
    path.write_text(json.dumps(plan))
    return path


def parse_urscript(text: str) -> list[dict]:
    """Every ``movel``/``movej`` of a URScript text: kind, pose (6,), a, v, r."""
    moves = []
    for line in text.splitlines():
        m = MOVE.match(line)
        if m:
            pose = np.array([float(v) for v in m.group(2).split(",")])
            moves.append({"cmd": m.group(1), "pose": pose, "a": float(m.group(3)), "v": float(m.group(4)), "r": float(m.group(5) or 0)})
    return moves


def first_pen_down(uvz: np.ndarray) -> np.ndarray:
    """Board ``(u, v)`` of the first point below the paper surface in a sequence of ``(u, v, z)``."""
    uvz = np.asarray(uvz, dtype=float)
    return uvz[np.argmax(uvz[:, 2] < 0), :2]
