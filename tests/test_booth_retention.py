"""A disk that fills with run folders: the booth frees space from its finished visits, oldest first, keeping what
the gallery shows, never touching a visit that waits or is stopped; a disk filled by something else still refuses
new visitors with the sentence, and they are taken again once space returns (a 6 MB tmpfs, when run as root)."""

from __future__ import annotations

import logging
import shutil
from dataclasses import replace
from pathlib import Path

import pytest

from robocodraw.booth import Booth, BoothConfig, OperatorAction, VisitState
from robocodraw.booth.app import Download, _file
from robocodraw.booth.booth import DISK_FULL, BoothRefusal
from robocodraw.booth.retention import GALLERY_FILES, prune, trim_drawn
from robocodraw.files import read_json
from robocodraw.images import load_rgb
from robocodraw.pipeline.draw import draw_photo
from tests.test_booth_robots import SAMPLE, _wait
from tests.test_booth_robots import small_disk as small_tmpfs

MB = 2**20


@pytest.fixture
def small_disk(tmp_path):
    """A 6 MB folder of its own disk: about five visits drawn, without retention."""
    with small_tmpfs(tmp_path, "6m") as mount:
        yield mount


def _files(run: Path) -> dict[str, int]:
    return {p.name: p.stat().st_size for p in run.iterdir()}


def test_trim_and_prune_keep_what_the_gallery_shows(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    for name in ("photo.png", "face.png", "preview.png", "program.urscript", "booth-stroke-ends.json", *GALLERY_FILES[:-1]):
        (run / name).write_bytes(b"x" * 100)
    (run / "greedy").mkdir()
    (run / "greedy" / "plan.json").write_bytes(b"{}")
    assert trim_drawn(run) == 300  # the preview (drawing.png is the picture), the program, the end times
    assert "photo.png" in _files(run) and "preview.png" not in _files(run)
    assert prune(run) == 202
    assert set(_files(run)) == set(GALLERY_FILES)  # the lock file too: prune holds it
    (run / "drawing.png").unlink()
    (run / "preview.png").write_bytes(b"x")  # a robot that makes no drawing.png: the preview is the gallery's picture
    assert trim_drawn(run) == 0 and prune(run) == 0 and (run / "preview.png").exists()


def test_a_disk_that_fills_with_run_folders_is_freed_from_finished_visits(small_disk, caplog):
    caplog.set_level(logging.WARNING, "robocodraw.booth")
    config = BoothConfig(runs=small_disk, speed=2, hold=True, warm_up=False, min_free_bytes=MB, keep_free_bytes=2 * MB)
    booth = Booth(config)
    booth.start()
    photo = load_rgb(SAMPLE)
    try:
        stopped = booth.add_photo(photo)  # stopped mid-drawing: never touched
        _wait(lambda: stopped.state is VisitState.WAITING, what="the first drawing computed")
        booth.act(OperatorAction.START)
        _wait(lambda: stopped.strokes_done > 0, what="the first strokes")
        booth.act(OperatorAction.STOP)
        _wait(lambda: stopped.state is VisitState.STOPPED, what="the stop")
        proposal = booth.add_photo(photo, approved=False)  # the visitor still looks at it: never touched
        _wait(lambda: proposal.state is VisitState.COMPUTED, what="the proposal computed")
        kept = {v.id: _files(v.dir) for v in (stopped, proposal)}
        booth.config = replace(config, speed=0, hold=False)
        booth.act(OperatorAction.START)  # the stopped drawing stays as it is; the next ones are drawn as they come
        drawn = []
        for _ in range(10):  # 10 visits of 550 kB each on a 6 MB disk
            drawn.append(booth.add_photo(photo))
            _wait(lambda: drawn[-1].state is VisitState.DONE, what="a drawing")
            _wait(lambda: shutil.disk_usage(small_disk).free >= config.keep_free_bytes, what="the space freed")
        assert {v.id: _files(v.dir) for v in (stopped, proposal)} == kept
        assert stopped.state is VisitState.STOPPED and proposal.state is VisitState.COMPUTED
        oldest = drawn[0]
        assert set(_files(oldest.dir)) <= set(GALLERY_FILES) and "photo.png" not in _files(oldest.dir)
        assert "photo.png" in _files(drawn[-1].dir)  # the newest one kept everything: it was not needed
        gallery = [v["number"] for v in booth.snapshot(operator=True)["gallery"]]
        assert gallery == [v.number for v in reversed(drawn)]
        for visit in drawn:  # each still has its picture and its plotter downloads
            assert _file(visit, Download.PNG).name == "drawing.png" and _file(visit, Download.PNG).exists()
            assert _file(visit, Download.GCODE).exists() and read_json(visit.dir / "job.json")["status"] == "done"
        sentences = [r.getMessage() for r in caplog.records if "the gallery shows" in r.getMessage()]
        assert sentences and all(s.count(". ") == 0 and "\n" not in s for s in sentences)

        booth.config = replace(booth.config, keep_free_bytes=64 * MB)  # more than the disk: every finished visit pruned
        _wait(lambda: all(set(_files(v.dir)) <= set(GALLERY_FILES) for v in drawn), what="every finished visit pruned")
        filler = small_disk / "filler.bin"  # something else fills the disk: the finished visits have no more to give
        filler.write_bytes(b"\0" * (shutil.disk_usage(small_disk).free - MB // 2))
        with pytest.raises(BoothRefusal, match="disk is full") as refused:
            booth.add_photo(photo)
        assert refused.value.status == 507 and str(refused.value) == DISK_FULL
        _wait(lambda: any("nothing left" in r.getMessage() for r in caplog.records), what="the operator told")
        with pytest.raises(BoothRefusal, match="disk is full"):
            booth.add_photo(photo)  # still full while it lasts
        filler.unlink()  # space returns
        again = booth.add_photo(photo)
        _wait(lambda: again.state is VisitState.DONE, what="a drawing after the full disk")
    finally:
        booth.close()
    resumed = draw_photo(load_rgb(stopped.dir / "photo.png"), stopped.dir, config=replace(config, speed=0).draw_config(), resume=True)
    assert resumed.summary["finished"][-1] == "report" and read_json(stopped.dir / "job.json")["status"] == "done"
    restarted = Booth(config)  # the pruned visits are still in the gallery of a restarted booth
    assert len(restarted.snapshot(operator=True)["gallery"]) == len(drawn) + 2
