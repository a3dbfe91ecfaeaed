"""Loading the compiled parts of robocodraw (C files built at install, see setup.py) with ctypes."""

from __future__ import annotations

import ctypes
import importlib.util

from robocodraw.errors import RobocodrawError


def load_library(module: str, what: str) -> ctypes.CDLL:
    """The shared library of a compiled module (e.g. ``robocodraw.strokes._thin``).

    Raises
    ------
    RobocodrawError
        It is missing (``what`` names it in the message: "the planning engine's compiled part").
    """
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        raise RobocodrawError(f"{what} is missing: reinstall robocodraw (pip install -e . builds it; it needs a C compiler)")
    return ctypes.CDLL(spec.origin)
