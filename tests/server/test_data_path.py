"""What a participant or a stranger can send, and what the server stores and exports of it."""

from __future__ import annotations

import socket
import time

import httpx
import pytest
from sqlalchemy import create_engine, text

from analysis.load import read_csv
from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import bearer, current_trial, register


def summary_started(api, admin) -> int:
    return sum(c["started"] for c in api.get("/api/admin/summary", headers=admin).json()["conditions"].values())


@pytest.mark.parametrize("field, value", [
    ("episode", 2**63), ("episode", 2**31), ("step", 2**31), ("episode", True), ("step", -1), ("client_ms", 1e300),
])
def test_numbers_outside_a_column_are_422_and_store_nothing(api, admin, field, value):
    me = register(api)
    trial = current_trial(api, me)
    body = {"episode": trial["episode"], "step": trial["step"], "value": 1.0, field: value}
    reply = api.post(f"/api/participants/{me['participant_id']}/responses", json=body, headers=bearer(me["token"]))
    assert reply.status_code == 422 and reply.json()["detail"][0]["loc"] == ["body", field]
    assert current_trial(api, me)["index"] == 0
    assert api.get("/healthz").status_code == 200  # the connection and the server are fine


@pytest.mark.parametrize("value", ["A\x00B", "\r=1", "a\nb", "end\n", "x\u2028y", "tab\there", "\x85", "\u202eRTL"])
def test_ids_with_control_characters_are_refused(api, admin, value):
    reply = api.post("/api/participants", json={"platform": "mturk", "worker_id": "W1", "assignment_id": value})
    assert reply.status_code == 422
    assert "ids may not contain control characters or line breaks" in reply.text
    worker = api.post("/api/participants", json={"platform": "prolific", "worker_id": value, "study_id": "S"})
    assert worker.status_code == 422
    assert summary_started(api, admin) == 0


def test_a_cell_can_never_break_a_csv_row(api, admin, live_server, tmp_path):
    """Ids stored before they were checked (or by hand) still export one row per participant."""
    people = [register(api, "mturk", worker_id=f"W{i}", assignment_id=f"A{i}") for i in range(4)]
    nasty = ["\r=1", "two\nlines", "bell\x07", "sep\u2028arator"]
    engine = create_engine(live_server.settings.database_url)
    with engine.begin() as conn:
        for person, value in zip(people, nasty):
            conn.execute(text("UPDATE participants SET assignment_id = :v, hit_id = :v WHERE id = :id"),
                         {"v": value, "id": person["participant_id"]})
    engine.dispose()
    body = api.get("/api/admin/export/participants.csv", headers=admin).text
    (tmp_path / "participants.csv").write_text(body, encoding="utf-8")
    rows = read_csv(tmp_path / "participants.csv")
    assert len(rows) == 4 and len(body.splitlines()) == 5
    assert {r["assignment_id"] for r in rows} == {"\\x0d=1", "two\\x0alines", "bell\\x07", "sep\\u2028arator"}
    assert not any(c in body for c in "\r\x07\u2028")


def test_worker_ids_are_trimmed_and_fold_case_per_platform(api, admin):
    register(api, "mturk", worker_id="CaseWorker", assignment_id="A1")
    for again in ("caseworker", "CaseWorker ", " CASEWORKER"):
        reply = api.post("/api/participants", json={"platform": "mturk", "worker_id": again, "assignment_id": "A2"})
        assert (reply.status_code, reply.json()) == (409, {"detail": "already participated"}), again
    register(api, "prolific", worker_id="5F0A ", study_id="S")
    assert api.post("/api/participants", json={"platform": "prolific", "worker_id": "5f0a"}).status_code == 409
    register(api, "direct", worker_id="Kept")
    assert register(api, "direct", worker_id="kept")["participant_id"]  # a direct link's ids keep their case
    for blank in ("", " ", "\u3000"):
        reply = api.post("/api/participants", json={"platform": "mturk", "worker_id": blank, "assignment_id": "A"})
        assert reply.status_code == 422 and "worker_id is required" in reply.text, repr(blank)
    assert summary_started(api, admin) == 4


