"""The booth's web server: one page, a JSON API and server-sent events, as an ASGI app (FastAPI).

Routes
------
``GET /``                                   the page (visitor view; ``/#operator`` the operator view)
``POST /api/visits``                        an approved photo (the raw JPEG/PNG/WebP bytes) -> ``{id, number}``;
                                            ``?approved=false``: a photo the visitor still looks at, computed at once
``POST /api/visits/{id}/approve``           the visitor approves a proposed photo: it is drawn in turn
``DELETE /api/visits/{id}``                 the visitor retakes a proposed photo: it is dropped
``GET /api/events?visit=ID``                server-sent events: the state a visitor's page shows
``GET /api/visits/{id}/files/{name}``       a stage's picture or a download (:class:`Download`)
``GET /api/visits/{id}/plan``               the strokes in drawing order and their estimated end times
``GET /api/operator/events``                server-sent events with every visit and the gallery (token)
``POST /api/operator/{action}?robot=N``     start, pause, resume, stop robot N (default 0) (token)
``GET /api/openapi.json``                   this API's OpenAPI schema (token), for fuzzing it (schemathesis)

Operator requests carry ``Authorization: Bearer TOKEN``. Visits are addressed by the ids the
server made; a request names files only through :class:`Download`, never by a path.
"""

from __future__ import annotations

import asyncio
import hmac
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from enum import Enum
from importlib.resources import files
from pathlib import Path
from typing import Any

from fastapi import Depends, FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response, StreamingResponse
from fastapi.staticfiles import StaticFiles
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException as StarletteHTTPException

from robocodraw.booth.booth import Booth, BoothRefusal, OperatorAction, Visit
from robocodraw.errors import RobocodrawError

#: Accepted upload types and their PIL formats.
PHOTO_TYPES = {"image/jpeg": "JPEG", "image/png": "PNG", "image/webp": "WEBP"}
STATIC = files("robocodraw.booth").joinpath("static")
KEEPALIVE_S = 15.0
#: An event stream sends at most one state per this many seconds (a robot at high speed changes it far more often).
EVENT_GAP_S = 0.1
SECURITY_HEADERS = [
    (b"content-security-policy", b"default-src 'self'; img-src 'self' blob: data:; media-src 'self' blob:; "
                                 b"object-src 'none'; base-uri 'none'; frame-ancestors 'none'"),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
]


class Download(str, Enum):
    """The files of a visit that the page may ask for (name in the URL -> file in the run folder)."""

    PHOTO = "photo"
    FACE = "face"
    AVATAR = "avatar"
    CONTOURS = "contours"
    STROKES = "strokes"
    PLAN = "plan"
    PNG = "png"
    SVG = "svg"
    GCODE = "gcode"


_FILES = {Download.PHOTO: "photo.png", Download.FACE: "face.png", Download.AVATAR: "avatar.png",
          Download.CONTOURS: "contours.png", Download.STROKES: "sketch.svg", Download.PLAN: "plan.svg",
          Download.SVG: "drawing.svg", Download.GCODE: "drawing.gcode"}


def _file(visit: Visit, name: Download) -> Path:
    """The file behind a download, made on first request for the plotter formats."""
    from robocodraw.robot.export import ExportFormat, export_plan
    from robocodraw.robot.plan import load_plan_strokes

    if name is Download.PNG:
        drawn = visit.dir / "drawing.png"
        return drawn if drawn.exists() else visit.dir / "preview.png"
    path = visit.dir / _FILES[name]
    if name in (Download.SVG, Download.GCODE) and not path.exists() and (visit.dir / "plan.json").exists():
        export_plan(load_plan_strokes(visit.dir / "plan.json"), ExportFormat.SVG if name is Download.SVG else ExportFormat.GCODE, path)
    return path


def _error(status: int, message: str) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


class _SecurityHeaders:
    """ASGI middleware adding :data:`SECURITY_HEADERS` to every response."""

    def __init__(self, app) -> None:
        self.app = app

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)

        async def send_with_headers(message) -> None:
            if message["type"] == "http.response.start":
                message["headers"] = list(message.get("headers", [])) + SECURITY_HEADERS
            await send(message)

        await self.app(scope, receive, send_with_headers)


