"""GET /api/admin/live-sessions/{id}/timeline on a real server (SQLite and PostgreSQL): a session driven over
its socket, then its timeline against the stored log, a re-run of the session written here tick by tick,
and who may read it."""

from __future__ import annotations

import csv
import io
import json
import secrets

import httpx
import pytest
from sqlalchemy import create_engine
from sqlalchemy.orm import Session

from server.cli import main
from server.console import timeline
from server.console.schemas import Timeline
from server.core.config import Settings
from server.live import store
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import LiveSocket, bearer, live_session, offline_session, settled, stored_timeline

ACTIONS = ["forward", "backward", "rotate_cw", "rotate_ccw", "nothing"]


def drive(live_server, client, seed: int) -> dict:
    """A COACH session: presses at about steps 20, 40 and 60, a pause and a resume, then a last press."""
    made = live_session(client, seed=seed)
    with LiveSocket(live_server.url, made) as ws:
        for value, at in ((1, 20), (4, 40), (-1, 60)):
            ws.frame(lambda f, at=at: f["step"] >= at)
            ws.send(type="feedback", value=value)
            ws.until(lambda m: m["type"] == "ack")
        ws.send(type="pause")
        ws.frame(lambda f: f["paused"])
        ws.send(type="resume")
        step = ws.frame(lambda f: not f["paused"])["step"]
        ws.frame(lambda f: f["step"] >= step + 15)
        ws.send(type="feedback", value=1)
        ws.until(lambda m: m["type"] == "ack")
        ws.frame(lambda f: f["step"] >= step + 25)
    settled(client, made["session_id"], ADMIN_TOKEN)
    return made


def rerun(database_url: str, session_id: str) -> tuple[list, dict, int]:
    """The stored session re-run here, one LiveSession.tick at a time (not study.live.replay): each decision's
    (action, probs) and, per press step, the policy at its credited decision after the update."""
    engine = create_engine(database_url)
    with Session(engine) as session:
        row = store.find(session=session, session_id=session_id)
        events, actions = store.stored_log(session=session, row=row)
        live, upto = store.build(row), row.step
    engine.dispose()
    by_step: dict[int, list] = {}
    for e in events:
        by_step.setdefault(e.step, []).append(e.event)
    decisions, after, features = [], {}, {}
    while live.step < upto:
        pending = by_step.pop(live.step, [])
        features[live.step + 1] = live.env.features()
        frame = live.tick(pending)
        decisions.append((ACTIONS[frame.action], [round(p, 6) for p in frame.probs]))
        for o in frame.outcomes:
            if o.event.kind == "feedback" and o.credited_step is not None:
                after[o.step] = [round(float(p), 6) for p in live.agent.probs(features[o.credited_step])]
    assert [ACTIONS[a] for a in actions] == [a for a, _ in decisions]
    return decisions, after, upto


def stored_presses(client, session_id: str) -> list[dict]:
    text = client.get("/api/admin/export/live_events.csv", headers=bearer(ADMIN_TOKEN)).text
    return [r for r in csv.DictReader(io.StringIO(text)) if r["session_id"] == session_id and r["kind"] == "feedback"]


def test_the_timeline_is_the_replay_of_the_stored_session(live_server, api, admin, capsys):
    made = drive(live_server, api, seed=5)
    sid = made["session_id"]
    r = api.get(f"/api/admin/live-sessions/{sid}/timeline", headers=admin)
    assert r.status_code == 200, r.text
    got = r.json()
    assert Timeline.model_validate(got).model_dump(mode="json") == got  # the schema the OpenAPI document gives, exactly
    decisions, after, upto = rerun(live_server.settings.database_url, sid)
    assert [d["step"] for d in got["decisions"]] == list(range(1, upto + 1))
    assert [(d["action"], d["probs"]) for d in got["decisions"]] == decisions
    assert all(d["t"] == pytest.approx(d["step"] * 0.033, abs=1e-3) for d in got["decisions"])
    assert {"x", "y", "heading"} == set(got["decisions"][-1]["robot"])
    stored = stored_presses(api, sid)
    assert len(stored) == 4 and len(got["presses"]) == 4
    for press, row in zip(got["presses"], stored):
        assert (press["step"], press["value"], press["credited_step"], press["probs_before"]) == (
            int(row["step"]), int(float(row["value"])), int(row["credited_step"]), json.loads(row["probs"]))
        assert press["credited_step"] == press["step"] - 6  # Real-time COACH's d = 6: a press at s credited at s - d
        assert press["probs_after"] == after[press["step"]]
        assert press["reach"][1] == press["credited_step"] and press["reach"][0] < press["credited_step"]
    assert any(p["probs_after"] != p["probs_before"] for p in got["presses"])  # the updates moved the policy
    resumed = got["presses"][-1]  # after the pause the trace starts afresh: its reach stops at the bout's start
    paused_at = max(p["step"] for p in got["presses"][:3])
    assert resumed["reach"][0] > paused_at
    assert main(["replay", sid, "--database-url", live_server.settings.database_url]) == 0
    assert f"replayed {sid}: {upto} decisions" in capsys.readouterr().out
    again = api.get(f"/api/admin/live-sessions/{sid}/timeline", headers=admin)
    assert again.json() == got


