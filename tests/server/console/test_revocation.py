"""A collaborator token revoked while its monitor's event stream and a watch socket are open, on a real server
(SQLite and PostgreSQL): both end within RECHECK_S (the stream with a `refused` event, the socket with 4401),
and the admin's socket beside them goes on."""

from __future__ import annotations

import json
import secrets
import threading
import time

import httpx

from server.cli import main
from server.console.tokens import RECHECK_S
from tests.conftest import ADMIN_TOKEN
from tests.factories import LiveSocket, bearer
from tests.server.console.test_watch import Watch


def read_stream(url: str, headers: dict, into: list) -> None:
    """Every (event, data) of the stream until the server ends it, each with when it arrived."""
    with httpx.Client(timeout=30) as client, \
            client.stream("GET", url, headers={**headers, "Accept": "text/event-stream"}) as r:
        assert r.status_code == 200, r.read()
        event = "message"
        for line in r.iter_lines():
            if line.startswith("event: "):
                event = line[7:]
            elif line.startswith("data: "):
                into.append((time.monotonic(), event, json.loads(line[6:])))
    into.append((time.monotonic(), "end", None))


def test_a_revoked_token_ends_its_open_event_stream_and_watch_socket(live_server, api, admin, capsys):
    url = live_server.settings.database_url
    assert main(["token", "--database-url", url, "create", "--study", "robot", "--format", "json"]) == 0
    made = json.loads(capsys.readouterr().out)
    own = secrets.token_urlsafe(32)
    me = api.post("/api/robot-study/participants", json={"platform": "direct"}, headers=bearer(own))
    assert me.status_code == 201, me.text
    practice = api.get(f"/api/robot-study/participants/{me.json()['participant_id']}", headers=bearer(own)).json()["practice"]
    events: list = []
    reader = threading.Thread(target=read_stream, daemon=True, args=(
        f"{live_server.url}/api/admin/studies/robot/events", bearer(made["token"]), events))
    reader.start()
    with Watch(live_server.url, practice["session_id"], made["token"]) as theirs, \
            Watch(live_server.url, practice["session_id"], ADMIN_TOKEN) as mine, LiveSocket(live_server.url, practice):
        theirs.frame()
        mine.frame()
        deadline = time.monotonic() + 15
        while not events and time.monotonic() < deadline:
            time.sleep(0.05)
        assert [e for _, e, _ in events] == ["monitor"]
        assert main(["token", "--database-url", url, "revoke", made["id"]]) == 0
        revoked = time.monotonic()
        assert theirs.closed_with() == (4401, "missing or invalid token")
        closed = time.monotonic() - revoked
        reader.join(timeout=RECHECK_S + 10)
        assert not reader.is_alive()
        (at, refused, body), (_, end, _) = events[-2:]
        assert (refused, body, end) == ("refused", {"detail": "the admin token or a collaborator token required"}, "end")
        assert closed < RECHECK_S + 3 and at - revoked < RECHECK_S + 3  # asked every RECHECK_S; room for a busy machine
        step = mine.frame()["step"]
        assert mine.frame(lambda f: f["step"] > step)  # the admin's socket is still fed
    r = api.get("/api/admin/studies/robot/monitor", headers=bearer(made["token"]))
    assert (r.status_code, r.json()) == (401, {"detail": "the admin token or a collaborator token required"})
