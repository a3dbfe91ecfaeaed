"""The booth without a browser: upload checks, tokens, the queue, pause/resume/stop on run folders, the command."""

from __future__ import annotations

import http.client
import io
import shutil
import socket
import ssl
import struct
import subprocess
import sys
import time
import urllib.error
import urllib.request
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from robocodraw.booth import Booth, BoothConfig, OperatorAction, RobotState, VisitState
from robocodraw.booth.booth import NO_FACE, BoothRefusal
from robocodraw.files import read_json
from robocodraw.images import load_rgb
from tests.conftest import run_cli

fastapi = pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

from robocodraw.booth.app import create_app  # noqa: E402

SAMPLE = Path(__file__).resolve().parent.parent / "src" / "robocodraw" / "data" / "examples" / "photo.jpg"
TOKEN = "test-operator-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


def _png_header_only(width: int, height: int) -> bytes:
    """A PNG whose header claims ``width x height`` and whose pixel data is missing."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64))


def _png(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    Image.fromarray(array).save(buffer, "PNG")
    return buffer.getvalue()


def _wait(predicate, timeout: float = 120.0, what: str = "condition"):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    runs = tmp_path_factory.mktemp("booth") / "runs"
    booth = Booth(BoothConfig(runs=runs, speed=0, warm_up=False, max_upload_bytes=1_000_000, max_pixels=4_000_000))
    with TestClient(create_app(booth, TOKEN, allowed_hosts=["testserver", "127.0.0.1"])) as test_client:
        test_client.booth = booth
        yield test_client


def _state(client, visit_id: str) -> dict:
    return client.get("/api/state", params={"visit": visit_id}).json()["visit"]


def test_the_page_and_its_files_are_served_with_a_content_security_policy(client):
    page = client.get("/")
    assert page.status_code == 200 and 'id="btn-take"' in page.text
    assert "default-src 'self'" in page.headers["content-security-policy"]
    for name in ("booth.js", "booth.css"):
        assert client.get(f"/static/{name}").status_code == 200


@pytest.mark.parametrize(
    ("body", "kind", "status", "words"),
    [
        (b"hello", "text/plain", 415, "JPEG, PNG or WebP"),
        (b"", "image/png", 400, "empty"),
        (b"\xff\xd8 not really a jpeg" * 10, "image/jpeg", 400, "not an image"),
        (_png_header_only(30000, 30000), "image/png", 400, "30000x30000"),  # refused from the header: no pixel data exists
        (_png_header_only(2500, 2000), "image/png", 400, "4 megapixels"),
        (b"\0" * 1_000_001, "image/jpeg", 413, "larger than 1 MB"),
    ],
)
def test_uploads_are_checked_before_decoding(client, body, kind, status, words):
    response = client.post("/api/visits", content=body, headers={"Content-Type": kind})
    assert response.status_code == status
    assert words in response.json()["error"]


def test_operator_actions_need_the_token(client):
    assert client.post("/api/operator/pause").status_code == 401
    assert client.post("/api/operator/pause").json() == {"error": "operator token required"}
    wrong = client.post("/api/operator/pause", headers={"Authorization": "Bearer nope"})
    assert wrong.status_code == 403 and wrong.json()["error"] == "wrong operator token"
    assert client.get("/api/operator/state").status_code == 401
    refused = client.post("/api/operator/pause", headers=AUTH)
    assert refused.status_code == 409 and "not drawing" in refused.json()["error"]


def test_requests_reach_no_path(client):
    assert client.get("/api/visits/nope/files/png").status_code == 404
    assert client.get("/api/visits/..%2F..%2Fetc/files/png").status_code == 404
    assert client.get("/api/visits/x/files/..%2Fsummary.json").status_code == 404
    assert client.get("/api/visits/x/plan").json() == {"error": "no such visit"}
    assert client.get("/api/state", headers={"Host": "evil.example"}).status_code == 400  # DNS rebinding


def test_a_photo_is_drawn_to_an_ordinary_run_folder_with_downloads(client):
    response = client.post("/api/visits", content=SAMPLE.read_bytes(), headers={"Content-Type": "image/jpeg"})
    assert response.status_code == 201
    visit_id = response.json()["id"]
    visit = _wait(lambda: (v := _state(client, visit_id))["state"] in ("done", "failed") and v, what="the drawing")
    assert visit["state"] == "done" and visit["stages"] == ["align", "contours", "strokes", "plan"]
    assert visit["strokes_done"] == visit["strokes_total"] > 10
    run = client.booth.visit(visit_id).dir
    summary = read_json(run / "summary.json")
    assert {"align", "plan", "program", "robot"} <= set(summary["finished"])
    assert not (run / "report.png").exists() and not (run / "preview.png").exists()  # not shown: not made, or deleted once drawn
    assert read_json(run / "job.json")["status"] == "done"
    plan = client.get(f"/api/visits/{visit_id}/plan").json()
    assert len(plan["strokes"]) == len(plan["ends_s"]) == visit["strokes_total"]
    png = client.get(f"/api/visits/{visit_id}/files/png")
    assert png.content.startswith(b"\x89PNG") and "attachment" in png.headers["content-disposition"]
    assert b"<svg" in client.get(f"/api/visits/{visit_id}/files/svg").content
    assert b"G1" in client.get(f"/api/visits/{visit_id}/files/gcode").content
    gallery = client.get("/api/operator/state", headers=AUTH).json()["gallery"]
    assert [v["id"] for v in gallery] == [visit_id]

    again = Booth(BoothConfig(runs=client.booth.config.runs, warm_up=False))  # a restarted server keeps its gallery
    assert [v["id"] for v in again.snapshot(operator=True)["gallery"]] == [visit_id]


def test_a_photo_without_a_face_gives_one_clear_message(client):
    blank = _png(np.full((300, 300, 3), 200, np.uint8))
    visit_id = client.post("/api/visits", content=blank, headers={"Content-Type": "image/png"}).json()["id"]
    visit = _wait(lambda: (v := _state(client, visit_id))["state"] == "failed" and v, what="the refusal")
    assert visit["message"] == NO_FACE


def test_the_queue_is_bounded(tmp_path):
    booth = Booth(BoothConfig(runs=tmp_path, max_waiting=1, warm_up=False))  # workers not started: the photos wait
    photo = np.zeros((8, 8, 3), np.uint8)
    first = booth.add_photo(photo)
    with pytest.raises(BoothRefusal, match="the queue is full") as refused:
        booth.add_photo(photo)
    assert refused.value.status == 503 and first.number == 1
    assert [v["number"] for v in booth.snapshot()["queue"]] == [1]


def test_pause_resume_stop_leave_a_resumable_run_folder(tmp_path):
    from robocodraw.pipeline.draw import DrawConfig, draw_photo

    booth = Booth(BoothConfig(runs=tmp_path, speed=6, warm_up=False))
    booth.start()
    try:
        photo = load_rgb(SAMPLE)
        visit = booth.add_photo(photo)
        _wait(lambda: visit.state is VisitState.DRAWING and visit.strokes_done > 0, what="drawing")
        booth.act(OperatorAction.PAUSE)
        _wait(lambda: visit.state is VisitState.PAUSED, what="the pause")
        job = read_json(visit.dir / "job.json")
        assert job["status"] == "interrupted" and "paused by the operator" in job["reason"]
        assert booth.robot_state() is RobotState.PAUSED and 0 < job["strokes_done"] < job["strokes_total"]
        paused_at = job["strokes_done"]
        time.sleep(0.3)
        assert read_json(visit.dir / "job.json")["strokes_done"] == paused_at  # nothing moves while paused

        booth.act(OperatorAction.RESUME)
        _wait(lambda: visit.state is VisitState.DRAWING and visit.strokes_done > paused_at, what="the resumed drawing")
        booth.act(OperatorAction.STOP)
        _wait(lambda: visit.state is VisitState.STOPPED, what="the stop")
        job = read_json(visit.dir / "job.json")
        assert job["status"] == "interrupted" and "stopped by the operator" in job["reason"]
        assert job["runs"][-1]["first_stroke"] == paused_at  # the resumed run started where the pause left off
        with pytest.raises(BoothRefusal, match="nothing to stop"):
            booth.act(OperatorAction.STOP)
    finally:
        booth.close()
    # what `robocodraw draw --resume` does: the booth's run folder is an ordinary one
    result = draw_photo(photo, visit.dir, config=DrawConfig(speed=0), resume=True)
    assert "robot" in result.summary["finished"]
    assert read_json(visit.dir / "job.json")["status"] == "done"


def test_serve_refuses_other_hosts_without_a_token_and_bad_options(tmp_path):
    done = run_cli("serve", "--host", "0.0.0.0", "--runs", tmp_path)
    assert done.returncode == 2 and done.stderr.strip().splitlines() == [
        "error: listening on 0.0.0.0 lets other machines in: give an operator --token (12 characters or more)"]
    done = run_cli("serve", "--token", "short", "--runs", tmp_path)
    assert done.returncode == 2 and "12 characters" in done.stderr
    done = run_cli("serve", "--robot", "lego", "--runs", tmp_path)
    assert done.returncode == 2 and "unknown robot 'lego'" in done.stderr and "Traceback" not in done.stderr


def _self_signed(folder: Path) -> tuple[Path, Path]:
    cert, key = folder / "cert.pem", folder / "key.pem"
    done = subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1", "-subj", "/CN=localhost",
                           "-keyout", str(key), "-out", str(cert)], capture_output=True)
    assert done.returncode == 0, done.stderr
    return cert, key


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs the openssl command to make a certificate")
def test_serve_over_https_with_a_certificate_and_refuses_a_bad_pair(tmp_path):
    cert, key = _self_signed(tmp_path)
    done = run_cli("serve", "--tls-cert", cert, "--runs", tmp_path / "runs")
    assert done.returncode == 2 and done.stderr.strip() == "error: HTTPS needs both --tls-cert and --tls-key"
    done = run_cli("serve", "--tls-cert", cert, "--tls-key", cert, "--runs", tmp_path / "runs")
    assert done.returncode == 2 and "not a matching PEM certificate and key" in done.stderr and "Traceback" not in done.stderr

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    server = subprocess.Popen([sys.executable, "-m", "robocodraw", "serve", "--port", str(port), "--tls-cert", str(cert),
                               "--tls-key", str(key), "--runs", str(tmp_path / "runs"), "--token", TOKEN],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        context = ssl.create_default_context(cafile=str(cert))
        context.check_hostname = False
        end = time.monotonic() + 120
        while True:
            try:
                with urllib.request.urlopen(f"https://127.0.0.1:{port}/", context=context, timeout=5) as page:
                    assert page.status == 200 and b"<html" in page.read().lower()
                break
            except (ConnectionError, urllib.error.URLError):
                assert time.monotonic() < end and server.poll() is None, "the HTTPS booth did not start"
                time.sleep(0.3)
        with pytest.raises((OSError, http.client.HTTPException)):  # plain HTTP is not served on that port
            urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=5).read()
    finally:
        server.terminate()
        out, _ = server.communicate(timeout=30)
    assert f"booth: https://127.0.0.1:{port}/" in out


def test_a_restarted_booth_takes_its_queue_back(tmp_path):
    photo = load_rgb(SAMPLE)
    booth = Booth(BoothConfig(runs=tmp_path, speed=6, hold=True, warm_up=False))
    booth.start()
    try:
        first, second = booth.add_photo(photo), booth.add_photo(photo)
        _wait(lambda: first.state is VisitState.WAITING and second.state is VisitState.WAITING, what="both computed")
        booth.act(OperatorAction.START)
        _wait(lambda: first.state is VisitState.DRAWING and first.strokes_done > 0, what="the first drawing")
    finally:
        booth.close()  # as a restart does: the drawing stops where it is
    third = Booth(BoothConfig(runs=tmp_path, warm_up=False)).add_photo(photo)  # a photo not yet computed

    again = Booth(BoothConfig(runs=tmp_path, speed=0, hold=True, warm_up=False))
    back = {v.number: again.visit(v.id) for v in (first, second, third)}
    assert [back[n].id for n in (1, 2, 3)] == [first.id, second.id, third.id]
    assert back[1].state is VisitState.STOPPED and 0 < back[1].strokes_done < back[1].strokes_total
    assert back[2].state is VisitState.WAITING and back[3].state is VisitState.COMPUTING
    assert again.robot_state() is RobotState.STOPPED  # the stopped drawing is still at the robot
    again.start()
    try:
        again.act(OperatorAction.RESUME)
        _wait(lambda: back[1].state is VisitState.DONE, what="the resumed drawing")
        job = read_json(first.dir / "job.json")
        assert job["status"] == "done" and job["runs"][-1]["first_stroke"] > 0  # resumed, not drawn again
        for number in (2, 3):
            _wait(lambda: again.robot_state() is RobotState.READY, what="the next drawing ready")
            again.act(OperatorAction.START)
            _wait(lambda number=number: back[number].state is VisitState.DONE, what=f"visitor {number} drawn")
    finally:
        again.close()
    assert [v["number"] for v in Booth(BoothConfig(runs=tmp_path, warm_up=False)).snapshot(operator=True)["gallery"]] == [3, 2, 1]


def test_a_broken_queue_file_is_ignored(tmp_path):
    (tmp_path / "queue.json").write_text("{not json")
    assert Booth(BoothConfig(runs=tmp_path, warm_up=False)).snapshot(operator=True)["queue"] == []