def test_a_timeline_is_the_admins_or_its_studys_collaborators(live_server, api, admin, capsys):
    def token(studies: str) -> str:
        assert main(["token", "--database-url", live_server.settings.database_url, "create", "--study", studies,
                     "--format", "json"]) == 0
        return json.loads(capsys.readouterr().out)["token"]

    assert api.post("/api/admin/studies", json={"slug": "pilot", "kind": "dog"}, headers=admin).status_code == 201
    loose = live_session(api, seed=1)["session_id"]  # no study's
    own = secrets.token_urlsafe(32)
    me = api.post("/api/robot-study/participants", json={"platform": "direct"}, headers=bearer(own))
    assert me.status_code == 201, me.text
    mine = me.json()
    practice = api.get(f"/api/robot-study/participants/{mine['participant_id']}", headers=bearer(own)).json()["practice"]
    robot, pilot = bearer(token("robot")), bearer(token("pilot"))
    url = "/api/admin/live-sessions/{}/timeline".format
    assert api.get(url(practice["session_id"]), headers=robot).json() == {"decisions": [], "presses": []}
    for who, sid, headers, status, detail in (
            ("no token", loose, {}, 401, "the admin token or a collaborator token required"),
            ("the session's own token", practice["session_id"], bearer(practice["token"]), 401,
             "the admin token or a collaborator token required"),
            ("a participant's token", practice["session_id"], bearer(mine["token"]), 401,
             "the admin token or a collaborator token required"),
            ("another study's collaborator", practice["session_id"], pilot, 403, "this token may not see this study"),
            ("a collaborator, a session of no study", loose, robot, 403, "this token may not see this study"),
            ("the admin, an unknown session", "0123456789abcdef", admin, 404, "unknown live session")):
        r = api.get(url(sid), headers=headers)
        assert (who, r.status_code, r.json()) == (who, status, {"detail": detail})
    assert api.get(url(loose), headers=admin).status_code == 200


def test_a_released_session_has_its_timeline_made_and_stored_and_the_replay_reads_it(fresh_database_url):
    """With prepare_replays (the default of `coachlab serve`): a session released by its page, and one another
    worker stored, each get their timeline stored by the app's sweep, equal to the re-run's; the route sends the
    stored one; a log that does not replay is stored as such and answered 409 without a re-run."""
    with LiveServer(Settings(database_url=fresh_database_url, admin_token=ADMIN_TOKEN, prepare_replays=True)) as server, \
            httpx.Client(base_url=server.url, timeout=60) as client:
        admin = bearer(ADMIN_TOKEN)
        released = drive(server, client, seed=7)["session_id"]
        other = offline_session(fresh_database_url, seed=8, seconds=10)
        for sid in (released, other):
            key, body = stored_timeline(fresh_database_url, sid)
            engine = create_engine(fresh_database_url)
            with Session(engine) as session:
                assert timeline.encoded(timeline.read(session=session, session_id=sid)) == body
            engine.dispose()
            assert len(json.loads(body)["decisions"]) == key[0]
            served = client.get(f"/api/admin/live-sessions/{sid}/timeline", headers=admin)
            assert (served.status_code, served.content) == (200, body)
        broken = offline_session(fresh_database_url, seed=9, seconds=3, stored_seed=10)
        assert stored_timeline(fresh_database_url, broken)[1] is None
        r = client.get(f"/api/admin/live-sessions/{broken}/timeline", headers=admin)
        assert (r.status_code, r.json()) == (409, {"detail": timeline.REPLAY_DIFFERS})
