"""GTSPLIB files (``.gtsp``): TSPLIB headers plus ``GTSP_SETS`` and a ``GTSP_SET_SECTION``.

Supported weights: ``EUC_2D`` (TSPLIB ``nint`` rounding), ``CEIL_2D``, and ``EXPLICIT`` matrices in
``FULL_MATRIX``, ``UPPER_ROW``, ``LOWER_ROW``, ``UPPER_DIAG_ROW`` or ``LOWER_DIAG_ROW`` form. Headers
may use ``KEY: value``, ``KEY : value`` or ``KEY:value``; section names may end with a colon.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robocodraw.errors import RobocodrawError

SECTIONS = ("NODE_COORD_SECTION", "EDGE_WEIGHT_SECTION", "GTSP_SET_SECTION", "DISPLAY_DATA_SECTION")
#: Bytes per node pair: the dense matrix and its copies (parsing, the cluster sub-matrix).
BYTES_PER_PAIR = 32


@dataclass
class GTSPInstance:
    """A GTSP: symmetric integer-valued costs between nodes and a partition of the nodes into sets.

    Attributes
    ----------
    name : str
        ``NAME`` header (or the file name).
    cost : ndarray
        ``(N, N)`` float matrix.
    clusters : list of ndarray
        0-based node indices of each set, in file order.
    """

    name: str
    cost: np.ndarray
    clusters: list[np.ndarray]


def _numbers(tokens: list[str], what: str, source: str) -> np.ndarray:
    try:
        return np.array([float(t) for t in tokens])
    except ValueError:
        bad = next(t for t in tokens if not _is_float(t))
        raise RobocodrawError(f"{source}: {what} has a non-number '{bad[:20]}'") from None


def _is_float(t: str) -> bool:
    try:
        float(t)
        return True
    except ValueError:
        return False


def parse_gtsp(text: str, source: str = "gtsp file") -> GTSPInstance:
    """Parse the text of a ``.gtsp`` file.

    Raises
    ------
    RobocodrawError
        One line naming the first problem (missing header, wrong counts, bad sets).
    """
    header: dict[str, str] = {}
    sections: dict[str, list[str]] = {}
    current = None
    for raw in text.splitlines():
        line = raw.strip()
        if not line:
            continue
        word = line.split()[0].rstrip(":").upper()
        if word == "EOF":
            break
        if word in SECTIONS:
            current = word
            sections[current] = line.split()[1:] if len(line.split()) > 1 and line.split()[1] != ":" else []
            continue
        m = re.match(r"^([A-Za-z_]+)\s*:\s*(.*)$", line)
        if m and (current is None or not _is_float(line.split()[0])):
            header[m.group(1).upper()] = m.group(2).strip()
            current = None
            continue
        if current is None:
            raise RobocodrawError(f"{source}: unexpected line '{line[:40]}'")
        sections[current].extend(line.split())
    name = header.get("NAME", source)
    try:
        n = int(header["DIMENSION"])
    except KeyError:
        raise RobocodrawError(f"{source}: missing DIMENSION header") from None
    except ValueError:
        raise RobocodrawError(f"{source}: DIMENSION must be an integer") from None
    if n < 1:
        raise RobocodrawError(f"{source}: DIMENSION must be at least 1")
    from robocodraw.machine import available_memory

    have = available_memory()
    if BYTES_PER_PAIR * n * n > have:
        raise RobocodrawError(f"{source}: DIMENSION {n} needs about {BYTES_PER_PAIR * n * n / 2**30:.1f} GB "
                              f"(dense matrices), {have / 2**30:.1f} GB is available "
                              f"(at most {int(np.sqrt(have / BYTES_PER_PAIR))} nodes)")
    try:
        n_sets = int(header.get("GTSP_SETS", "0"))
    except ValueError:
        raise RobocodrawError(f"{source}: GTSP_SETS must be an integer") from None
    kind = header.get("EDGE_WEIGHT_TYPE", "").upper()
    if kind in ("EUC_2D", "CEIL_2D"):
        vals = _numbers(sections.get("NODE_COORD_SECTION", []), "NODE_COORD_SECTION", source)
        if vals.size != 3 * n:
            raise RobocodrawError(f"{source}: NODE_COORD_SECTION needs {n} lines 'id x y', found {vals.size / 3:g}")
        xy = vals.reshape(n, 3)
        order = np.argsort(xy[:, 0])
        if not np.array_equal(xy[order, 0], np.arange(1, n + 1)):
            raise RobocodrawError(f"{source}: node ids must be 1..{n}")
        xy = xy[order, 1:]
        d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
        cost = np.floor(d + 0.5) if kind == "EUC_2D" else np.ceil(d)
    elif kind == "EXPLICIT":
        cost = _explicit(_numbers(sections.get("EDGE_WEIGHT_SECTION", []), "EDGE_WEIGHT_SECTION", source), n,
                         header.get("EDGE_WEIGHT_FORMAT", "").upper(), source)
    else:
        raise RobocodrawError(f"{source}: EDGE_WEIGHT_TYPE '{kind or 'missing'}' not supported (EUC_2D, CEIL_2D, EXPLICIT)")
    if not np.isfinite(cost).all():
        raise RobocodrawError(f"{source}: edge weights must be finite")
    clusters = _sets(sections.get("GTSP_SET_SECTION"), n, n_sets, source)
    return GTSPInstance(name, cost, clusters)


def _explicit(vals: np.ndarray, n: int, fmt: str, source: str) -> np.ndarray:
    counts = {"FULL_MATRIX": n * n, "UPPER_ROW": n * (n - 1) // 2, "LOWER_ROW": n * (n - 1) // 2,
              "UPPER_DIAG_ROW": n * (n + 1) // 2, "LOWER_DIAG_ROW": n * (n + 1) // 2}
    if fmt not in counts:
        raise RobocodrawError(f"{source}: EDGE_WEIGHT_FORMAT '{fmt or 'missing'}' not supported ({', '.join(counts)})")
    if vals.size != counts[fmt]:
        raise RobocodrawError(f"{source}: {fmt} of dimension {n} needs {counts[fmt]} weights, found {vals.size}")
    if not np.isfinite(vals).all():
        raise RobocodrawError(f"{source}: edge weights must be finite")
    if (vals < 0).any():
        raise RobocodrawError(f"{source}: edge weights must not be negative, found {vals.min():g}")
    if fmt == "FULL_MATRIX":
        cost = vals.reshape(n, n)
        return np.minimum(cost, cost.T)
    cost = np.zeros((n, n))
    if fmt == "UPPER_ROW":
        idx = np.triu_indices(n, 1)
    elif fmt == "UPPER_DIAG_ROW":
        idx = np.triu_indices(n, 0)
    elif fmt == "LOWER_ROW":
        idx = np.tril_indices(n, -1)
    else:
        idx = np.tril_indices(n, 0)
    cost[idx] = vals
    cost = np.maximum(cost, cost.T)
    np.fill_diagonal(cost, 0.0)
    return cost


def _sets(tokens: list[str] | None, n: int, n_sets: int, source: str) -> list[np.ndarray]:
    if tokens is None:
        raise RobocodrawError(f"{source}: missing GTSP_SET_SECTION")
    try:
        vals = [int(t) for t in tokens]
    except ValueError:
        raise RobocodrawError(f"{source}: GTSP_SET_SECTION must hold integers") from None
    clusters: list[np.ndarray] = []
    k = 0
    while k < len(vals):
        members = []
        k += 1  # set id
        while k < len(vals) and vals[k] != -1:
            members.append(vals[k])
            k += 1
        if k >= len(vals):
            raise RobocodrawError(f"{source}: set {len(clusters) + 1} of GTSP_SET_SECTION does not end with -1")
        k += 1
        if not members:
            raise RobocodrawError(f"{source}: set {len(clusters) + 1} is empty")
        clusters.append(np.asarray(members, np.int64) - 1)
    if n_sets and len(clusters) != n_sets:
        raise RobocodrawError(f"{source}: GTSP_SETS says {n_sets} sets, GTSP_SET_SECTION has {len(clusters)}")
    allnodes = np.concatenate(clusters) if clusters else np.zeros(0, np.int64)
    if allnodes.size and (allnodes.min() < 0 or allnodes.max() >= n):
        raise RobocodrawError(f"{source}: a set names a node outside 1..{n}")
    if np.unique(allnodes).size != allnodes.size:
        raise RobocodrawError(f"{source}: a node belongs to two sets")
    if not clusters:
        raise RobocodrawError(f"{source}: GTSP_SET_SECTION has no sets")
    return clusters


def read_gtsp(path: str | os.PathLike) -> GTSPInstance:
    """Read a ``.gtsp`` file (see :func:`parse_gtsp`)."""
    path = Path(path)
    if not path.is_file():
        raise RobocodrawError(f"GTSP file not found: {path}")
    if path.stat().st_size > 200 * 2**20:
        raise RobocodrawError(f"{path} is larger than 200 MiB")
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError:
        raise RobocodrawError(f"{path} is not a text GTSP file") from None
    return parse_gtsp(text, source=str(path))
