"""The live sessions' HTTP API on SQLite and PostgreSQL: create, read, who may create, admin listing and exports."""

from __future__ import annotations

import csv
import io
import json
import socket

import httpx
import pytest
from starlette.requests import Request

from server.core.app import create_app
from server.core.config import Settings
from server.live.routes import check_may_create
from server.live.schemas import LIVE_CREATE, LIVE_CREATE_ADMIN
from tests.conftest import ADMIN_TOKEN, LiveServer, unavailable
from tests.factories import bearer, live_session, register


@pytest.fixture
def client(live_server):
    with httpx.Client(base_url=live_server.url, timeout=30) as c:
        yield c


def listing(client) -> list[dict]:
    r = client.get("/api/admin/live-sessions", headers=bearer(ADMIN_TOKEN))
    assert r.status_code == 200
    return r.json()


def test_create_then_read_with_the_token(client):
    made = live_session(client, "tamer", seed=5, label="pilot 1")
    assert set(made) == {"session_id", "token"}
    r = client.get(f"/api/live-sessions/{made['session_id']}", headers=bearer(made["token"]))
    assert r.status_code == 200
    assert r.json() == {"session_id": made["session_id"], "algorithm": "tamer", "step": 0, "t": 0.0, "paused": False,
                        "mode": "train", "feedback": {"+1": 0, "+4": 0, "-1": 0}, "arena": 4.0}
    assert client.get(f"/api/live-sessions/{made['session_id']}", headers=bearer(ADMIN_TOKEN)).status_code == 200
    mine = [s for s in listing(client) if s["session_id"] == made["session_id"]]
    assert [(s["seed"], s["label"], s["driven"]) for s in mine] == [(5, "pilot 1", False)]
    assert live_session(client)["session_id"] != made["session_id"]  # no seed: the server picks one


def test_reading_needs_the_sessions_token(client):
    made = live_session(client)
    other = live_session(client)
    for headers in ({}, bearer("nonsense"), bearer(other["token"])):
        r = client.get(f"/api/live-sessions/{made['session_id']}", headers=headers)
        assert (r.status_code, r.json()) == (401, {"detail": "missing or invalid token"})
    r = client.get("/api/live-sessions/0123456789abcdef", headers=bearer(made["token"]))
    assert (r.status_code, r.json()) == (404, {"detail": "unknown live session"})


@pytest.mark.parametrize("body", [
    {}, {"algorithm": "sarsa"}, {"algorithm": "coach", "seed": -1}, {"algorithm": "coach", "seed": "3"},
    {"algorithm": "coach", "seed": 2**31}, {"algorithm": "coach", "seed": 1.5}, {"algorithm": "coach", "label": "x" * 129},
    {"algorithm": "coach", "alpha": 0.3}, {"algorithm": True}, {"algorithm": "coach", "reading": "code"},
    {"algorithm": "coach", "reading": None},
])
def test_bad_bodies_are_422_and_create_nothing(client, body):
    before = len(listing(client))
    r = client.post("/api/live-sessions", json=body)
    assert r.status_code == 422
    assert len(listing(client)) == before


def test_the_admin_listing_and_exports_need_the_admin_token(client):
    for path in ("/api/admin/live-sessions", "/api/admin/export/live_sessions.csv", "/api/admin/export/live_events.csv"):
        assert client.get(path).status_code == 401
    made = live_session(client, seed=9)
    rows = list(csv.DictReader(io.StringIO(client.get("/api/admin/export/live_sessions.csv", headers=bearer(ADMIN_TOKEN)).text)))
    row = next(r for r in rows if r["session_id"] == made["session_id"])
    assert (row["algorithm"], row["seed"], row["step"], row["events"]) == ("coach", "9", "0", "0")
    assert '"delay": 6' in row["agent_config"]
    assert (row["reading"], json.loads(row["robot_config"])["features"]) == ("paper", "paper")


def test_a_session_made_under_the_authors_reading_stores_their_learner_and_robot(client):
    made = live_session(client, seed=10, reading="authors")
    rows = csv.DictReader(io.StringIO(client.get("/api/admin/export/live_sessions.csv", headers=bearer(ADMIN_TOKEN)).text))
    row = next(r for r in rows if r["session_id"] == made["session_id"])
    coach, robot = json.loads(row["agent_config"]), json.loads(row["robot_config"])
    assert row["reading"] == "authors"
    assert (coach["greedy"], coach["delay"], coach["trace"], coach["lambdas"]) == (True, 5, "replacing", [0.95, 0.95])
    assert (robot["features"], robot["forward_speed"], robot["command_period"]) == ("tiles", 0.1, 0.2)


