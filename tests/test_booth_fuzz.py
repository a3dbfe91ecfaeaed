"""The booth's API fuzzed from its own OpenAPI schema by schemathesis: no server error, no traceback, no file outside the runs folder.

A short run, with and without the operator token, every endpoint but the two event streams (they
never end; tests/test_booth.py reads them). The schema itself is served to the operator only.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

schemathesis = pytest.importorskip("schemathesis")
pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402

from robocodraw.booth import Booth, BoothConfig  # noqa: E402
from robocodraw.booth.app import create_app  # noqa: E402

#: Examples per endpoint (benchmarks/booth_fuzz.py runs these tests with many more).
EXAMPLES = int(os.environ.get("ROBOCODRAW_FUZZ_EXAMPLES", "15"))
TOKEN = "fuzz-operator-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
ROOT = Path(tempfile.mkdtemp(prefix="robocodraw-fuzz-"))  # the runs folder is ROOT/runs; nothing else may appear


def _app():
    booth = Booth(BoothConfig(runs=ROOT / "runs", speed=0, warm_up=False, max_upload_bytes=200_000, max_pixels=1_000_000))
    return create_app(booth, TOKEN)


APP = _app()
schema = schemathesis.openapi.from_asgi("/api/openapi.json", APP, headers=AUTH)


def _check(response) -> None:
    assert response.status_code != 500, response.text  # 503 (the queue is full) is a refusal with a reason
    assert "Traceback" not in response.text and 'File "' not in response.text


@schema.exclude(path_regex="events$").parametrize()
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
def test_every_endpoint_with_the_token(case):
    _check(case.call(headers=AUTH))


@schema.exclude(path_regex="events$").parametrize()
@settings(max_examples=max(1, EXAMPLES // 2), deadline=None, suppress_health_check=list(HealthCheck))
def test_every_endpoint_without_the_token(case):
    response = case.call()
    _check(response)
    if case.path.startswith("/api/operator/") and case.method.upper() == case.operation.method.upper():
        assert response.status_code == 401, (case.method, case.path)  # another method: 405

def test_the_schema_is_for_the_operator_and_nothing_is_written_outside_the_runs_folder():
    with TestClient(APP) as client:
        assert client.get("/api/openapi.json").status_code == 401
        paths = client.get("/api/openapi.json", headers=AUTH).json()["paths"]
    assert "/api/visits" in paths and "/api/operator/{action}" in paths
    outside = [p for p in ROOT.rglob("*") if p.is_file() and (ROOT / "runs") not in p.parents]
    assert outside == []
