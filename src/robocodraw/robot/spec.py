"""What ``--robot`` names and what every backend shares: the kinds, the spelling, the check made
before any stage runs, the fault a run raises and the stroke callback.

A module of its own so that the backends (:mod:`robocodraw.robot.backends`, :mod:`robocodraw.robot.grbl`)
share these without importing one another, and so that a command checks its robot before the
pipeline's first stage.
"""

from __future__ import annotations

import importlib.util
import ipaddress
import re
from collections.abc import Callable
from enum import Enum

from robocodraw.errors import RobocodrawError

#: ``stroke_done(k)``: stroke ``k`` of the program is finished.
StrokeDone = Callable[[int], None]
#: The fault's reason when the operator (or a halt event) stops a run.
HALTED = "stopped by the operator"


class RobotFault(Exception):
    """The arm stopped during a run: lost connection, protective or emergency stop."""


class RobotKind(str, Enum):
    """The ``--robot`` backends: ``sim``, ``urscript:FILE``, ``ur:IP``, ``grbl:PORT``."""

    SIM = "sim"
    URSCRIPT = "urscript"
    UR = "ur"
    GRBL = "grbl"

    @property
    def is_plotter(self) -> bool:
        """Whether the backend draws a plotter job (page, G-code) rather than a UR board job."""
        return self is RobotKind.GRBL

    @property
    def moves(self) -> bool:
        """Whether a real machine moves (the operator confirms first)."""
        return self in (RobotKind.UR, RobotKind.GRBL)


def robot_kind(spec: str) -> tuple[RobotKind, str]:
    """``--robot`` as ``(kind, argument)``: ``sim``, ``urscript:FILE``, ``ur:IP`` or ``grbl:PORT``.

    Raises
    ------
    RobocodrawError
        For any other spelling.
    """
    kind, _, arg = spec.partition(":")
    if kind in RobotKind._value2member_map_ and (bool(arg) != (kind == RobotKind.SIM.value)):
        return RobotKind(kind), arg
    raise RobocodrawError(f"unknown robot '{spec}': use sim, urscript:FILE, ur:IP or grbl:PORT (e.g. grbl:/dev/ttyUSB0)")


#: A host name: dot-separated labels of letters, digits and hyphens (RFC 1123), not all digits.
HOST_NAME = re.compile(r"^(?=.*[A-Za-z])[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?(?:\.[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*$")
#: The Python module each backend needs, and how to install it.
BACKEND_MODULES = {RobotKind.UR: ("rtde_control", "pip install 'robocodraw[ur]'"), RobotKind.GRBL: ("serial", "pip install pyserial")}


def check_robot(spec: str) -> tuple[RobotKind, str]:
    """Check a ``--robot`` before anything runs: its spelling, its address or file, its extra.

    Parameters
    ----------
    spec : str
        ``sim``, ``urscript:FILE``, ``ur:IP`` (an IPv4/IPv6 address or a host name) or ``grbl:PORT``.

    Returns
    -------
    (RobotKind, str)
        As :func:`robot_kind`.

    Raises
    ------
    RobocodrawError
        One line: an unknown spelling, an address that is neither an IP address nor a host name
        (``999.1.1.1``), or a backend whose Python package is not installed (``ur-rtde`` for a UR
        robot). A URScript file's folder is not checked: a run may make it (its run folder).
    """
    kind, arg = robot_kind(spec)
    if kind is RobotKind.UR:
        try:
            ipaddress.ip_address(arg)
        except ValueError:
            if not HOST_NAME.match(arg):  # a name has a letter: 999.1.1.1 is a bad address, not a name
                raise RobocodrawError(f"'{arg}' is not a UR robot's address: give its IP address (e.g. ur:192.168.1.10) "
                                      "or host name") from None
    module, hint = BACKEND_MODULES.get(kind, (None, None))
    if module is not None and importlib.util.find_spec(module) is None:
        raise RobocodrawError(f"the {kind.value} backend needs the {module} module ({hint}); nothing was run")
    return kind, arg
