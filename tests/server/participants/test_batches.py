"""A batched transaction's answers (server.core.transactions, participants.prepare_batch), on both backends.

A crowd answering at once shares transactions; each answer's participant is read and locked by
one query for the whole batch, not one each, and every answer is still stored exactly once."""

from __future__ import annotations

import httpx
from sqlalchemy import event

from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import bearer, current_trial, register
from tests.server.test_load import at_once

PARTICIPANTS = 20


def test_a_crowd_answering_at_once_is_read_by_one_query_per_batch_and_stored_once(fresh_database_url):
    with LiveServer(Settings(database_url=fresh_database_url, admin_token=ADMIN_TOKEN)) as live:
        with httpx.Client(base_url=live.url, timeout=30) as client:
            people = [register(client) for _ in range(PARTICIPANTS)]
            trials = [current_trial(client, p) for p in people]
        statements: list[str] = []
        engine = live.server.config.app.state.database.engine
        listener = lambda conn, cursor, statement, *rest: statements.append(statement)  # noqa: E731
        event.listen(engine, "before_cursor_execute", listener)
        try:
            replies = at_once(live.url, PARTICIPANTS, lambda c, i: c.post(
                f"/api/participants/{people[i]['participant_id']}/responses", headers=bearer(people[i]["token"]),
                json={"episode": trials[i]["episode"], "step": trials[i]["step"], "value": float(i)}))
        finally:
            event.remove(engine, "before_cursor_execute", listener)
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
