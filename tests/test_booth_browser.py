"""The booth in a real browser: Debian's Chromium driven by Playwright, with a fake camera showing the sample photo.

One browser serves the whole module, with three booths: a simulated robot at 8x real time for
most tests, one at the robot's own speed for the operator's stop, and two simulated GRBL plotters. Set
``ROBOCODRAW_SCREENSHOTS=docs`` to refresh ``docs/images/booth-*.png``.
"""

from __future__ import annotations

import os
import re
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from robocodraw.booth import Booth, BoothConfig
from robocodraw.files import read_json

playwright_api = pytest.importorskip("playwright.sync_api")
uvicorn = pytest.importorskip("uvicorn")
from playwright.sync_api import expect, sync_playwright  # noqa: E402

from robocodraw.booth.app import create_app  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
SAMPLE = REPO / "src" / "robocodraw" / "data" / "examples" / "photo.jpg"
CHROMIUM = Path("/usr/bin/chromium")
TOKEN = "browser-test-token"
SHOTS = REPO / "docs" / "images" if os.environ.get("ROBOCODRAW_SCREENSHOTS") == "docs" else None
VIEWPORT = {"width": 1600, "height": 1000}
expect.set_options(timeout=60_000)  # a loaded 2-core machine: the first photo also waits for the models to load

if not CHROMIUM.exists():  # make test installs it where apt-get may run; a missing browser skips, never fails
    pytest.skip(f"the booth's browser tests need {CHROMIUM}: apt-get install chromium (as root), then rerun", allow_module_level=True)


def _fake_camera(path: Path) -> Path:
    """A one-frame Y4M video of the sample photo on a gray 640x480 frame, for Chromium's fake camera."""
    import cv2

    frame = Image.new("RGB", (640, 480), (120, 120, 120))
    frame.paste(Image.open(SAMPLE).convert("RGB").resize((480, 480)), (80, 0))
    yuv = cv2.cvtColor(np.asarray(frame)[:, :, ::-1], cv2.COLOR_BGR2YUV_I420)
    path.write_bytes(b"YUV4MPEG2 W640 H480 F30:1 Ip A1:1 C420jpeg\nFRAME\n" + yuv.tobytes())
    return path


def _serve(runs: Path, speed: float):
    """Run the booth on a free local port in a thread; yields (base URL, runs folder)."""
    booth = Booth(BoothConfig(runs=runs, speed=speed, max_upload_bytes=2 * 2**20))
    app = create_app(booth, TOKEN, allowed_hosts=["127.0.0.1"])
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning", timeout_graceful_shutdown=1))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    end = time.monotonic() + 30
    while not server.started:
        assert time.monotonic() < end and thread.is_alive(), "the booth's server did not start"
        time.sleep(0.05)
    port = server.servers[0].sockets[0].getsockname()[1]
    yield f"http://127.0.0.1:{port}/", runs
    server.should_exit = True
    thread.join(15)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The booth, its simulator at 8x the robot's speed: (base URL, runs folder)."""
    yield from _serve(tmp_path_factory.mktemp("booth-browser") / "runs", speed=8)


@pytest.fixture(scope="module")
def slow_server(tmp_path_factory):
    """The booth at the robot's own speed (a drawing takes about a minute), for the operator's
    stop: on a loaded machine a faster drawing can end before the click lands."""
    yield from _serve(tmp_path_factory.mktemp("booth-browser-slow") / "runs", speed=1)


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    camera = _fake_camera(tmp_path_factory.mktemp("camera") / "face.y4m")
    args = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--no-first-run", "--use-fake-device-for-media-stream", "--use-fake-ui-for-media-stream",
            f"--use-file-for-fake-video-capture={camera}"]
    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=args)
        yield chromium
        chromium.close()


@pytest.fixture
def new_page(browser, server):
    """``new_page(hash="", base=None)``: a page in a fresh browser context (its own storage), open at
    the booth (``base``: another booth's URL)."""
    contexts = []

    def make(hash_: str = "", base: str | None = None):
        context = browser.new_context(viewport=VIEWPORT, permissions=["camera"])
        context.set_default_timeout(90_000)
        contexts.append(context)
        page = context.new_page()
        page.goto((base or server[0]) + hash_)
        return page

    yield make
    for context in contexts:
        context.close()


def shot(page, name: str) -> None:
    if SHOTS is not None:
        page.screenshot(path=str(SHOTS / f"booth-{name}.png"))


def _until(page, script: str, timeout: float = 30.0) -> None:
    """Poll ``script`` until it is true (page.wait_for_function needs eval, which the page's CSP forbids)."""
    end = time.monotonic() + timeout
    while not page.evaluate(script):
        assert time.monotonic() < end, f"timed out waiting for {script}"
        time.sleep(0.1)


