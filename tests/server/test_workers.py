"""Several `coachlab serve` worker processes on one PostgreSQL database stay balanced."""

from __future__ import annotations

import signal
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest

from tests.conftest import free_port, fresh_postgres_database
from tests.server.test_serve_crash import start_server, started_pids


@pytest.mark.slow
def test_two_workers_assign_sixty_participants_exactly_evenly(postgres_server, tmp_path):
    url, drop = fresh_postgres_database(postgres_server)
    port = free_port()
    proc = start_server(url, port, tmp_path / "serve.log", workers=2)
    try:
        def join(i: int) -> str:
            with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=60) as client:
                r = client.post("/api/participants", json={"platform": "mturk", "worker_id": f"W{i}", "assignment_id": f"A{i}"})
                assert r.status_code == 201, r.text
                return r.json()["condition"]

        with ThreadPoolExecutor(30) as pool:
            conditions = list(pool.map(join, range(60)))
        assert sorted(conditions.count(c) for c in ("improving", "steady", "degrading")) == [20, 20, 20]
        assert len(started_pids(tmp_path / "serve.log")) >= 2  # two worker processes really served
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
        drop()
