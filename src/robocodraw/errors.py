"""The one exception type that the command line turns into a one-line message."""


class RobocodrawError(Exception):
    """A user-facing error: bad input, a refused plan, an unreachable robot.

    The message must be one actionable line; the command line prints it as
    ``error: <message>`` and exits with status 2, without a traceback.
    """


class NoFaceError(RobocodrawError):
    """The photo holds no face that can be used (none found, or too small)."""