STARTED = re.compile(r"^[1-9]\d* of \d+ strokes")


def _visit_dir(page, runs: Path) -> Path:
    return runs / page.evaluate("localStorage.getItem('booth.visit')")


def _upload(page, path: Path) -> None:
    page.set_input_files("#file", str(path))
    expect(page.locator("#btn-approve")).to_be_visible()
    page.click("#btn-approve")


def test_no_face_oversized_upload_and_operator_without_token(new_page, server, tmp_path):
    page = new_page()
    blank = tmp_path / "wall.png"
    Image.fromarray(np.full((400, 400, 3), 210, np.uint8)).save(blank)
    _upload(page, blank)
    expect(page.locator("#message")).to_be_visible()
    expect(page.locator("#message-text")).to_have_text(re.compile("could not find a face"))
    shot(page, "noface")
    page.click("#btn-again")
    expect(page.locator("#message")).to_be_hidden()
    expect(page.locator("#screen-camera")).to_be_visible()

    big = tmp_path / "huge.jpg"
    big.write_bytes(SAMPLE.read_bytes() + b"\0" * (3 * 2**20))
    _upload(page, big)
    expect(page.locator("#message-text")).to_have_text(re.compile("larger than 2 MB"))
    page.click("#btn-again")

    assert page.evaluate("fetch('/api/operator/stop', {method: 'POST'}).then(r => r.status)") == 401
    operator = new_page("#operator")
    expect(operator.locator("#token-form")).to_be_visible()
    operator.fill("#token", "not-the-token")
    operator.click("#token-form button")
    expect(operator.locator("#token-error")).to_have_text("Wrong operator token.")
    expect(operator.locator("#op-panel")).to_be_hidden()


def test_photo_taken_stages_drawing_reload_pause_resume_gallery(new_page, server):
    url, runs = server
    page = new_page()
    _until(page, "() => document.getElementById('video').videoWidth > 0")
    shot(page, "camera")
    page.click("#btn-take")
    expect(page.locator("#countdown")).to_be_visible()
    expect(page.locator("#countdown")).to_have_text(re.compile("[321]"))
    shot(page, "countdown")
    expect(page.locator("#btn-approve")).to_be_visible()
    page.click("#btn-retake")
    expect(page.locator("#video")).to_be_visible()
    page.click("#btn-take")
    expect(page.locator("#btn-approve")).to_be_visible()
    shot(page, "review")
    page.click("#btn-approve")

    expect(page.locator("#screen-progress")).to_be_visible()
    expect(page.locator("#stages li.done")).to_have_count(4)
    expect(page.locator("#status-title")).to_have_text("The robot is drawing you")
    expect(page.locator("#progress-text")).to_have_text(STARTED)
    shot(page, "drawing")

    page.reload()  # mid-drawing: the page comes back where it was
    expect(page.locator("#screen-progress")).to_be_visible()
    expect(page.locator("#stages li.done")).to_have_count(4)
    expect(page.locator("#progress-text")).to_have_text(STARTED)

    operator = new_page(f"#operator={TOKEN}")
    expect(operator.locator("#op-panel")).to_be_visible()
    assert "#operator" in operator.url and TOKEN not in operator.url
    expect(operator.locator("#op-robot-0 .robot-state")).to_have_text("drawing")
    operator.click("#op-robot-0 [data-action=pause]")
    expect(operator.locator("#op-robot-0 .robot-state")).to_have_text("paused")
    expect(page.locator("#status-title")).to_have_text("The robot is taking a short break")
    job = read_json(_visit_dir(page, runs) / "job.json")
    assert job["status"] == "interrupted" and job["strokes_done"] < job["strokes_total"]
    shot(operator, "operator")
    operator.click("#op-robot-0 [data-action=resume]")
    expect(page.locator("#status-title")).to_have_text("Done! Here is your drawing")
    expect(page.locator("#meter")).to_have_attribute("style", re.compile("width: 100"))
    shot(page, "done")

    card = operator.locator("#op-gallery .card").first
    expect(card).to_be_visible()
    expect(operator.locator("#op-robot-0 .robot-state")).to_have_text("idle")
    shot(operator, "gallery")
    expected = {"png": b"\x89PNG", "svg": b"<svg", "gcode": b"G1"}
    for kind, start in expected.items():
        href = card.locator(f"a[data-kind={kind}]").get_attribute("href")
        body = operator.request.get(url.rstrip("/") + href).body()
        assert start in body[:4000], kind
    assert read_json(_visit_dir(page, runs) / "job.json")["status"] == "done"


