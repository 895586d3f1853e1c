"""End to end: a real `coachlab serve` killed with SIGKILL in the middle of a live session.

The page presses feedback while the robot runs; the server dies without warning; a new
process on the same database must hold every feedback it acknowledged, and reconnecting
continues the session (from its checkpoint and the events after it) where it was stored.
"""

from __future__ import annotations

import signal

import httpx
import pytest

from server.cli import main
from server.core.export import read_database
from server.live.export import event_rows_from
from tests.conftest import free_port
from tests.factories import LiveSocket, bearer, live_session
from tests.server.test_serve_crash import start_server


def stored_feedback(database_url: str, session_id: str) -> list[tuple[int, int]]:
    """(value, step) of the session's stored presses, read from the database itself."""
    rows = read_database(database_url, event_rows_from)
    return [(int(r["value"]), int(r["step"])) for r in rows if r["session_id"] == session_id and r["kind"] == "feedback"]


@pytest.mark.slow
def test_sigkill_mid_session_loses_no_acknowledged_feedback_and_the_session_continues(fresh_database_url, tmp_path):
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    log = tmp_path / "serve.log"
    proc = start_server(fresh_database_url, port, log)
    with httpx.Client(base_url=url, timeout=30) as client:
        made = live_session(client, seed=21)
    values = (1, -1, 4, 1, -1)
    with LiveSocket(url, made) as ws:
        # past the first checkpoint (300 decisions), pressing every 20 decisions
        for k in range(17):
            ws.frame(lambda f: f["step"] >= 20 * (k + 1))
            ws.send(type="feedback", value=values[k % len(values)])
        ws.until(lambda m: len(ws.acks) >= 15)
        ws.send(type="feedback", value=1)  # possibly in flight when the server dies
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    acked = [(a["value"], a["step"]) for a in ws.acks]
    seen = ws.frames[-1]["step"]

    proc = start_server(fresh_database_url, port, log)
    try:
        stored = stored_feedback(fresh_database_url, made["session_id"])
        assert stored[:len(acked)] == acked  # every acknowledged press, in order, at its step
        assert len(stored) <= len(acked) + 2  # at most the ones whose ack was lost with the server
        with LiveSocket(url, made) as ws:
            back = ws.frame()
            assert max(step for _, step in acked) <= back["step"] <= seen
            ws.frame(lambda f: f["step"] >= back["step"] + 30)  # the session goes on
            ws.send(type="feedback", value=4)
            ack = ws.until(lambda m: m["type"] == "ack")
            assert ack["step"] > back["step"]
        status = httpx.get(f"{url}/api/live-sessions/{made['session_id']}", headers=bearer(made["token"])).json()
        counts = {"+1": 0, "+4": 0, "-1": 0}
        for value, _ in stored + [(4, ack["step"])]:
            counts[f"{value:+d}"] += 1
        assert status["feedback"] == counts
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
    assert main(["replay", made["session_id"], "--database-url", fresh_database_url]) == 0
