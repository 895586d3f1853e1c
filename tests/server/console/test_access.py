"""Who may use the console's API, on a real server (SQLite and PostgreSQL): the admin token, collaborator
tokens made by `coachlab token`, and everyone else refused on every admin route the OpenAPI document lists."""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from urllib.parse import quote, unquote

import httpx
import pytest
from sqlalchemy import create_engine, text
from websockets.sync.client import connect

from server.cli import main
from tests.conftest import free_port
from tests.factories import bearer, register

COACHLAB = str(Path(sys.executable).with_name("coachlab"))


@pytest.fixture
def token_cli(live_server, capsys):
    """Run `coachlab token ...` on the live server's database: (exit code, stdout, stderr)."""

    def run(*argv: str) -> tuple[int, str, str]:
        code = main(["token", "--database-url", live_server.settings.database_url, *argv])
        out, err = capsys.readouterr()
        return code, out, err

    return run


def make_token(token_cli, studies: str, label: str | None = None) -> dict:
    code, out, err = token_cli("create", "--study", studies, *(["--label", label] if label else []), "--format", "json")
    assert code == 0, err
    return json.loads(out)


@pytest.fixture
def two_studies(api, admin):
    for slug in ("pilot", "other"):
        assert api.post("/api/admin/studies", json={"slug": slug, "kind": "dog"}, headers=admin).status_code == 201
        assert api.patch(f"/api/admin/studies/{slug}", json={"status": "open"}, headers=admin).status_code == 200
    return api


def test_a_token_is_printed_once_stored_hashed_listed_and_revoked(two_studies, token_cli, live_server):
    code, out, _ = token_cli("create", "--study", "pilot,other", "--label", "Ann")
    assert code == 0
    token_id, token = re.search(r"^token (\w+) for pilot, other \(Ann\)$", out, re.M).group(1), out.splitlines()[1]
    assert re.fullmatch(r"ct\.[0-9a-f]{8}\.[A-Za-z0-9_-]{43}", token)  # 43 base64 characters: 256 random bits
    engine = create_engine(live_server.settings.database_url)
    with engine.connect() as conn:
        stored = conn.execute(text("SELECT * FROM collaborator_tokens")).mappings().one()
    engine.dispose()
    assert token.split(".")[2] not in json.dumps({k: str(v) for k, v in stored.items()})  # only its hash
    code, out, _ = token_cli("list", "--format", "json")
    listed = json.loads(out)
    assert [(t["id"], t["studies"], t["label"], t["revoked_at"]) for t in listed] == [(token_id, ["pilot", "other"], "Ann", None)]
    assert "token" not in listed[0]
    assert two_studies.get("/api/admin/whoami", headers=bearer(token)).json() == {
        "role": "collaborator", "studies": ["other", "pilot"]}
    assert token_cli("revoke", token_id) == (0, f"token {token_id} revoked\n", "")
    assert token_cli("revoke", token_id)[1] == f"token {token_id} revoked already\n"
    r = two_studies.get("/api/admin/whoami", headers=bearer(token))
    assert (r.status_code, r.json()) == (401, {"detail": "the admin token or a collaborator token required"})


@pytest.mark.parametrize("argv, reason", [
    (("create", "--study", "nowhere"), "coachlab: error: no study has this slug: nowhere\n"),
    (("create", "--study", ","), "coachlab: error: a collaborator token needs at least one study\n"),
    (("create", "--study", "dog", "--label", "x" * 201), "coachlab: error: label: at most 200 characters\n"),
    (("revoke", "deadbeef"), "coachlab: error: no collaborator token has this id: deadbeef\n"),
])
def test_bad_token_commands_exit_2_with_one_line_and_store_nothing(api, token_cli, argv, reason):
    assert token_cli(*argv) == (2, "", reason)
    assert json.loads(token_cli("list", "--format", "json")[1]) == []


def test_whoami_says_who_the_token_is(two_studies, admin, token_cli):
    assert two_studies.get("/api/admin/whoami", headers=admin).json() == {
        "role": "admin", "studies": ["dog", "other", "pilot", "robot"]}
    mine = make_token(token_cli, "pilot")["token"]
    assert two_studies.get("/api/admin/whoami", headers=bearer(mine)).json() == {"role": "collaborator",
                                                                                "studies": ["pilot"]}
    assert [s["slug"] for s in two_studies.get("/api/admin/studies", headers=bearer(mine)).json()] == ["pilot"]
    assert two_studies.get("/api/admin/whoami").status_code == 401


def fill(path: str, session_id: str) -> str:
    return (path.replace("{slug}", "pilot").replace("{file}", "responses.csv")
            .replace("{session_id}", session_id))