def create_app(booth: Booth, token: str, allowed_hosts: list[str] | None = None) -> FastAPI:
    """The booth's ASGI app; it starts the booth's workers when served and closes them at shutdown.

    Parameters
    ----------
    booth : Booth
    token : str
        The operator token.
    allowed_hosts : list of str, optional
        Host names the server answers to (e.g. ``["127.0.0.1", "localhost"]`` for a local
        booth, against DNS rebinding); None answers to any.
    """
    if not token:
        raise RobocodrawError("the operator token must not be empty")

    @asynccontextmanager
    async def lifespan(_: FastAPI) -> AsyncIterator[None]:
        booth.start()
        try:
            yield
        finally:
            await run_in_threadpool(booth.close)

    app = FastAPI(title="robocodraw booth", docs_url=None, redoc_url=None, openapi_url=None, lifespan=lifespan)
    if allowed_hosts is not None:
        from starlette.middleware.trustedhost import TrustedHostMiddleware

        app.add_middleware(TrustedHostMiddleware, allowed_hosts=allowed_hosts)
    app.add_middleware(_SecurityHeaders)

    @app.exception_handler(RobocodrawError)
    async def refused(_: Request, exc: RobocodrawError) -> JSONResponse:
        return _error(exc.status if isinstance(exc, BoothRefusal) else 400, str(exc))

    @app.exception_handler(RequestValidationError)
    async def invalid(_: Request, exc: RequestValidationError) -> JSONResponse:
        return _error(404, "not found")

    @app.exception_handler(StarletteHTTPException)
    async def http_error(_: Request, exc: StarletteHTTPException) -> JSONResponse:
        return _error(exc.status_code, str(exc.detail).lower())

    def operator(request: Request) -> None:
        scheme, _, given = request.headers.get("authorization", "").partition(" ")
        if not given:
            raise BoothRefusal("operator token required", 401)
        if scheme.lower() != "bearer" or not hmac.compare_digest(given.encode(), token.encode()):
            raise BoothRefusal("wrong operator token", 403)

    def known(visit_id: str) -> Visit:
        visit = booth.visit(visit_id)
        if visit is None:
            raise BoothRefusal("no such visit", 404)
        return visit

    def events(snapshot: Callable[[], str]) -> StreamingResponse:
        async def stream() -> AsyncIterator[str]:
            seen = -1
            while True:
                version = booth.changes.version
                if version != seen:
                    seen = version
                    yield f"data: {snapshot()}\n\n"
                    await asyncio.sleep(EVENT_GAP_S)  # the changes of this moment are sent together
                else:
                    yield ": keep-alive\n\n"
                await booth.changes.wait(seen, KEEPALIVE_S)

        return StreamingResponse(stream(), media_type="text/event-stream", headers={"cache-control": "no-store"})

    @app.get("/", include_in_schema=False)
    async def page() -> FileResponse:
        return FileResponse(str(STATIC.joinpath("index.html")), headers={"cache-control": "no-store"})

    app.mount("/static", StaticFiles(directory=str(STATIC)), name="static")

    @app.post("/api/visits", status_code=201, openapi_extra={"requestBody": {"required": True, "content": {
        kind: {"schema": {"type": "string", "format": "binary"}} for kind in PHOTO_TYPES}}})
    async def upload(request: Request, approved: bool = True) -> dict[str, Any]:
        from robocodraw.images import decode_rgb

        kind = request.headers.get("content-type", "").partition(";")[0].strip().lower()
        if kind not in PHOTO_TYPES:
            raise BoothRefusal("send the photo as a JPEG, PNG or WebP image", 415)
        limit = booth.config.max_upload_bytes
        too_big = BoothRefusal(f"the photo is larger than {limit / 2**20:.0f} MB; use a smaller one", 413)
        length = request.headers.get("content-length", "")
        if length.isdigit() and int(length) > limit:
            raise too_big
        body = bytearray()
        async for chunk in request.stream():
            body += chunk
            if len(body) > limit:
                raise too_big
        if not body:
            raise BoothRefusal("the upload is empty", 400)
        photo = await run_in_threadpool(decode_rgb, bytes(body), "the photo", formats=tuple(PHOTO_TYPES.values()),
                                        max_pixels=booth.config.max_pixels, fit=booth.config.photo_side)
        visit = await run_in_threadpool(booth.add_photo, photo, approved)  # writes the photo and the queue (fsync)
        return {"id": visit.id, "number": visit.number}

    @app.post("/api/visits/{visit_id}/approve")
    async def approve(visit_id: str) -> dict[str, Any]:
        visit = await run_in_threadpool(booth.approve, visit_id)
        return {"id": visit.id, "number": visit.number}

    @app.delete("/api/visits/{visit_id}", status_code=204)
    async def discard(visit_id: str) -> Response:
        await run_in_threadpool(booth.discard, visit_id)
        return Response(status_code=204)

    def state(text: str) -> Response:
        return Response(text, media_type="application/json", headers={"cache-control": "no-store"})

    @app.get("/api/events")
    async def visitor_events(visit: str = "") -> StreamingResponse:
        return events(lambda: booth.snapshot_json(visit or None))

    @app.get("/api/state")
    async def visitor_state(visit: str = "") -> Response:
        return state(booth.snapshot_json(visit or None))

    @app.get("/api/visits/{visit_id}/files/{name}")
    def visit_file(visit_id: str, name: Download) -> FileResponse:
        visit = known(visit_id)
        path = _file(visit, name)
        if not path.exists():
            raise BoothRefusal(f"the {name.value} of visit {visit.number} is not ready", 404)
        filename = f"robocodraw-{visit.number}{''.join(path.suffixes)}"
        disposition = "attachment" if name in (Download.PNG, Download.SVG, Download.GCODE) else "inline"
        return FileResponse(path, filename=filename, content_disposition_type=disposition, headers={"cache-control": "no-store"})

    @app.get("/api/visits/{visit_id}/plan")
    def visit_plan(visit_id: str) -> dict[str, Any]:
        from robocodraw.robot.plan import load_plan_strokes

        visit = known(visit_id)
        if not visit.stroke_ends_s:
            raise BoothRefusal(f"the plan of visit {visit.number} is not ready", 404)
        plan = load_plan_strokes(visit.dir / "plan.json")
        return {"width": plan.width, "height": plan.height, "strokes": [s.round(1).tolist() for s in plan.strokes],
                "ends_s": visit.stroke_ends_s}

    @app.get("/api/operator/events", dependencies=[Depends(operator)])
    async def operator_events() -> StreamingResponse:
        return events(lambda: booth.snapshot_json(operator=True))

    @app.get("/api/operator/state", dependencies=[Depends(operator)])
    async def operator_state() -> Response:
        return state(booth.snapshot_json(operator=True))

    @app.post("/api/operator/{action}", dependencies=[Depends(operator)])
    async def operator_action(action: OperatorAction, robot: int = 0) -> dict[str, Any]:
        await run_in_threadpool(booth.act, action, robot)
        return booth.snapshot(operator=True)

    @app.get("/api/openapi.json", dependencies=[Depends(operator)], include_in_schema=False)
    async def openapi_schema() -> dict[str, Any]:
        return app.openapi()

    return app
