"""The booth: a web page where a visitor has their photo taken and watches the robot draw it.

:class:`~robocodraw.booth.booth.Booth` holds the queue and its two workers (compute, robot);
:func:`robocodraw.booth.app.create_app` serves it as an ASGI app (``robocodraw serve``).
"""

from robocodraw.booth.booth import Booth, BoothConfig, OperatorAction, RobotState, Visit, VisitState

__all__ = ["Booth", "BoothConfig", "OperatorAction", "RobotState", "Visit", "VisitState"]
