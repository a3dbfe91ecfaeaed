"""Small file helpers shared by every stage."""

from __future__ import annotations

import fcntl
import json
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from robocodraw.errors import RobocodrawError


def write_atomic(path: str | os.PathLike, data: bytes | str, durable: bool = True) -> Path:
    """Write ``data`` to ``path`` so that a crash at any moment leaves either the old or the new file.

    Parameters
    ----------
    path : path-like
        Destination file; its folder is created if needed.
    data : bytes or str
        Content; ``str`` is written as UTF-8.
    durable : bool
        Flush the file to the disk before it replaces the old one (``fsync``, about 10 ms here), so
        that even a power cut leaves one or the other. Without it a crashed process still does.

    Returns
    -------
    Path
        The destination path.

    Raises
    ------
    RobocodrawError
        If the file cannot be written (no permission, a file in the way, disk full).
    """
    path = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise RobocodrawError(f"cannot write {path}: {os_reason(exc)}") from None
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(raw)
            handle.flush()
            if durable:
                os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600 files; give the usual permissions
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise RobocodrawError(f"cannot write {path}: {os_reason(exc)}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def os_reason(exc: OSError) -> str:
    """The short reason of an ``OSError`` ("No space left on device", "Permission denied", ...)."""
    return exc.strerror or str(exc) or type(exc).__name__


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: JSON files larger than this are refused before reading (a 4000-stroke plan is a few MB).
MAX_JSON_BYTES = 256 * 2**20


def write_json(path: str | os.PathLike, obj: Any, durable: bool = True) -> Path:
    """Write ``obj`` as indented JSON, atomically (see :func:`write_atomic`); a NaN or infinite number is refused, never written."""
    try:
        text = json.dumps(obj, indent=1, allow_nan=False)
    except ValueError:
        raise RobocodrawError(f"refusing to write {path}: it would hold a NaN or infinite number") from None
    return write_atomic(path, text + "\n", durable)


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def read_json(path: str | os.PathLike, what: str = "JSON file") -> Any:
    """Read a JSON file, turning every failure into a one-line :class:`RobocodrawError`.

    ``NaN``, ``Infinity`` and ``-Infinity`` (which Python's ``json`` accepts) are refused, as
    are files over :data:`MAX_JSON_BYTES` and nesting too deep to parse.
    """
    path = Path(path)
    if not path.exists():
        raise RobocodrawError(f"{what} not found: {path}")
    if path.is_dir():
        raise RobocodrawError(f"{path} is a directory, expected a {what}")
    try:
        if path.stat().st_size > MAX_JSON_BYTES:
            raise RobocodrawError(f"{path} is larger than {MAX_JSON_BYTES // 2**20} MiB, too large for a {what}")
        return json.loads(path.read_text(encoding="utf-8"), parse_constant=_refuse_constant)
    except UnicodeDecodeError:
        raise RobocodrawError(f"{path} is not a text {what}") from None
    except json.JSONDecodeError as exc:
        raise RobocodrawError(f"{path} is not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") from None
    except ValueError as exc:
        raise RobocodrawError(f"{path}: {exc}") from None
    except RecursionError:
        raise RobocodrawError(f"{path} is nested too deeply to be a {what}") from None
    except OSError as exc:
        raise RobocodrawError(f"cannot read {path}: {os_reason(exc)}") from None


LOCK_FILE = ".robocodraw.lock"
_HELD_LOCKS: dict[Path, int] = {}  # folder -> nesting depth, for locks this process holds


@contextmanager
def folder_lock(folder: str | os.PathLike, what: str = "folder") -> Iterator[Path]:
    """Hold an exclusive lock on ``folder`` (created if needed) while a process writes into it.

    The lock is ``fcntl.flock`` on ``folder/.robocodraw.lock``; the kernel releases it when the
    process ends, however it ends. Nested use in one process is allowed.

    Raises
    ------
    RobocodrawError
        If another process holds the lock, or the folder cannot be created.
    """
    folder = Path(folder)
    key = folder.resolve()
    if key in _HELD_LOCKS:
        _HELD_LOCKS[key] += 1
        try:
            yield folder
        finally:
            _HELD_LOCKS[key] -= 1
        return
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handle = open(folder / LOCK_FILE, "a+")
    except OSError as exc:
        raise RobocodrawError(f"cannot write into {folder}: {os_reason(exc)}") from None
    try:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RobocodrawError(f"{folder} is in use by another robocodraw process: wait for it to finish or choose another {what}") from None
        _HELD_LOCKS[key] = 1
        try:
            yield folder
        finally:
            del _HELD_LOCKS[key]
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)
    finally:
        handle.close()
