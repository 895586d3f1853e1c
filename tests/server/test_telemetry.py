"""FastAPI's native OpenTelemetry support, off unless COACHLAB_TELEMETRY turns it on (server/core/config.py)."""

from __future__ import annotations

import httpx
import opentelemetry.trace
import pytest

from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer


@pytest.mark.parametrize("on", [False, True])
def test_a_request_looks_up_the_telemetry_providers_only_when_telemetry_is_on(database_url, monkeypatch, on):
    """FastAPI's native telemetry looks up OpenTelemetry's global providers on every request, reading the
    environment each time; with `COACHLAB_TELEMETRY` off (the default) no request does."""
    looked = []
    real = opentelemetry.trace.get_tracer_provider
    monkeypatch.setattr(opentelemetry.trace, "get_tracer_provider", lambda: looked.append(1) or real())
    with LiveServer(Settings(database_url=database_url, admin_token=ADMIN_TOKEN, telemetry=on)) as server, \
            httpx.Client(base_url=server.url, timeout=30) as client:
        before = len(looked)  # start-up may look once
        for _ in range(3):
            assert client.get("/api/study").status_code == 200
        assert (len(looked) - before >= 3) is on