def test_two_visitors_queue_and_stop(new_page, slow_server):
    from robocodraw.robot.job import execute_job, load_job

    url, runs = slow_server
    first, second = new_page(base=url), new_page(base=url)
    _upload(first, SAMPLE)
    expect(first.locator("#screen-progress")).to_be_visible()
    _upload(second, SAMPLE)
    expect(first.locator("#status-title")).to_have_text("The robot is drawing you")
    expect(second.locator("#status-sub")).to_have_text("1 visitor is before you at the robot")
    shot(second, "queue")

    operator = new_page(f"#operator={TOKEN}", base=url)
    expect(operator.locator("#op-queue tr")).to_have_count(2)
    # stop only once a stroke is finished, so that the stopped drawing has something to resume
    expect(first.locator("#progress-text")).to_have_text(STARTED, timeout=60_000)
    operator.click("#op-robot-0 [data-action=stop]")
    expect(first.locator("#status-title")).to_have_text("The drawing was stopped")
    expect(operator.locator("#op-robot-0 .robot-state")).to_have_text("stopped")
    run = _visit_dir(first, runs)
    job = read_json(run / "job.json")
    assert job["status"] == "interrupted" and "stopped by the operator" in job["reason"]
    expect(second.locator("#status-sub")).to_have_text("1 visitor is before you at the robot")  # the stop holds the queue

    operator.click("#op-robot-0 [data-action=start]")  # the operator moves on to the next visitor
    expect(second.locator("#status-title")).to_have_text("The robot is drawing you")
    operator.click("#op-robot-0 [data-action=stop]")
    expect(second.locator("#status-title")).to_have_text("The drawing was stopped")

    job = load_job(run)  # `robocodraw resume RUN` continues the stopped drawing
    assert 0 < job.strokes_done < len(job.plan.strokes)
    execute_job(job, "sim", speed=0, preview=False)
    assert read_json(run / "job.json")["status"] == "done"


def test_two_plotters_one_stopped_by_a_pulled_cable(browser, tmp_path):
    """The operator's view with two robots: robot 0's cable pulled mid-drawing (stopped at stroke N,
    one sentence), robot 1 drawing the next visitor (``booth-robots.png``)."""
    import httpx
    from grbl_sim import GrblSimulator

    broken, sound = GrblSimulator(unplug_in_stroke=3), GrblSimulator(time_scale=4.0)
    booth = Booth(BoothConfig(runs=tmp_path / "runs", robots=(f"grbl:{broken.path}", f"grbl:{sound.path}"), speed=0, warm_up=False))
    app = create_app(booth, TOKEN, allowed_hosts=["127.0.0.1"])
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning", timeout_graceful_shutdown=1))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        end = time.monotonic() + 30
        while not server.started:
            assert time.monotonic() < end and thread.is_alive(), "the booth's server did not start"
            time.sleep(0.05)
        url = f"http://127.0.0.1:{server.servers[0].sockets[0].getsockname()[1]}"
        auth = {"Authorization": f"Bearer {TOKEN}"}
        for _ in range(2):
            assert httpx.post(f"{url}/api/visits", content=SAMPLE.read_bytes(), headers={"content-type": "image/jpeg"}).status_code == 201
        context = browser.new_context(viewport=VIEWPORT)
        context.set_default_timeout(90_000)
        operator = context.new_page()
        operator.goto(f"{url}/#operator={TOKEN}")
        expect(operator.locator("#op-robots .robot-panel")).to_have_count(2)
        expect(operator.locator("#op-robot-0 .robot-state")).to_have_text("ready")
        operator.click("#op-robot-0 [data-action=start]")
        expect(operator.locator("#op-robot-0 .robot-state")).to_have_text("stopped")
        expect(operator.locator("#op-robot-0 .robot-fault")).to_have_text(re.compile(r"^Robot 0 \(grbl:.*\) stopped at stroke 4: "))
        expect(operator.locator("#op-robot-1 .robot-state")).to_have_text("ready")  # the second drawing is computed
        httpx.post(f"{url}/api/operator/start?robot=1", headers=auth).raise_for_status()
        expect(operator.locator("#op-robot-1 .robot-state")).to_have_text("drawing")
        expect(operator.locator("#op-robot-1 .robot-current")).to_have_text(re.compile(r"^Visitor 2: [1-9]\d* / \d+ strokes"))
        shot(operator, "robots")
        expect(operator.locator("#op-robot-1 .robot-state")).to_have_text("idle", timeout=120_000)
        context.close()
    finally:
        server.should_exit = True
        thread.join(15)
        broken.close()
        sound.close()
