"""A batched transaction's answers (server.core.transactions, participants.prepare_batch), on both backends.

A crowd answering at once shares transactions; each answer's participant is read and locked by
one query for the whole batch, not one each, and every answer is still stored exactly once."""

from __future__ import annotations

import secrets
from collections.abc import Iterator
from contextlib import contextmanager

import httpx
from sqlalchemy import event

from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import bearer, current_trial, register
from tests.server.test_load import at_once

PARTICIPANTS = 20


@contextmanager
def watching(live: LiveServer) -> Iterator[list[str]]:
    """Every SQL statement the server's engine sends meanwhile."""
    statements: list[str] = []
    engine = live.server.config.app.state.database.engine
    listener = lambda conn, cursor, statement, *rest: statements.append(statement)  # noqa: E731
    event.listen(engine, "before_cursor_execute", listener)
    try:
        yield statements
    finally:
        event.remove(engine, "before_cursor_execute", listener)


def test_a_crowd_answering_at_once_is_read_by_one_query_per_batch_and_stored_once(fresh_database_url):
    with LiveServer(Settings(database_url=fresh_database_url, admin_token=ADMIN_TOKEN)) as live:
        with httpx.Client(base_url=live.url, timeout=30) as client:
            people = [register(client) for _ in range(PARTICIPANTS)]
            trials = [current_trial(client, p) for p in people]
        with watching(live) as statements:
            replies = at_once(live.url, PARTICIPANTS, lambda c, i: c.post(
                f"/api/participants/{people[i]['participant_id']}/responses", headers=bearer(people[i]["token"]),
                json={"episode": trials[i]["episode"], "step": trials[i]["step"], "value": float(i)}))
        assert [r.status_code for r in replies] == [201] * PARTICIPANTS, [r.text for r in replies]
        assert [r.json()["next"]["index"] for r in replies] == [t["index"] + 1 for t in trials]

        by_token = [s for s in statements if "FROM participants" in s and "token_hash" in s]
        one_each = [s for s in by_token if " IN " not in s]
        assert one_each == [], "an answer looked its participant up alone"
        assert 1 <= len(by_token) <= PARTICIPANTS  # one per batched transaction
        export = httpx.get(f"{live.url}/api/admin/export/responses.csv", headers=bearer(ADMIN_TOKEN)).text
        for i, p in enumerate(people):
            rows = [line for line in export.splitlines() if p["participant_id"] in line]
            assert len(rows) == 1, f"participant {i}: {len(rows)} rows"


def test_a_crowd_registering_at_once_with_its_own_tokens_is_read_by_one_query_per_batch(fresh_database_url):
    tokens = [secrets.token_urlsafe(32) for _ in range(PARTICIPANTS)]
    with LiveServer(Settings(database_url=fresh_database_url, admin_token=ADMIN_TOKEN)) as live:
        with watching(live) as statements:
            replies = at_once(live.url, PARTICIPANTS, lambda c, i: c.post(
                "/api/participants", headers=bearer(tokens[i]), json={"platform": "prolific", "worker_id": f"W{i}"}))
        assert [r.status_code for r in replies] == [201] * PARTICIPANTS, [r.text for r in replies]
        assert [r.json()["token"] for r in replies] == tokens
        by_token = [s for s in statements if "FROM participants" in s and "token_hash" in s]
        assert [s for s in by_token if " IN " not in s] == [], "a registration looked its token up alone"
        again = httpx.post(f"{live.url}/api/participants", headers=bearer(tokens[0]),
                           json={"platform": "prolific", "worker_id": "W0"})
        assert (again.status_code, again.json()["participant_id"]) == (200, replies[0].json()["participant_id"])
