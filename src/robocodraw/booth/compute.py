"""The booth's compute worker: every stage up to the robot program, in a process of its own.

The pipeline is mostly Python and holds the interpreter lock while it runs; in the web server's
process it would stall the event loop and every page's answer. :class:`Computer` runs it in a
worker process (a :class:`concurrent.futures.ProcessPoolExecutor`, started with ``spawn``): the
worker writes the run folder (atomically, under the folder's lock, as ``robocodraw draw`` does)
and sends each finished stage back over a queue, so the visitor still sees the stages appear.
On Linux the worker dies with the process that started it (``PR_SET_PDEATHSIG``), so a server
killed with ``kill -9`` leaves no worker writing into a run folder that its successor computes again.
"""

from __future__ import annotations

import ctypes
import logging
import multiprocessing
import os
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import BrokenExecutor, CancelledError, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from robocodraw.errors import NoFaceError, RobocodrawError
from robocodraw.files import read_json, write_json

if TYPE_CHECKING:  # booth.py imports this module to start the worker; here BoothConfig names a type only
    from robocodraw.booth.booth import BoothConfig

log = logging.getLogger("robocodraw.booth")

#: The stages a visitor sees, in order (the default drawing makes no avatar).
SHOWN_STAGES = ("align", "contours", "strokes", "plan")

NO_FACE = "We could not find a face in this photo. Look straight at the camera, come a little closer, and try again."
INTERNAL = "Something went wrong with this photo; please try again."
PR_SET_PDEATHSIG = 1  # prctl(2): the signal this process gets when the thread that started it ends
ENDS_FILE = "booth-stroke-ends.json"  # in the run folder: the estimated end time of each stroke, s
STAGE_POLL_S = 0.5  # how often the stage reader looks whether the booth is closing

_stages: multiprocessing.Queue | None = None  # the worker's end of the stage queue


@dataclass(frozen=True)
class Outcome:
    """What a computation gave: the strokes' estimated end times, or the sentence a visitor reads; ``interrupted``:
    none (the booth is closing), the visit is computed again at the next start."""

    ends_s: tuple[float, ...] = ()
    failure: str = ""
    interrupted: bool = False


def stroke_ends_s(run: Path, config: BoothConfig, robot: str | None = None) -> list[float]:
    """Estimated wall-clock seconds from the start of the drawing to the end of each stroke of ``run/plan.json``."""
    from robocodraw.robot import build_program, load_board
    from robocodraw.robot.plan import load_plan_strokes
    from robocodraw.robot.program import stroke_end_seconds

    board = load_board(config.board, config.limits)
    plan = load_plan_strokes(run / "plan.json")
    ends = stroke_end_seconds(build_program(plan, board, limits=config.limits), board.motion)
    scale, last, out = config.seconds_per_model_second(robot or config.robots[0]), 0.0, []
    for k in range(len(plan.strokes)):
        last = ends.get(k, last)
        out.append(round(last * scale, 3))
    return out


def kept_stroke_ends_s(run: Path, config: BoothConfig) -> list[float]:
    """The stroke end times the compute worker kept in ``run`` (:data:`ENDS_FILE`) at this booth's pace; empty if
    missing, made at another pace (``--speed``) or not such a list."""
    try:
        record = read_json(run / ENDS_FILE, "stroke end times")
        ends = record["ends_s"] if record["pace"] == config.seconds_per_model_second(config.robots[0]) else None
    except (RobocodrawError, KeyError, TypeError):
        return []
    ok = isinstance(ends, list) and all(isinstance(e, (int, float)) and not isinstance(e, bool) for e in ends)
    return [float(e) for e in ends] if ok and ends == sorted(ends) else []


def compute(visit_id: str, photo: np.ndarray, run: Path, config: BoothConfig) -> Outcome:
    """Every stage of ``run`` up to the robot program (in the worker); stages are sent as they finish."""
    from robocodraw.pipeline.draw import draw_photo

    def stage_done(stage: str) -> None:
        if stage in SHOWN_STAGES and _stages is not None:
            _stages.put((visit_id, stage))

    try:
        draw_photo(photo, run, config=config.draw_config(), stop_before_robot=True, on_stage=stage_done)
        ends = stroke_ends_s(run, config)
        record = {"pace": config.seconds_per_model_second(config.robots[0]), "ends_s": ends}
        write_json(run / ENDS_FILE, record)  # a restarted booth reads them instead of building the program again
        return Outcome(tuple(ends))
    except NoFaceError:
        return Outcome(failure=NO_FACE)
    except RobocodrawError as exc:
        return Outcome(failure=f"This photo cannot be drawn: {exc}")
    except Exception:  # noqa: BLE001 - one visitor's failure must not stop the booth
        log.exception("visit %s failed", visit_id)
        return Outcome(failure=INTERNAL)


