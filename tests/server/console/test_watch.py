"""WS /ws/watch/{session_id}: a researcher watches a live session read-only, on a real server (SQLite and
PostgreSQL), and on PostgreSQL from another `coachlab serve` process than the one driving it."""

from __future__ import annotations

import csv
import io
import json
import secrets
import signal

import httpx
import pytest
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from server.cli import main
from tests.conftest import ADMIN_TOKEN, free_port, fresh_postgres_database
from tests.factories import LiveSocket, bearer, live_session, settled
from tests.server.test_serve_crash import CRASH_ADMIN, start_server


class Watch:
    """A console page's side of /ws/watch/{id}: read frames, presses and errors; send what a watcher should not."""

    def __init__(self, base_url: str, session_id: str, token: str | None):
        query = f"?token={token}" if token is not None else ""
        self.ws = connect(f"{base_url.replace('http://', 'ws://')}/ws/watch/{session_id}{query}", open_timeout=20,
                          legacy=True)
        self.got: list[dict] = []

    def __enter__(self) -> "Watch":
        return self

    def __exit__(self, *exc) -> None:
        self.ws.close()

    def until(self, check, timeout: float = 15.0) -> dict:
        while True:
            m = json.loads(self.ws.recv(timeout=timeout))
            self.got.append(m)
            if check(m):
                return m

    def frame(self, check=lambda f: True) -> dict:
        return self.until(lambda m: m["type"] == "frame" and check(m))

    def closed_with(self) -> tuple[int, str]:
        try:
            while True:
                self.ws.recv(timeout=15)
        except ConnectionClosed as exc:
            return exc.rcvd.code, exc.rcvd.reason


def without_camera(frame: dict) -> dict:
    return {k: v for k, v in frame.items() if k != "camera"}


def stored_feedback(client, session_id: str, admin_token: str) -> list[dict]:
    text = client.get("/api/admin/export/live_events.csv", headers=bearer(admin_token)).text
    return [r for r in csv.DictReader(io.StringIO(text)) if r["session_id"] == session_id and r["kind"] == "feedback"]


def test_a_watcher_gets_the_drivers_frames_and_presses_and_changes_nothing(live_server, api):
    made = live_session(api, seed=3)
    sid = made["session_id"]
    with Watch(live_server.url, sid, ADMIN_TOKEN) as early:  # before anyone drives: it waits, it does not drive
        with LiveSocket(live_server.url, made) as driver:  # and the driver is not refused (4409)
            assert early.frame()["step"] >= 0
            driver.frame(lambda f: f["step"] >= 10)
            with Watch(live_server.url, sid, ADMIN_TOKEN) as late:
                first = late.frame()
                assert "camera" in first  # a watcher joining mid-session gets the camera at once
                driver.send(type="feedback", value=1)
                ack = driver.until(lambda m: m["type"] == "ack")
                for w in (early, late):
                    press = w.until(lambda m: m["type"] == "press")
                    assert press == {"type": "press", "value": 1, "step": ack["step"], "credited_step": ack["step"] - 6}
                late.ws.send(json.dumps({"type": "feedback", "value": 4}))
                late.ws.send("not json")
                late.ws.send(json.dumps({"type": "pause"}))
                errors = [late.until(lambda m: m["type"] == "error") for _ in range(3)]
                assert errors == [{"type": "error", "detail": "watching is read-only", "of": of}
                                  for of in ("feedback", None, "pause")]
                seen = late.frame(lambda f: f["step"] >= ack["step"] + 30)
                assert not seen["paused"]  # the watcher's pause went nowhere
            after = driver.frame(lambda f: f["step"] >= seen["step"] + 10)  # the driver drives on, unharmed
            assert not after["paused"] and not driver.errors
            early.frame(lambda f: f["step"] >= after["step"])
    sent = {f["step"]: without_camera(f) for f in driver.frames}
    watched = [without_camera(m) for m in early.got + late.got if m["type"] == "frame" and m["step"] in sent]
    assert len(watched) >= 30 and all(sent[f["step"]] == f for f in watched)  # the driver's own frames
    settled(api, sid, ADMIN_TOKEN)
    assert [int(float(r["value"])) for r in stored_feedback(api, sid, ADMIN_TOKEN)] == [1]  # the driver's press only
    status = api.get(f"/api/live-sessions/{sid}", headers=bearer(made["token"])).json()
    assert status["feedback"] == {"+1": 1, "+4": 0, "-1": 0} and not status["paused"]


