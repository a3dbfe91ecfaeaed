"""A version number that worker threads bump and the web server's event streams wait on."""

from __future__ import annotations

import asyncio
import contextlib
import threading


class Changes:
    """Counts changes of the booth's state; async code waits for the next one.

    Worker threads call :meth:`bump`; an event stream calls :meth:`wait` on its own event
    loop (any number of loops and waiters).
    """

    def __init__(self) -> None:
        self._version = 0
        self._lock = threading.Lock()
        self._waiters: set[tuple[asyncio.AbstractEventLoop, asyncio.Event]] = set()

    @property
    def version(self) -> int:
        """The number of changes so far."""
        return self._version

    def bump(self) -> None:
        """Record a change and wake every waiter (any thread)."""
        with self._lock:
            self._version += 1
            waiters = list(self._waiters)
        for loop, event in waiters:
            with contextlib.suppress(RuntimeError):  # a loop that has closed
                loop.call_soon_threadsafe(event.set)

    async def wait(self, seen: int, timeout: float) -> int:
        """Wait until the version differs from ``seen``, or ``timeout`` seconds; return the version."""
        key = (asyncio.get_running_loop(), asyncio.Event())
        with self._lock:
            if self._version != seen:
                return self._version
            self._waiters.add(key)
        try:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(key[1].wait(), timeout)
        finally:
            with self._lock:
                self._waiters.discard(key)
        return self._version