def test_admin_tokens_are_at_least_32_characters(tmp_path, capsys, monkeypatch):
    from server.cli import main

    with pytest.raises(ValueError, match="at least 32 characters"):
        Settings(admin_token="x" * 31)
    monkeypatch.setenv("COACHLAB_ADMIN_TOKEN", "eight888")
    assert main(["serve", "--database-url", f"sqlite:///{tmp_path / 's.db'}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "COACHLAB_ADMIN_TOKEN: String should have at least 32 characters" in err
    monkeypatch.delenv("COACHLAB_ADMIN_TOKEN")
    (tmp_path / "t.db.admin-token").write_text("short-stored-token\n")
    assert main(["serve", "--database-url", f"sqlite:///{tmp_path / 't.db'}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "shorter than 32 characters: delete the file" in err


def test_bodies_over_64_kb_are_refused_before_they_are_read(api, admin, live_server):
    with socket.create_connection(("127.0.0.1", live_server.port), timeout=10) as sock:
        sock.sendall(b"POST /api/participants HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                     b"Content-Length: 100000000\r\n\r\n{\"platform\"")  # 100 MB announced, 11 bytes sent
        start = time.monotonic()
        head = sock.recv(65536)
        assert time.monotonic() - start < 10
    assert head.startswith(b"HTTP/1.1 413") and b'{"detail":"request body over 64 KB"}' in head
    chunked = api.post("/api/participants", content=iter([b'{"platform": "direct", "x": "' + b"a" * 70_000 + b'"}']),
                       headers={"Content-Type": "application/json"})
    assert (chunked.status_code, chunked.json()) == (413, {"detail": "request body over 64 KB"})
    assert summary_started(api, admin) == 0


def test_a_body_that_is_not_utf8_is_400_and_the_connection_survives(api):
    me = register(api)
    reply = api.post(f"/api/participants/{me['participant_id']}/responses", content=b'{"episode": "\xff"}',
                     headers={**bearer(me["token"]), "Content-Type": "application/json"})
    assert (reply.status_code, reply.json()) == (400, {"detail": "There was an error parsing the body"})
    assert current_trial(api, me)["index"] == 0


def test_openapi_says_what_the_server_does(api):
    spec = api.get("/openapi.json").json()
    register_op = spec["paths"]["/api/participants"]["post"]
    assert {} in register_op["security"]  # the bearer token is optional here
    answer_op = spec["paths"]["/api/participants/{participant_id}/responses"]["post"]
    for op in (register_op, answer_op):
        assert {"400", "413", "422", "503"} <= set(op["responses"])
    assert "503" in spec["paths"]["/healthz"]["get"]["responses"]
    registration = spec["components"]["schemas"]["Registration"]
    assert registration["then"]["required"] == ["worker_id"]
    assert spec["components"]["schemas"]["Answer"]["properties"]["episode"]["maximum"] == 2**31 - 1


def test_an_answer_returns_what_the_trial_call_would(api):
    me = register(api)
    trial = current_trial(api, me)
    for _ in range(trial["total"]):
        reply = api.post(f"/api/participants/{me['participant_id']}/responses", headers=bearer(me["token"]),
                         json={"episode": trial["episode"], "step": trial["step"], "value": 3.0})
        assert reply.status_code == 201
        trial = reply.json()["next"]
        assert trial == current_trial(api, me)
    assert trial["phase"] in ("questionnaire", "done")


def test_reading_the_trial_waits_for_no_write_lock(api, live_server):
    """While another connection holds the write lock (SQLite) or the participant's row lock
    (PostgreSQL), serving an already-shown trial still answers at once."""
    me = register(api)
    first = current_trial(api, me)
    reply = api.post(f"/api/participants/{me['participant_id']}/responses", headers=bearer(me["token"]),
                     json={"episode": first["episode"], "step": first["step"], "value": 3.0})
    assert reply.json()["next"]["index"] == 1  # served, and marked shown, by the answer's reply
    engine = create_engine(live_server.settings.database_url)
    with engine.connect() as conn:
        if engine.dialect.name == "sqlite":
            conn.exec_driver_sql("BEGIN IMMEDIATE")
        else:
            conn.execute(text("SELECT id FROM participants WHERE id = :id FOR UPDATE"), {"id": me["participant_id"]})
        try:
            held = httpx.get(f"{live_server.url}/api/participants/{me['participant_id']}/trial",
                             headers=bearer(me["token"]), timeout=4)
        finally:
            conn.rollback()
    engine.dispose()
    assert held.status_code == 200 and held.json()["index"] == 1


def test_slow_request_headers_are_cut_off(tmp_path):
    settings = Settings(database_url=f"sqlite:///{tmp_path / 's.db'}", admin_token=ADMIN_TOKEN, header_timeout_s=1)
    with LiveServer(settings) as server:
        idle = [socket.create_connection(("127.0.0.1", server.port), timeout=10) for _ in range(20)]
        for sock in idle:
            sock.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\n")  # and never the blank line
        start = time.monotonic()
        assert all(sock.recv(1024) == b"" for sock in idle)  # closed by the server
        assert time.monotonic() - start < 8
        for sock in idle:
            sock.close()
        assert httpx.get(f"{server.url}/healthz").status_code == 200