def scope_request(server: str, client: str, settings: Settings) -> Request:
    """A request as uvicorn hands it to the app: the socket's local (server) and peer (client) addresses."""
    app = create_app(settings)
    return Request({"type": "http", "server": (server, 8000), "client": (client, 50000), "app": app, "headers": []})


@pytest.mark.parametrize("server, client, open_", [
    ("127.0.0.1", "127.0.0.1", True), ("::1", "::1", True),
    ("192.0.2.2", "192.0.2.9", False), ("127.0.0.1", "203.0.113.5", False),  # a proxy that forwarded the real client
])
def test_auto_is_open_only_from_loopback_to_loopback(server, client, open_):
    request = scope_request(server, client, Settings(live_create="auto", admin_token=ADMIN_TOKEN))
    if open_:
        check_may_create(request, None, None)
    else:
        with pytest.raises(Exception, match="admin token or a participant's token"):
            check_may_create(request, None, None)
        check_may_create(request, None, ADMIN_TOKEN)


def outward_address() -> str:
    """This machine's address on its network (no packet is sent)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(("192.0.2.1", 9))
            return s.getsockname()[0]
        except OSError:
            return "127.0.0.1"


def test_away_from_loopback_creating_needs_the_admin_or_a_participants_token(tmp_path):
    host = outward_address()
    if host.startswith("127."):
        unavailable("this machine has no network address besides loopback")
    settings = Settings(database_url=f"sqlite:///{tmp_path / 'live.db'}", admin_token=ADMIN_TOKEN)
    with LiveServer(settings, host=host) as server, httpx.Client(base_url=server.url, timeout=30) as c:
        r = c.post("/api/live-sessions", json={"algorithm": "coach"})
        assert (r.status_code, r.json()) == (401, {"detail": "live sessions need the admin token or a participant's token"})
        assert c.post("/api/live-sessions", json={"algorithm": "coach"}, headers=bearer("guess")).status_code == 401
        assert c.post("/api/live-sessions", json={"algorithm": "coach"}, headers=bearer(ADMIN_TOKEN)).status_code == 201
        participant = register(c)
        assert c.post("/api/live-sessions", json={"algorithm": "tamer"}, headers=bearer(participant["token"])).status_code == 201


def test_admin_only_creation_refuses_participants(tmp_path):
    settings = Settings(database_url=f"sqlite:///{tmp_path / 'live.db'}", admin_token=ADMIN_TOKEN, live_create="admin")
    with LiveServer(settings) as server, httpx.Client(base_url=server.url, timeout=30) as c:
        participant = register(c)
        r = c.post("/api/live-sessions", json={"algorithm": "coach"}, headers=bearer(participant["token"]))
        assert (r.status_code, r.json()) == (401, {"detail": "live sessions need the admin token"})
        assert c.post("/api/live-sessions", json={"algorithm": "coach"}, headers=bearer(ADMIN_TOKEN)).status_code == 201


@pytest.mark.parametrize("rule, anonymous", [("auto", 201), ("open", 201), ("token", 401), ("admin", 401)])
def test_the_document_says_who_may_create_a_live_session(tmp_path, rule, anonymous):
    """On loopback: COACHLAB_LIVE_CREATE=auto and open take no token, token and admin refuse none; the
    document's security has the empty alternative where that is so, and its 401 says the refusal."""
    settings = Settings(database_url=f"sqlite:///{tmp_path / 'live.db'}", admin_token=ADMIN_TOKEN, live_create=rule)
    with LiveServer(settings) as server, httpx.Client(base_url=server.url, timeout=30) as c:
        operation = c.get("/openapi.json").json()["paths"]["/api/live-sessions"]["post"]
        r = c.post("/api/live-sessions", json={"algorithm": "coach"})
        assert r.status_code == anonymous, r.text
        assert ({} in operation["security"]) == (anonymous == 201)
        assert {"HTTPBearer": []} in operation["security"] or rule == "open"
        refusal = {"auto": LIVE_CREATE, "token": LIVE_CREATE, "admin": LIVE_CREATE_ADMIN}.get(rule)  # auto: away from loopback
        if anonymous == 401:
            assert r.json() == {"detail": refusal}
        documented = operation["responses"].get("401")
        assert (documented and documented["content"]["application/json"]["example"]) == (refusal and {"detail": refusal})
        assert f"(COACHLAB_LIVE_CREATE={rule})" in operation["description"]
        assert c.post("/api/live-sessions", json={"algorithm": "coach"}, headers=bearer(ADMIN_TOKEN)).status_code == 201
