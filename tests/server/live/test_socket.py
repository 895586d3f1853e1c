"""The live socket over a real WebSocket on a real uvicorn (SQLite and PostgreSQL): frames, messages, closes."""

from __future__ import annotations

import base64
import csv
import io
import json
import logging
import socket
import struct
import time

import httpx
import pytest
from PIL import Image
from sqlalchemy import create_engine, text

from server.cli import main
from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import LiveSocket, bearer, live_session, settled

ACTIONS = ["forward", "backward", "rotate_cw", "rotate_ccw", "nothing"]


@pytest.fixture
def client(live_server):
    with httpx.Client(base_url=live_server.url, timeout=30) as c:
        yield c


def events(client, session_id: str) -> list[dict]:
    """The session's stored events, once its driver has stored its last batch."""
    assert not settled(client, session_id, ADMIN_TOKEN)["driven"]
    text_ = client.get("/api/admin/export/live_events.csv", headers=bearer(ADMIN_TOKEN)).text
    return [r for r in csv.DictReader(io.StringIO(text_)) if r["session_id"] == session_id]


@pytest.mark.slow
def test_frames_carry_the_scene_the_policy_and_now_and_then_the_camera(live_server, client):
    made = live_session(client, seed=1)
    with LiveSocket(live_server.url, made) as ws:
        # the client offers per-message compression (as browsers do); the server declines it (docs/live.md, Speed)
        assert "permessage-deflate" in ws.ws.request.headers["Sec-WebSocket-Extensions"]
        assert "Sec-WebSocket-Extensions" not in ws.ws.response.headers
        first = ws.frame()
        assert first["step"] == 0 and first["action"] is None and "camera" in first
        image = Image.open(io.BytesIO(base64.b64decode(first["camera"].removeprefix("data:image/png;base64,"))))
        assert (image.size, image.mode) == ((80, 60), "RGB")
        frames = [ws.frame() for _ in range(60)]
    steps = [f["step"] for f in frames]
    assert steps == sorted(steps) and steps[-1] - steps[0] >= 59  # every decision, or a few dropped
    f = frames[-1]
    assert set(f) - {"camera"} == {"type", "step", "t", "robot", "ball", "cylinder", "action", "probs", "paused", "mode"}
    assert f["t"] == pytest.approx(f["step"] * 0.033, abs=1e-3) and f["action"] in ACTIONS
    assert len(f["probs"]) == 5 and sum(f["probs"]) == pytest.approx(1.0, abs=1e-3)
    assert {frames[0]["robot"]["x"], frames[-1]["robot"]["x"]} != {frames[0]["robot"]["x"]} or \
        frames[0]["robot"]["heading"] != frames[-1]["robot"]["heading"]  # the robot moved
    cameras = sum("camera" in f for f in frames)
    assert 3 <= cameras <= (steps[-1] - steps[0]) / 6 + 2  # at most one image in six decisions


def test_feedback_is_stored_then_acknowledged_with_the_step_it_was_applied_at(live_server, client):
    made = live_session(client, seed=2)
    with LiveSocket(live_server.url, made) as ws:
        ws.frame(lambda f: f["step"] >= 20)
        for value in (1, 4, -1):
            ws.send(type="feedback", value=value)
            ws.until(lambda m: m["type"] == "ack")
    assert [a["value"] for a in ws.acks] == [1, 4, -1]
    stored = [e for e in events(client, made["session_id"]) if e["kind"] == "feedback"]
    assert [(int(e["value"]), int(e["step"])) for e in stored] == [(a["value"], a["step"]) for a in ws.acks]
    for e in stored:
        assert int(e["credited_step"]) == int(e["step"]) - 6  # Real-time COACH's d = 6
        assert len(json.loads(e["probs"])) == 5
    assert [float(e["trace"]) for e in stored] == [0.95, 0.9999, 0.95]
    got = client.get(f"/api/live-sessions/{made['session_id']}", headers=bearer(made["token"])).json()
    assert got["feedback"] == {"+1": 1, "+4": 1, "-1": 1}


