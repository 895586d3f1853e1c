"""A study's monitor and its event stream on a real server (SQLite and PostgreSQL)."""

from __future__ import annotations

import json
import threading
import time
from datetime import timedelta

import httpx
import pytest
from sqlalchemy import create_engine, text

from server.core.db import utcnow
from tests.factories import answer, answer_all, bearer, current_trial

WRONG = {"avoid": "The yellow square", "goal": "To the yellow square, as fast as possible"}


@pytest.fixture
def pilot(api, admin):
    assert api.post("/api/admin/studies", json={"slug": "pilot", "kind": "dog"}, headers=admin).status_code == 201
    assert api.patch("/api/admin/studies/pilot", json={"status": "open"}, headers=admin).status_code == 200
    return api


def join(api, slug="pilot", **ids) -> dict:
    r = api.post(f"/api/studies/{slug}/participants", json={"platform": "direct", **ids})
    assert r.status_code == 201, r.text
    return r.json()


def test_the_monitor_counts_places_and_lists_the_study(pilot, admin, live_server):
    api = pilot
    done, halfway, gone = join(api), join(api), join(api)
    other = join(api, "dog")  # another study's participant is never in pilot's monitor
    answer_all(api, done)
    r = api.post(f"/api/participants/{halfway['participant_id']}/comprehension",
                 json={"attempt": 1, "answers": WRONG}, headers=bearer(halfway["token"]))
    assert r.status_code == 201, r.text
    for _ in range(3):
        assert answer(api, halfway, current_trial(api, halfway), 5.0).status_code == 201
    current_trial(api, halfway)
    engine = create_engine(live_server.settings.database_url)
    with engine.begin() as conn:  # `gone` registered 11 minutes ago and was never seen since
        conn.execute(text("UPDATE participants SET started_at = :t WHERE id = :id"),
                     {"t": utcnow() - timedelta(minutes=11), "id": gone["participant_id"]})
    engine.dispose()
    m = api.get("/api/admin/studies/pilot/monitor", headers=admin).json()
    condition = lambda p: p["condition"]  # noqa: E731
    assert (m["study"], m["kind"], m["status"], m["inactive_minutes"]) == ("pilot", "dog", "open", 10.0)
    live = m["counts"]["live"]
    assert sum(c["started"] for c in live.values()) == 3 and sum(c["completed"] for c in live.values()) == 1
    assert m["counts"] == api.get("/api/admin/studies/pilot", headers=admin).json()["counts"]
    assert m["median_seconds"] is not None and m["median_seconds"] >= 0
    assert list(m["median_seconds_by"]["live"]) == [done["condition"]]
    assert [p["participant_id"] for p in m["present"]] == [halfway["participant_id"]]
    me = m["present"][0]
    assert (me["screen"], me["trial"], me["condition"], me["cohort"]) == ("trials", 4, halfway["condition"], "live")
    assert me["trials"] > 4 and me["phase"] in ("tutorial", "training") and me["idle_seconds"] < 60
    assert [p["participant_id"] for p in m["dropped"]] == [gone["participant_id"]] and m["dropped_count"] == 1
    assert m["dropped"][0]["idle_seconds"] >= 600 and condition(m["dropped"][0]) == gone["condition"]
    assert [(f["participant_id"], f["attempt"], f["item"], f["answer"]) for f in m["comprehension_failures"]] == [
        (halfway["participant_id"], 1, "avoid", "The yellow square")]
    assert m["comprehension_failures_more"] is False
    assert {a["item"] for a in m["questionnaire"]} == {"learning", "change", "dog_owner", "strategy"}
    assert {a["participant_id"] for a in m["questionnaire"]} == {done["participant_id"]}
    assert other["participant_id"] not in json.dumps(m)


def test_unknown_and_forbidden_monitors(api, admin):
    for path in ("/api/admin/studies/nowhere/monitor", "/api/admin/studies/nowhere/events"):
        r = api.get(path, headers=admin)
        assert (r.status_code, r.json()) == (404, {"detail": "no study has this slug"})
        assert api.get(path).status_code == 401


def test_a_robot_studys_monitor_says_the_phase_and_the_live_session(api, admin):
    me = join(api, "robot")
    m = api.get("/api/admin/studies/robot/monitor", headers=admin).json()
    [person] = m["present"]
    assert person["participant_id"] == me["participant_id"] and person["screen"] == "practice"
    assert person["live_session_id"] and person["live_step"] == 0


def read_events(url: str, headers: dict, into: list, stop: threading.Event) -> None:
    """Each `monitor` event's body and when it arrived, until `stop` (the stream is closed by the client
    at the next line: an event or the keep-alive comment)."""
    with httpx.Client(timeout=30) as client, \
            client.stream("GET", url, headers={**headers, "Accept": "text/event-stream"}) as r:
        assert r.status_code == 200 and r.headers["content-type"].startswith("text/event-stream")
        try:
            for line in r.iter_lines():
                if line.startswith("data: "):
                    into.append((time.monotonic(), json.loads(line[6:])))
                if stop.is_set():
                    return
        except httpx.HTTPError:
            if not stop.is_set():
                raise


def test_the_event_stream_sends_a_fresh_monitor_after_each_answer(pilot, admin, live_server):
    api, events, stop = pilot, [], threading.Event()
    reader = threading.Thread(target=read_events, daemon=True, args=(
        f"{live_server.url}/api/admin/studies/pilot/events", admin, events, stop))
    reader.start()
    deadline = time.monotonic() + 10
    while not events and time.monotonic() < deadline:
        time.sleep(0.05)
    assert events and events[0][1]["present"] == []
    me = join(api)
    seen = []
    for k in range(1, 4):
        assert answer(api, me, current_trial(api, me), 5.0).status_code == 201
        committed = time.monotonic()
        while time.monotonic() < committed + 10:  # a generous bound: the figure is docs/console-api.md's
            got = [(t, m) for t, m in events if m["present"] and m["present"][0]["trial"] == k + 1]
            if got:
                seen.append(got[0][0] - committed)
                break
            time.sleep(0.02)
        else:
            pytest.fail(f"no monitor showed answer {k}")
    stop.set()
    reader.join(timeout=10)
    assert len(seen) == 3 and not reader.is_alive()


def test_a_client_that_asks_for_no_stream_gets_the_first_event_and_the_end(pilot, admin):
    """curl's `Accept: */*`, a fuzzer's: one `monitor` event, then the response ends (an SSE client asks for
    text/event-stream and gets the stream, above)."""
    r = pilot.get("/api/admin/studies/pilot/events", headers={**admin, "Accept": "*/*"})
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/event-stream")
    assert r.text.startswith("event: monitor\ndata: ") and r.text.count("event: ") == 1
    assert json.loads(r.text.split("data: ", 1)[1])["study"] == "pilot"
