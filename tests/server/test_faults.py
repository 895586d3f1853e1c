"""PostgreSQL backends killed under load: requests in flight may be told 503 and retried,
nothing acknowledged is lost, nothing answers 500, and the server needs no restart."""

from __future__ import annotations

import signal
import threading

import httpx
import pytest
from sqlalchemy import create_engine, text

from server.crowd import run_crowd
from tests.conftest import free_port, fresh_postgres_database
from tests.server.test_serve_crash import exported, start_server


@pytest.mark.slow
def test_terminated_backends_cost_retries_not_answers(postgres_server, tmp_path):
    url, drop = fresh_postgres_database(postgres_server)
    port = free_port()
    proc = start_server(url, port, tmp_path / "serve.log", workers=2)
    killed, stop = [], threading.Event()

    def kill_backends() -> None:  # four rounds, half a second apart, while the crowd runs
        engine = create_engine(f"{postgres_server}/test", isolation_level="AUTOCOMMIT")
        with engine.connect() as conn:
            for _ in range(4):
                if stop.wait(0.5):
                    break
                killed.extend(conn.execute(text(
                    "SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE datname = :db AND pid <> pg_backend_pid()"),
                    {"db": url.rsplit("/", 1)[1]}).scalars())
        engine.dispose()

    killer = threading.Thread(target=kill_backends)
    try:
        killer.start()
        result = run_crowd(f"http://127.0.0.1:{port}", 16, concurrency=16, seed=5)
        stop.set()
        killer.join()
        assert len(killed) >= 4, "the killer never hit a connection"
        assert (result.completed, result.errors) == (16, ())
        rows = exported(f"http://127.0.0.1:{port}")
        assert sum(len(r) for r in rows.values()) == result.responses  # every acknowledged answer, once
        log = (tmp_path / "serve.log").read_text()
        assert " 500 " not in log and "Traceback" not in log
        assert httpx.get(f"http://127.0.0.1:{port}/healthz").status_code == 200
    finally:
        stop.set()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
        drop()