def status_of(api, method: str, url: str, body, headers) -> httpx.Response:
    """The response's status and (for a refusal) its body; a stream (the monitor's events) is not read."""
    with api.stream(method.upper(), url, json=body, headers=headers) as r:
        if r.status_code >= 400 or not r.headers.get("content-type", "").startswith("text/event-stream"):
            r.read()
        return r


ANY_RESEARCHER = {("/api/admin/whoami", "get"), ("/api/admin/studies", "get")}
"""Routes every researcher may call: each answers with what this token may see (tested above)."""


def test_every_admin_route_refuses_everyone_but_the_admin_and_the_studys_collaborators(two_studies, admin, token_cli):
    """Walk the OpenAPI document: every /api/admin route, with no token, a wrong one, a revoked one, a
    participant's, a live session's, a collaborator of another study; and a collaborator of `pilot` only where the route is pilot's."""
    api = two_studies
    spec = api.get("/openapi.json").json()
    live = api.post("/api/live-sessions", json={"algorithm": "coach"}, headers=admin).json()
    pilot = make_token(token_cli, "pilot", "mine")["token"]
    other = make_token(token_cli, "other")["token"]
    revoked = make_token(token_cli, "pilot")
    assert token_cli("revoke", revoked["id"])[0] == 0
    participant = api.post("/api/studies/pilot/participants", json={"platform": "direct"}).json()["token"]
    wrong = pilot[:-4] + ("AAAA" if not pilot.endswith("AAAA") else "BBBB")
    routes = [(path, method) for path, ops in spec["paths"].items() if path.startswith("/api/admin")
              for method in ops]
    assert len(routes) >= 20 and ("/api/admin/studies/{slug}/audit", "get") in routes
    for path, method in routes:
        url = fill(path, live["session_id"])
        body = {} if method in ("post", "patch") else None
        for who, headers, wanted in (("no token", {}, 401), ("a wrong token", bearer(wrong), 401),
                                     ("a revoked token", bearer(revoked["token"]), 401),
                                     ("a participant's token", bearer(participant), 401),
                                     ("a live session's token", bearer(live["token"]), 401),
                                     ("the admin token, mangled", bearer(admin["Authorization"][7:] + "x"), 401),
                                     ("another study's collaborator", bearer(other), 403)):
            if wanted == 403 and (path, method) in ANY_RESEARCHER:
                continue
            r = status_of(api, method, url, body, headers)
            assert (method, url, who, r.status_code) == (method, url, who, wanted), r.text
        r = status_of(api, method, url, body, bearer(pilot))
        of_pilot = ("{slug}" in path and not path.endswith("/copy")) or (path, method) in ANY_RESEARCHER
        if of_pilot:
            assert r.status_code not in (401, 403), (method, url, r.text)
        else:  # not tied to a study, or the default studies', or admin-only (create, copy)
            assert (method, url, r.status_code) == (method, url, 403), r.text


def test_a_collaborator_may_change_and_export_its_study_but_not_create_or_copy(two_studies, token_cli):
    api, mine = two_studies, bearer(make_token(token_cli, "pilot", "Ann")["token"])
    assert api.patch("/api/admin/studies/pilot", json={"status": "paused"}, headers=mine).json()["status"] == "paused"
    assert api.get("/api/admin/studies/pilot/export/responses.csv", headers=mine).status_code == 200
    r = api.post("/api/admin/studies", json={"slug": "mine", "kind": "dog"}, headers=mine)
    assert (r.status_code, r.json()) == (403, {"detail": "only the admin token may do this"})
    r = api.post("/api/admin/studies/pilot/copy", json={"slug": "mine"}, headers=mine)
    assert (r.status_code, r.json()) == (403, {"detail": "only the admin token may do this"})
    r = api.get("/api/admin/studies/other", headers=mine)
    assert (r.status_code, r.json()) == (403, {"detail": "this token may not see this study"})
    assert [s["slug"] for s in api.get("/api/admin/studies", headers=bearer(
        make_token(token_cli, "other")["token"])).json()] == ["other"]


