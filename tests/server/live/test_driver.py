"""How a driver ends when its socket fails: a real runner, store and starlette WebSocket, on a real SQLite file.

Only the ASGI server under the WebSocket is a stand-in, failing as uvicorn fails: its
`ClientDisconnected` (an OSError) when the page's connection is gone under a send, which
an end-to-end test cannot time (the sender must be blocked on a full socket when the
connection drops). Whatever the failure, the driver stops, stores its last batch and lets
the session go; only a failure that is not a page leaving is logged as an error.
"""

from __future__ import annotations

import asyncio
import logging

import pytest
from starlette.websockets import WebSocket
from uvicorn.protocols.utils import ClientDisconnected

from server.core.db import make_engine, make_session_factory
from server.core.migrate import upgrade
from server.live import store
from server.live.runner import LiveRunner


@pytest.fixture
def sessions(tmp_path):
    engine = make_engine(f"sqlite:///{tmp_path / 'live.db'}")
    upgrade(engine)
    yield make_session_factory(engine)
    engine.dispose()


def serve_until_the_first_send_fails(sessions, failure: Exception) -> store.LiveSessionRow:
    """One socket on a fresh session whose first message out raises `failure`; the session's row after."""
    with sessions() as s, s.begin():
        row, token = store.new_session(session=s, algorithm="coach", seed=1, label=None)
    incoming: list[dict] = [{"type": "websocket.connect"}]
    sent: list[dict] = []

    async def receive() -> dict:
        while not incoming:
            await asyncio.sleep(3600)  # the page says nothing more; the task is cancelled when the driver stops
        return incoming.pop(0)

    async def send(message: dict) -> None:
        sent.append(message)
        if message["type"] == "websocket.send":
            raise failure

    async def main() -> None:
        runner = LiveRunner(sessions, max_sessions=1)
        await runner.start()
        ws = WebSocket({"type": "websocket", "path": f"/ws/live/{row.id}", "headers": []}, receive, send)
        await asyncio.wait_for(runner.serve(ws, row.id, token), timeout=20)
        assert runner.drivers == {}
        await runner.stop()

    asyncio.run(main())
    assert [m["type"] for m in sent] == ["websocket.accept", "websocket.send"]  # nothing sent after the failure
    with sessions() as s:
        return store.find(session=s, session_id=row.id)


def errors(caplog) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == "coachlab.live" and r.levelno >= logging.ERROR]


def test_a_page_gone_under_a_send_stops_the_driver_quietly_and_frees_the_session(sessions, caplog):
    row = serve_until_the_first_send_fails(sessions, ClientDisconnected())  # starlette: WebSocketDisconnect(1006)
    assert errors(caplog) == []
    assert row.lease_owner is None  # released with the last batch


def test_a_send_that_fails_for_another_reason_is_logged_and_still_ends_the_socket(sessions, caplog):
    row = serve_until_the_first_send_fails(sessions, ValueError("a bug"))
    assert errors(caplog) == [f"live session {row.id}: sending failed"]
    assert row.lease_owner is None
