"""What the booth deletes from the run folders of drawn visits, so that its disk does not fill with them.

A visit's run folder holds about 1 MB while it is computed and drawn, most of it the photo (a PNG,
400 kB for the bundled 675² sample). Once a visit is drawn to the end, :func:`trim_drawn` deletes
what nothing reads any more (the strokes' preview when the simulator's drawing is there, the UR
program, the strokes' end times): about 550 kB are left. When the runs folder's disk has less
than ``BoothConfig.keep_free_bytes`` free, the booth calls :func:`prune` on its finished visits,
oldest first: it keeps only what the gallery shows and the record of the drawing
(:data:`GALLERY_FILES`, about 50 kB) and deletes the rest (the photo, the stage pictures, the
strokes and the face's landmarks). A visit waiting, drawing, paused or stopped is never given
here, so whatever a resume needs stays.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from robocodraw.booth.compute import ENDS_FILE
from robocodraw.errors import RobocodrawError
from robocodraw.files import LOCK_FILE, folder_lock
from robocodraw.pipeline.stages import SUMMARY
from robocodraw.robot.job import JOB_FILE

#: Files a finished visit keeps: its record (``summary.json``, which puts it in the gallery of a restarted booth,
#: and ``job.json``), the plan its SVG and G-code downloads are made from, and those downloads once made.
GALLERY_FILES = (SUMMARY, JOB_FILE, "plan.json", "drawing.png", "drawing.svg", "drawing.gcode", LOCK_FILE)
#: What nothing reads once a visit is drawn: the program is made again by every resume, the end times are
#: read only when a restarted booth takes back a visit not yet drawn.
DRAWN_UNREAD = ("program.urscript", ENDS_FILE, "report.png", "drawing.gif")


def disk_free(folder: Path) -> int:
    """Bytes free for us on the disk that holds ``folder``."""
    return shutil.disk_usage(folder).free


def _size(path: Path) -> int:
    if path.is_dir():
        return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())
    return path.stat().st_size


def _delete(run: Path, names: list[str]) -> int:
    """Delete these entries of ``run`` (files or folders); the bytes they held."""
    freed = 0
    for name in names:
        path = run / name
        try:
            size = _size(path)
            shutil.rmtree(path) if path.is_dir() else path.unlink()
        except OSError:  # gone already, or not ours to delete: the rest goes on
            continue
        freed += size
    return freed


def trim_drawn(run: Path) -> int:
    """Delete what nothing reads from a visit drawn to the end (:data:`DRAWN_UNREAD`, and ``preview.png``
    when the simulator's ``drawing.png`` is the gallery's picture); the bytes deleted."""
    names = [n for n in DRAWN_UNREAD if (run / n).exists()]
    if (run / "drawing.png").exists() and (run / "preview.png").exists():
        names.append("preview.png")
    return _delete(run, names)


def prune(run: Path) -> int:
    """Delete everything but :data:`GALLERY_FILES` (and ``preview.png`` where it is the gallery's picture) from a
    finished visit's run folder, under the folder's lock; the bytes deleted (0 when another process holds it)."""
    if not run.is_dir():
        return 0
    kept = set(GALLERY_FILES) | (set() if (run / "drawing.png").exists() else {"preview.png"})
    try:
        with folder_lock(run, "run folder"):
            return _delete(run, sorted(n for n in os.listdir(run) if n not in kept))
    except (RobocodrawError, OSError):  # in use (someone runs `robocodraw resume` on it), or gone
        return 0