def test_each_ack_says_what_the_press_was_credited_to_and_the_live_reading_holds_its_actions(live_server, client):
    """The paper's COACH: the decision d = 6 back (0.2 s); the live reading: a window of decisions, named by the
    action held most in it, 0.2-0.5 s before the press (the page's "credited: ..." indicator)."""
    from server.live.messages import CREDITED

    paper, live = live_session(client, seed=5), live_session(client, seed=5, reading="live")
    for made, seconds in ((paper, {0.2}), (live, None)):
        with LiveSocket(live_server.url, made) as ws:
            frames = [ws.frame(lambda f: f["step"] >= 40)] + [ws.frame() for _ in range(30)]
            for value in (1, -1):
                ws.send(type="feedback", value=value)
                ws.until(lambda m: m["type"] == "ack")
        for ack in ws.acks:
            assert ack["credited"]["action"] in CREDITED
            if seconds is not None:
                assert {ack["credited"]["seconds"]} == seconds
            else:
                assert 0.2 <= ack["credited"]["seconds"] <= 0.5
        if made is live:  # 30 decisions held per draw: few changes of action in 30 frames
            actions = [f["action"] for f in frames]
            assert sum(a != b for a, b in zip(actions, actions[1:])) <= 3
    stored = client.get(f"/api/live-sessions/{live['session_id']}", headers=bearer(live["token"])).json()
    assert stored["feedback"] == {"+1": 1, "+4": 0, "-1": 1}


@pytest.mark.slow
def test_pause_moves_and_test_mode(live_server, client):
    made = live_session(client, seed=3)
    with LiveSocket(live_server.url, made) as ws:
        ws.frame(lambda f: f["step"] >= 5)
        ws.send(type="pause")
        held = ws.frame(lambda f: f["paused"])["step"]
        ws.send(type="feedback", value=1)
        ws.until(lambda m: m["type"] == "error")
        assert ws.errors == ["session is paused"]
        ws.send(type="remove_cylinder")
        ws.send(type="place_ball", x=-1.5, y=1.5)
        moved = ws.frame(lambda f: f["ball"] == {"x": -1.5, "y": 1.5} and f["cylinder"] is None)
        assert moved["step"] == held and moved["action"] is None
        assert [ws.frame()["step"] for _ in range(3)] == [held] * 3  # paused: the step stays put
        ws.send(type="resume")
        ws.frame(lambda f: f["step"] > held + 3)
        ws.send(type="mode", mode="test")
        ws.frame(lambda f: f["mode"] == "test")
        ws.send(type="feedback", value=-1)
        ws.until(lambda m: m["type"] == "error")
        ws.send(type="reset_robot")
        ws.send(type="mode", mode="train")
        ws.frame(lambda f: f["mode"] == "train")
    assert ws.errors[-1] == "learning is off in test mode"
    kinds = [(e["kind"], e["mode"]) for e in events(client, made["session_id"])]
    assert kinds == [("pause", ""), ("remove_cylinder", ""), ("place_ball", ""), ("resume", ""), ("mode", "test"),
                     ("reset_robot", ""), ("mode", "train")]


BAD = [  # (message, detail, the type the error names)
    ("not json", "message is not JSON", None), ("[1, 2]", "unknown message type", None),
    ('"feedback"', "unknown message type", None), ('{"value": 1}', "unknown message type", None),
    ('{"type": "dance"}', "unknown message type", None),
    ('{"type": "feedback", "value": 2}', "feedback value must be 1, 4 or -1", "feedback"),
    ('{"type": "feedback", "value": true}', "feedback value must be 1, 4 or -1", "feedback"),
    ('{"type": "feedback", "value": "1"}', "feedback value must be 1, 4 or -1", "feedback"),
    ('{"type": "feedback"}', "feedback value must be 1, 4 or -1", "feedback"),
    ('{"type": "feedback", "value": 1, "at": 3}', "unexpected field", "feedback"),
    ('{"type": "pause", "now": true}', "unexpected field", "pause"),
    ('{"type": "place_ball", "x": 0.5}', "x and y must be numbers", "place_ball"),
    ('{"type": "place_ball", "x": "0.5", "y": 0}', "x and y must be numbers", "place_ball"),
    ('{"type": "place_ball", "x": NaN, "y": 0}', "x and y must be numbers", "place_ball"),
    ('{"type": "place_ball", "x": 1e999, "y": 0}', "x and y must be numbers", "place_ball"),
    ('{"type": "place_cylinder", "x": 2.5, "y": 0}', "outside the arena", "place_cylinder"),
    ('{"type": "place_ball", "x": 1.95, "y": 0}', "outside the arena", "place_ball"),
    ('{"type": "mode", "mode": "play"}', "mode must be train or test", "mode"),
    ('{"type": "mode"}', "mode must be train or test", "mode"),
    ('{"type": "place_ball", "x": 0, "y": 0, "padding": "' + "x" * 600 + '"}', "message too large", None),
]