def _die_with_parent(parent: int) -> None:
    """Ask Linux to kill this worker when the booth's thread that started it ends (however it ends); end
    now if the booth ended before this worker could ask (it was killed while the worker started)."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(ctypes.c_int(PR_SET_PDEATHSIG), ctypes.c_ulong(signal.SIGKILL))
        except (OSError, AttributeError):  # a libc without prctl: the worker then ends with its queue
            pass
    if os.getppid() != parent:
        os._exit(1)


def _init_worker(parent: int, stages: multiprocessing.Queue, warm_up: bool, config: BoothConfig) -> None:
    global _stages
    _die_with_parent(parent)
    _stages = stages
    if warm_up:
        warm(config)


def warm(config: BoothConfig) -> None:
    """Load the models and compile the planner on the sample photo (the first visitor then waits less)."""
    from importlib.resources import as_file, files

    from robocodraw.images import load_rgb
    from robocodraw.pipeline.draw import DrawConfig, draw_photo

    start = time.perf_counter()
    try:
        with as_file(files("robocodraw").joinpath("data/examples/photo.jpg")) as sample:
            draw_photo(load_rgb(sample), config=DrawConfig(board=config.board, limits=config.limits))
        log.info("warmed up in %.1f s", time.perf_counter() - start)
    except Exception:  # noqa: BLE001 - the first visitor then pays for it; the booth still works
        log.exception("warm-up failed")


class Computer:
    """A pool of ``workers`` compute processes and the thread that reads their stages.

    Parameters
    ----------
    config : BoothConfig
    on_stage : callable
        ``on_stage(visit_id, stage)`` in the booth's process, as each shown stage is finished.
    """

    def __init__(self, config: BoothConfig, on_stage: Callable[[str, str], None]) -> None:
        self.config, self.on_stage = config, on_stage
        self._context = multiprocessing.get_context("spawn")
        self._stages = self._context.Queue()
        self._pool: ProcessPoolExecutor | None = None
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._reader = threading.Thread(target=self._read_stages, name="booth-stages", daemon=True)
        self._reader.start()

    def _executor(self) -> ProcessPoolExecutor:
        with self._lock:
            if self._pool is None:
                self._pool = ProcessPoolExecutor(self.config.compute_workers, self._context, _init_worker,
                                                 (os.getpid(), self._stages, self.config.warm_up, self.config))
            return self._pool

    def start(self) -> None:
        """Start the workers now (from the calling thread, which must live as long as the booth), warmed up if asked."""
        pool = self._executor()
        for future in [pool.submit(time.sleep, 0) for _ in range(self.config.compute_workers)]:
            future.result()

    def compute(self, visit_id: str, photo: np.ndarray, run: Path) -> Outcome:
        """Compute one visit in a worker (blocks); a worker that died is replaced and the visit computed once more."""
        for attempt in range(2):
            try:
                return self._executor().submit(compute, visit_id, photo, run, self.config).result()
            except BrokenExecutor:
                log.error("a compute worker died (visit %s, attempt %d)", visit_id, attempt + 1)
                with self._lock:
                    self._pool = None
            except (RuntimeError, CancelledError):  # the pool was shut down: the booth is closing
                return Outcome(interrupted=True)
        return Outcome(failure=INTERNAL)

    def _read_stages(self) -> None:
        while not self._closed.is_set():
            try:
                visit_id, stage = self._stages.get(timeout=STAGE_POLL_S)
            except queue.Empty:
                continue
            except (EOFError, OSError, ValueError):  # the queue was closed
                return
            self.on_stage(visit_id, stage)

    def close(self) -> None:
        """Let the running computation end, stop the workers and the stage reader."""
        with self._lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        self._closed.set()
        self._reader.join(2 * STAGE_POLL_S)