def test_who_may_watch(live_server, api, admin, capsys):
    def token(studies: str) -> dict:
        assert main(["token", "--database-url", live_server.settings.database_url, "create", "--study", studies,
                     "--format", "json"]) == 0
        return json.loads(capsys.readouterr().out)

    assert api.post("/api/admin/studies", json={"slug": "pilot", "kind": "dog"}, headers=admin).status_code == 201
    loose = live_session(api, seed=1)
    own = secrets.token_urlsafe(32)
    me = api.post("/api/robot-study/participants", json={"platform": "direct"}, headers=bearer(own))
    assert me.status_code == 201, me.text
    practice = api.get(f"/api/robot-study/participants/{me.json()['participant_id']}", headers=bearer(own)).json()["practice"]
    robot, pilot, revoked = token("robot"), token("pilot"), token("robot")
    assert main(["token", "--database-url", live_server.settings.database_url, "revoke", revoked["id"]]) == 0
    study_session = practice["session_id"]
    for who, sid, tok, code, reason in (
            ("no token", study_session, None, 4401, "missing or invalid token"),
            ("the session's own token", study_session, practice["token"], 4401, "missing or invalid token"),
            ("a participant's token", study_session, own, 4401, "missing or invalid token"),
            ("a revoked collaborator", study_session, revoked["token"], 4401, "missing or invalid token"),
            ("a collaborator's token, a wrong secret", study_session, robot["token"][:-4] + (
                "AAAA" if not robot["token"].endswith("AAAA") else "BBBB"), 4401, "missing or invalid token"),
            ("the admin token, mangled", study_session, ADMIN_TOKEN + "x", 4401, "missing or invalid token"),
            ("another study's collaborator", study_session, pilot["token"], 4403, "this token may not see this study"),
            ("a collaborator, a session of no study", loose["session_id"], robot["token"], 4403,
             "this token may not see this study"),
            ("the admin, an unknown session", "0123456789abcdef", ADMIN_TOKEN, 4404, "unknown live session")):
        with Watch(live_server.url, sid, tok) as w:
            assert (who, w.closed_with()) == (who, (code, reason))
    with Watch(live_server.url, study_session, robot["token"]) as w, LiveSocket(live_server.url, practice) as driver:
        step = driver.frame(lambda f: f["step"] >= 3)["step"]
        assert w.frame(lambda f: f["step"] >= step)["step"] >= step  # the study's collaborator watches


@pytest.mark.slow
def test_a_watcher_on_another_worker_process_gets_the_frames_on_postgresql(postgres_server, tmp_path):
    """Two `coachlab serve` processes on one database: the driver on one, the watcher on the other (LISTEN/NOTIFY)."""
    url, drop = fresh_postgres_database(postgres_server)
    ports = free_port(), free_port()
    driving = start_server(url, ports[0], tmp_path / "a.log")
    watching = start_server(url, ports[1], tmp_path / "b.log")
    try:
        a, b = (f"http://127.0.0.1:{p}" for p in ports)
        with httpx.Client(base_url=a, timeout=30) as client:
            made = live_session(client, seed=4)
            health = [httpx.get(f"{u}/api/admin/live-stats", headers=bearer(CRASH_ADMIN)).json()["worker"] for u in (a, b)]
            assert health[0] != health[1]  # two worker processes
            with Watch(b, made["session_id"], CRASH_ADMIN) as w, LiveSocket(a, made) as driver:
                first = w.frame()
                assert "camera" in first
                driver.frame(lambda f: f["step"] >= 10)
                driver.send(type="feedback", value=-1)
                ack = driver.until(lambda m: m["type"] == "ack")
                press = w.until(lambda m: m["type"] == "press")
                assert press == {"type": "press", "value": -1, "step": ack["step"], "credited_step": ack["step"] - 6}
                last = w.frame(lambda f: f["step"] >= ack["step"] + 20)
                driver.frame(lambda f: f["step"] >= last["step"])
            sent = {f["step"]: without_camera(f) for f in driver.frames}
            watched = [without_camera(m) for m in w.got if m["type"] == "frame" and m["step"] in sent]
            assert len(watched) >= 20 and all(sent[f["step"]] == f for f in watched) and last["step"] in sent
            stats = httpx.get(f"{b}/api/admin/live-stats", headers=bearer(CRASH_ADMIN)).json()
            assert stats["sessions"] == 0 and stats["ticks"] == 0  # the watcher's worker never drove it
    finally:
        for proc in (driving, watching):
            proc.send_signal(signal.SIGTERM)
            proc.wait(timeout=30)
        drop()