def test_every_bad_message_gets_its_error_and_changes_nothing(live_server, client):
    made = live_session(client, seed=4)
    with LiveSocket(live_server.url, made) as ws:
        start = ws.frame()
        ws.send(type="place_ball", x=start["robot"]["x"], y=start["robot"]["y"])  # on the robot
        for raw, _, _ in BAD:
            ws.ws.send(raw)
        ws.ws.send(b"\x00\x01binary")
        while len(ws.errors) < len(BAD) + 2:
            ws.read()
        ws.send(type="feedback", value=1)
        ws.until(lambda m: m["type"] == "ack")
    # the socket's own refusals come at once, the session's at its next tick: compare as multisets
    want = [("inside another body", "place_ball")] + [(d, of) for _, d, of in BAD] + [("message is not JSON", None)]
    assert sorted(ws.refused, key=str) == sorted(want, key=str)
    assert [e["kind"] for e in events(client, made["session_id"])] == ["feedback"]


def test_a_flood_within_one_tick_is_cut_at_twenty_messages(live_server, client):
    made = live_session(client, seed=5)
    with LiveSocket(live_server.url, made) as ws:
        ws.frame(lambda f: f["step"] >= 10)
        for _ in range(60):
            ws.send(type="feedback", value=1)
        while len(ws.acks) + len(ws.errors) < 60:
            ws.read()
    assert set(ws.refused) == {("too many messages", "feedback")}
    assert len(ws.acks) == 60 - len(ws.errors) and len(ws.errors) >= 1


def test_closes_for_a_bad_token_an_unknown_session_and_a_second_driver(live_server, client):
    made = live_session(client, seed=6)
    assert LiveSocket(live_server.url, made, token="wrong").closed_with() == (4401, "missing or invalid token")
    assert LiveSocket(live_server.url, made, token="").closed_with() == (4401, "missing or invalid token")
    other = live_session(client)
    assert LiveSocket(live_server.url, made, token=other["token"]).closed_with()[0] == 4401
    gone = {"session_id": "0123456789abcdef", "token": made["token"]}
    assert LiveSocket(live_server.url, gone).closed_with() == (4404, "unknown live session")
    with LiveSocket(live_server.url, made) as first:
        first.frame(lambda f: f["step"] >= 3)
        assert LiveSocket(live_server.url, made).closed_with() == (4409, "session already driven from another connection")
        step = first.frame()["step"]
        assert first.frame(lambda f: f["step"] > step + 5)  # the first driver goes on


def test_a_page_that_vanishes_without_a_close_is_let_go_quietly(live_server, client, caplog):
    """A connection reset mid-session (no closing handshake): no error logged, the session stored and free
    to drive again where it stopped."""
    made = live_session(client, seed=8)
    page = LiveSocket(live_server.url, made)
    page.frame(lambda f: f["step"] >= 10)
    page.ws.socket.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    page.ws.socket.close()  # a reset
    stopped = settled(client, made["session_id"], ADMIN_TOKEN)
    assert not stopped["driven"] and stopped["step"] >= 10
    assert [r.getMessage() for r in caplog.records if r.name == "coachlab.live" and r.levelno >= logging.ERROR] == []
    with LiveSocket(live_server.url, made) as again:
        assert again.frame()["step"] == stopped["step"]


@pytest.mark.slow
def test_a_reload_reconnects_to_the_same_session_where_it_stopped(live_server, client):
    made = live_session(client, seed=7)
    status = f"/api/live-sessions/{made['session_id']}"
    with LiveSocket(live_server.url, made) as ws:
        ws.send(type="place_ball", x=1.0, y=-1.0)
        last = ws.frame(lambda f: f["step"] >= 30)["step"]
    stopped = settled(client, made["session_id"], ADMIN_TOKEN)["step"]  # the page has gone: its last batch is stored
    assert stopped >= last
    time.sleep(1.0)
    assert client.get(status, headers=bearer(made["token"])).json()["step"] == stopped  # nobody connected: no ticks
    with LiveSocket(live_server.url, made) as again:
        back = again.frame()
        assert back["step"] == stopped
        assert again.frame(lambda f: f["step"] > stopped + 10)
    assert main(["replay", made["session_id"], "--database-url", live_server.settings.database_url]) == 0