def test_every_change_and_export_is_in_the_audit_log(api, admin, token_cli):
    assert api.post("/api/admin/studies", json={"slug": "pilot", "kind": "dog"}, headers=admin).status_code == 201
    for status in ("open", "paused", "open", "closed"):
        assert api.patch("/api/admin/studies/pilot", json={"status": status}, headers=admin).status_code == 200
    assert api.post("/api/admin/studies/pilot/copy", json={"slug": "again"}, headers=admin).status_code == 201
    made = make_token(token_cli, "pilot,again", "Ann")
    api.get("/api/admin/studies/pilot/export/participants.csv", headers=bearer(made["token"]))
    assert token_cli("revoke", made["id"])[0] == 0
    rows = api.get("/api/admin/studies/pilot/audit", headers=admin).json()
    cli = rows[-1]["actor"]
    assert cli.startswith("cli ")
    collaborator = f"collaborator {made['id']} (Ann)"
    assert [(r["actor"], r["action"], r["study"]) for r in rows] == [
        ("admin", "create", "pilot"), ("admin", "open", "pilot"), ("admin", "pause", "pilot"),
        ("admin", "open", "pilot"), ("admin", "close", "pilot"), ("admin", "copy", "pilot"),
        (cli, "token-create", "pilot"), (collaborator, "export", "pilot"), (cli, "token-revoke", "pilot")]
    assert rows[5]["detail"] == {"to": "again"} and rows[7]["detail"] == {"files": ["participants.csv"]}
    assert all(r["at"] for r in rows) and len({r["id"] for r in rows}) == len(rows)
    again = api.get("/api/admin/studies/again/audit", headers=admin).json()
    assert [r["action"] for r in again] == ["create", "token-create", "token-revoke"]
    assert again[0]["detail"] == {"kind": "dog", "copy_of": "pilot"}
    r = api.get("/api/admin/studies/nowhere/audit", headers=admin)
    assert (r.status_code, r.json()) == (404, {"detail": "no study has this slug"})


def test_the_cli_writes_its_changes_and_exports_to_the_audit_log(api, admin, live_server, tmp_path, capsys):
    url = live_server.settings.database_url
    assert main(["study", "--database-url", url, "create", "pilot", "--kind", "dog"]) == 0
    assert main(["study", "--database-url", url, "open", "pilot"]) == 0
    assert main(["export", "--study", "pilot", "--out", str(tmp_path), "--database-url", url]) == 0
    capsys.readouterr()
    rows = api.get("/api/admin/studies/pilot/audit", headers=admin).json()
    assert [(r["action"], r["actor"].startswith("cli ")) for r in rows] == [("create", True), ("open", True),
                                                                           ("export", True)]
    assert rows[2]["detail"]["files"] == sorted(p.name for p in tmp_path.iterdir())


@pytest.mark.slow
def test_serve_prints_the_console_url_with_the_admin_token_and_logs_no_token(tmp_path):
    """`coachlab serve` as `make run` starts it (no COACHLAB_ variables: the token is made and kept): its
    Console line opens /console/ with the admin token it printed, and that token is the admin; the server's
    log names the sockets with `token=...`, never the admin's or a live session's token."""
    port, log = free_port(), tmp_path / "serve.log"
    env = {k: v for k, v in os.environ.items() if not k.startswith("COACHLAB_")}
    proc = subprocess.Popen([COACHLAB, "serve", "--port", str(port), "--database-url", f"sqlite:///{tmp_path / 's.db'}"],
                            stdout=log.open("wb"), stderr=subprocess.STDOUT, env=env, cwd=tmp_path)
    try:
        deadline = time.monotonic() + 90  # a busy shared machine can take that long to import and start
        while "Console:" not in log.read_text(errors="replace") and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        printed = log.read_text(errors="replace")
        token = re.search(r"^Admin token: +(\S+)", printed, re.M).group(1)
        console = re.search(r"^Console: +(\S+)$", printed, re.M).group(1)
        address, _, fragment = console.partition("#")
        assert address == f"http://127.0.0.1:{port}/console/" and unquote(fragment.removeprefix("token=")) == token
        while time.monotonic() < deadline:
            with contextlib.suppress(httpx.TransportError):
                r = httpx.get(f"http://127.0.0.1:{port}/api/admin/whoami", headers=bearer(token), timeout=2)
                break
            time.sleep(0.1)
        assert (r.status_code, r.json()["role"]) == (200, "admin")
        made = httpx.post(f"http://127.0.0.1:{port}/api/live-sessions", json={"algorithm": "coach"}, timeout=30).json()
        with connect(f"ws://127.0.0.1:{port}/ws/watch/{made['session_id']}?token={quote(token, safe='')}",
                     open_timeout=20) as ws:
            ws.send('{"type": "pause"}')
            assert json.loads(ws.recv(timeout=15))["detail"] == "watching is read-only"
        with connect(f"ws://127.0.0.1:{port}/ws/live/{made['session_id']}?token={made['token']}", open_timeout=20) as ws:
            assert json.loads(ws.recv(timeout=15))["type"] == "frame"
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    logged = log.read_text(errors="replace")
    assert f"/ws/watch/{made['session_id']}?token=..." in logged and f"/ws/live/{made['session_id']}?token=..." in logged
    after = logged[logged.index("Uvicorn running"):]  # the tokens are in the lines serve printed, and nowhere after
    assert token not in after and quote(token, safe="") not in after and made["token"] not in after
