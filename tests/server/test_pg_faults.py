"""PostgreSQL backends terminated under a crowd, against a real `coachlab serve` process.

While participants register and answer, every server connection to the study's database is
killed several times (`pg_terminate_backend`, as a failover, a restarted PostgreSQL or an
administrator does). Each request either succeeds or answers a JSON 503 with Retry-After, and the
same request sent again then succeeds; no acknowledged answer is lost or stored twice; the same
process serves on afterwards, without a restart.
"""

from __future__ import annotations

import secrets
import signal
import threading
import time

import httpx
import pytest
from sqlalchemy import create_engine, make_url, text

from tests.conftest import free_port, fresh_postgres_database
from tests.factories import bearer
from tests.server.test_serve_crash import CRASH_ADMIN, exported, start_server, value_for

pytestmark = [pytest.mark.slow, pytest.mark.postgres]
PARTICIPANTS = 8
KILLS = 4
"""Rounds of terminating every backend of the study's database, while the crowd answers."""
RETRIES = 40
THINK_S = 0.25
"""A participant's pause between answers, so that the crowd is still answering through every
round of terminations (without it a fast machine finishes the study before they end)."""


class Crowd:
    """Participants answering every trial in threads; each request is resent after a 503."""

    def __init__(self, url: str):
        self.url = url
        self.acked: dict[str, dict[tuple[int, int], float]] = {}
        self.statuses: list[int] = []
        self.failures: list[str] = []  # an assertion in a thread would vanish: collected instead
        self.lock = threading.Lock()
        self.total = 0  # trials per participant

    def send(self, client: httpx.Client, method: str, path: str, ok: tuple[int, ...], **kwargs) -> httpx.Response:
        """The request until it succeeds; anything but `ok` or a well-formed 503 is a failure."""
        for _ in range(RETRIES):
            response = client.request(method, path, **kwargs)
            with self.lock:
                self.statuses.append(response.status_code)
            if response.status_code in ok:
                return response
            if response.status_code != 503 or "detail" not in response.json() or "retry-after" not in response.headers:
                raise AssertionError(f"{method} {path}: {response.status_code} {response.text}")
            time.sleep(0.1 + 0.2 * secrets.randbelow(100) / 100)  # sooner than Retry-After: the test is short
        raise AssertionError(f"{method} {path}: still 503 after {RETRIES} tries")

    def participant(self, i: int) -> None:
        token = secrets.token_urlsafe(32)  # page-made, so a registration sent again resumes (200), not a second person
        headers = bearer(token)
        try:
            with httpx.Client(base_url=self.url, timeout=30) as client:
                me = self.send(client, "POST", "/api/participants", (200, 201), headers=headers, json={
                    "platform": "prolific", "worker_id": f"KILL{i}", "study_id": "S", "session_id": f"K{i}"}).json()
                pid = me["participant_id"]
                self.acked[pid] = {}
                trial = self.send(client, "GET", f"/api/participants/{pid}/trial", (200,), headers=headers).json()
                self.total = trial["total"]
                while trial["phase"] not in ("questionnaire", "done"):
                    key, value = (trial["episode"], trial["step"]), value_for(i, trial["index"])
                    reply = self.send(client, "POST", f"/api/participants/{pid}/responses", (200, 201), headers=headers,
                                      json={"episode": key[0], "step": key[1], "value": value}).json()
                    self.acked[pid][key] = value
                    trial = reply["next"]
                    time.sleep(THINK_S)
        except Exception as exc:  # noqa: BLE001 - reported by the test
            self.failures.append(f"participant {i}: {exc}")

    def answers(self) -> int:
        return sum(len(a) for a in list(self.acked.values()))


def terminate_backends(server: str, database: str) -> int:
    admin = create_engine(f"{server}/test", isolation_level="AUTOCOMMIT")
    with admin.connect() as conn:
        killed = conn.execute(text("SELECT count(*) FILTER (WHERE pg_terminate_backend(pid)) FROM pg_stat_activity "
                                   "WHERE datname = :db AND pid <> pg_backend_pid()"), {"db": database}).scalar()
    admin.dispose()
    return killed


def test_terminated_backends_lose_no_answer_and_the_server_recovers(postgres_server, tmp_path):
    url, drop = fresh_postgres_database(postgres_server)
    database = make_url(url).database
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    proc = start_server(url, port, tmp_path / "serve.log")
    try:
        crowd = Crowd(base)
        threads = [threading.Thread(target=crowd.participant, args=(i,)) for i in range(PARTICIPANTS)]
        for t in threads:
            t.start()
        deadline = time.monotonic() + 30
        while crowd.answers() < 20 and time.monotonic() < deadline and any(t.is_alive() for t in threads):
            time.sleep(0.01)
        killed = []
        for _ in range(KILLS):  # mid-study: the crowd is answering meanwhile
            killed.append(terminate_backends(postgres_server, database))
            time.sleep(0.4)
        answered_during = crowd.answers()
        for t in threads:
            t.join(timeout=60)
        assert crowd.failures == [], crowd.failures
        assert sum(killed) > 0, "no backend was terminated: the fault never happened"
        assert answered_during < PARTICIPANTS * crowd.total, "the crowd finished before the backends were terminated"
        assert set(crowd.statuses) <= {200, 201, 503}

        # the same process, not restarted, serves every acknowledged answer exactly once
        assert proc.poll() is None
        assert httpx.get(f"{base}/healthz", timeout=10).status_code == 200
        stored = exported(base)
        assert set(stored) == set(crowd.acked)
        for pid, acked in crowd.acked.items():
            rows = [((int(r["episode"]), int(r["step"])), float(r["value"])) for r in stored[pid]]
            assert len(rows) == len(dict(rows)), f"{pid}: an answer stored twice"
            assert dict(rows) == acked, f"{pid}: stored answers differ from the acknowledged ones"
        summary = httpx.get(f"{base}/api/admin/summary", headers=bearer(CRASH_ADMIN), timeout=10).json()
        assert sum(c["started"] for c in summary["conditions"].values()) == PARTICIPANTS  # no one registered twice
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
        drop()