@pytest.mark.slow
def test_replay_reproduces_a_recorded_session_and_names_a_tampered_decision(live_server, client, capsys):
    made = live_session(client, "tamer", seed=8)
    with LiveSocket(live_server.url, made) as ws:
        for at in (10, 25, 40):
            ws.frame(lambda f: f["step"] >= at)
            ws.send(type="feedback", value=1 if at != 25 else -1)
        ws.send(type="pause")
        ws.send(type="place_ball", x=0.3, y=0.3)
        ws.send(type="resume")
        ws.frame(lambda f: f["step"] >= 70)
        ws.until(lambda m: len(ws.acks) == 3)
    url = live_server.settings.database_url
    assert main(["replay", made["session_id"], "--database-url", url]) == 0
    assert "every action matches" in capsys.readouterr().out
    engine = create_engine(url)
    with engine.begin() as conn:
        chunk = conn.execute(text("SELECT first_step, actions FROM live_actions WHERE session_id = :s "
                                  "ORDER BY first_step"), {"s": made["session_id"]}).first()
        flipped = chunk.actions[:5] + str((int(chunk.actions[5]) + 1) % 5) + chunk.actions[6:]
        conn.execute(text("UPDATE live_actions SET actions = :a WHERE session_id = :s AND first_step = :f"),
                     {"a": flipped, "s": made["session_id"], "f": chunk.first_step})
    engine.dispose()
    assert main(["replay", made["session_id"], "--database-url", url]) == 1
    assert f"step {chunk.first_step + 5}: stored action" in capsys.readouterr().err
    assert main(["replay", "fedcba9876543210", "--database-url", url]) == 2
    assert "unknown live session fedcba9876543210" in capsys.readouterr().err


def test_a_worker_ticks_at_most_its_maximum_and_closes_the_next_with_4503(tmp_path):
    settings = Settings(database_url=f"sqlite:///{tmp_path / 'live.db'}", admin_token=ADMIN_TOKEN, live_max_sessions=1)
    with LiveServer(settings) as server, httpx.Client(base_url=server.url, timeout=30) as c:
        a, b = live_session(c), live_session(c)
        with LiveSocket(server.url, a) as first:
            first.frame()
            assert LiveSocket(server.url, b).closed_with() == (4503, "too many live sessions")
        with LiveSocket(server.url, b) as later:  # a place is free again once the first page has gone
            assert later.frame()["step"] == 0


def test_a_server_that_stops_closes_the_socket_with_1012_after_storing_the_session(tmp_path):
    database_url = f"sqlite:///{tmp_path / 'live.db'}"
    with LiveServer(Settings(database_url=database_url, admin_token=ADMIN_TOKEN)) as server, \
            httpx.Client(base_url=server.url, timeout=30) as c:
        made = live_session(c, seed=9)
        page = LiveSocket(server.url, made)
        seen = page.frame(lambda f: f["step"] >= 10)["step"]
    assert page.closed_with() == (1012, "")  # uvicorn's own close (docs/live.md)
    engine = create_engine(database_url)
    with engine.connect() as conn:
        step, owner = conn.execute(text("SELECT step, lease_owner FROM live_sessions WHERE id = :id"),
                                   {"id": made["session_id"]}).one()
    engine.dispose()
    assert step >= seen and owner is None


@pytest.mark.slow
def test_sessions_driven_at_once_never_see_each_others_state(live_server, client):
    a, b = live_session(client, seed=30), live_session(client, seed=30)  # the same seed: any leak would show
    with LiveSocket(live_server.url, a) as wa, LiveSocket(live_server.url, b) as wb:
        wa.frame(lambda f: f["step"] >= 10)
        wa.send(type="pause")
        wa.send(type="place_ball", x=-1.2, y=-1.2)
        wa.send(type="resume")
        for k in range(5):
            wb.frame(lambda f: f["step"] >= 10 + 10 * k)
            wb.send(type="feedback", value=-1)
        wa.frame(lambda f: f["step"] >= 60)
        wb.until(lambda m: len(wb.acks) == 5)
    assert all(f["ball"] != {"x": -1.2, "y": -1.2} for f in wb.frames)
    assert [e["kind"] for e in events(client, a["session_id"])] == ["pause", "place_ball", "resume"]
    assert [e["kind"] for e in events(client, b["session_id"])] == ["feedback"] * 5
    for made in (a, b):
        assert main(["replay", made["session_id"], "--database-url", live_server.settings.database_url]) == 0
