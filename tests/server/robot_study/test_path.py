"""The robot study end to end over real HTTP and WebSockets: a simulated person takes the whole path, and the
exports say what happened; a server stopped during the test computes the rest when it is back."""

from __future__ import annotations

import csv
import io
import secrets
import time

import httpx
import pytest

from server.core.config import Settings
from study.live.socket_trainer import drive
from study.robot.turtlebot import DT
from study.robot_study.crowd import Person, _call, _practise, _until_spent, take_part
from study.robot_study.evaluation import curve_steps
from study.robot_study.protocol import steps
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import bearer
from tests.server.robot_study.conftest import SHORT

pytestmark = pytest.mark.slow


def exported(client, name: str) -> list[dict]:
    r = client.get(f"/api/admin/export/{name}", headers=bearer(ADMIN_TOKEN))
    assert r.status_code == 200, r.text
    return list(csv.DictReader(io.StringIO(r.text)))


def until(check, timeout: float = 300.0, every: float = 1.0):
    deadline = time.monotonic() + timeout
    while not (value := check()):
        assert time.monotonic() < deadline, "timed out"
        time.sleep(every)
    return value


def test_a_simulated_person_takes_the_whole_path_and_the_exports_show_it(robot_server, robot_api):
    outcome = take_part(robot_server.url, Person.draw(7), budget_seconds=None, practice_seconds=None)
    assert outcome.completed, outcome.error
    pid = outcome.participant_id
    row = until(lambda: next((r for r in exported(robot_api, "robot_participants.csv")
                              if r["participant_id"] == pid and r["curve_final"] != ""), None))
    assert (row["cohort"], row["status"], row["phase"], row["behavior"]) == ("synthetic", "completed", "done", "follow")
    assert row["algorithm"] == outcome.algorithm and float(row["score"]) == outcome.score
    assert int(row["test_episodes"]) == 2 and int(row["test_successes"]) == round(outcome.score * 2)
    presses = [e for e in exported(robot_api, "live_events.csv")
               if e["session_id"] == row["training_session_id"] and e["kind"] == "feedback"]
    assert int(row["feedback_total"]) == len(presses) == sum(outcome.presses.values())
    assert int(row["feedback_plus1"]) == sum(e["value"] == "1" for e in presses)
    assert float(row["budget_seconds"]) == round(steps(5) * DT, 3)
    curve = [c for c in exported(robot_api, "robot_curves.csv") if c["participant_id"] == pid]
    assert [int(c["step"]) for c in curve] == curve_steps(steps(5), steps(2.5))
    assert all(0.0 <= float(c["success"]) <= 1.0 for c in curve)
    answers = {a["item"]: a["answer"] for a in exported(robot_api, "robot_questionnaire.csv") if a["participant_id"] == pid}
    assert {"learned", "difficulty", "strategy"} <= set(answers)
    token_free = exported(robot_api, "participants.csv")
    assert pid not in {r["participant_id"] for r in token_free}  # the dog study's export is the dog study's


def test_a_server_stopped_during_the_test_computes_the_rest_when_it_is_back(tmp_path):
    protocol = tmp_path / "robot.json"
    protocol.write_text(__import__("json").dumps({**SHORT, "test_episodes": 3}))
    settings = Settings(database_url=f"sqlite:///{tmp_path / 'study.db'}", admin_token=ADMIN_TOKEN,
                        robot_protocol_file=protocol)
    token = secrets.token_urlsafe(32)
    auth = bearer(token)
    with LiveServer(settings) as server, httpx.Client(base_url=server.url, timeout=60) as client:
        me = _call(client, "POST", "/api/robot-study/participants", json={"platform": "direct"}, headers=auth)
        base = f"/api/robot-study/participants/{me['participant_id']}"
        ws = server.url.replace("http://", "ws://")
        _until_spent(client, base, auth, "practice", lambda live: _practise(ws, live, __import__("numpy").random.default_rng(1)))
        _call(client, "POST", f"{base}/training", headers=auth, retry_on="the practice is not over yet")
        _until_spent(client, base, auth, "training", lambda live: drive(
            server.url, live["session_id"], live["token"], "follow", live["limit_step"] * DT - live["t"], 3,
            clock="session", limit_step=live["limit_step"]))
        _call(client, "POST", f"{base}/test", headers=auth, retry_on="the training time is not used up yet")
        training = _call(client, "GET", base, headers=auth)["training"]
    with LiveServer(settings) as server, httpx.Client(base_url=server.url, timeout=60) as client:
        test = until(lambda: (t := _call(client, "GET", f"{base}/test", headers=auth))["score"] is not None and t)
        assert [e["k"] for e in test["episodes"]] == [0, 1, 2] and test["total"] == 3
        assert all(e["frames"][0][0] == 0.0 for e in test["episodes"])
        after = _call(client, "GET", base, headers=auth)
        assert after["phase"] == "questionnaire" and after["training"]["session_id"] == training["session_id"]
        assert after["training"]["step"] == training["limit_step"]


def test_a_protocol_can_train_under_the_live_reading_with_the_credit_indicator_on(tmp_path):
    """The protocol's `reading` builds the training robot (the live_sessions export says which), its
    `credit_indicator` reaches the page's study; by default: the paper's robot and no indicator."""
    from tests.server.robot_study.conftest import short_robot_server

    server = short_robot_server(tmp_path, f"sqlite:///{tmp_path / 'study.db'}", reading="live", credit_indicator=True,
                                algorithms=["coach"])
    token = secrets.token_urlsafe(32)
    auth = bearer(token)
    with server, httpx.Client(base_url=server.url, timeout=60) as client:
        assert client.get("/api/robot-study").json()["credit_indicator"] is True
        me = _call(client, "POST", "/api/robot-study/participants", json={"platform": "direct"}, headers=auth)
        base = f"/api/robot-study/participants/{me['participant_id']}"
        ws = server.url.replace("http://", "ws://")
        _until_spent(client, base, auth, "practice", lambda live: _practise(ws, live, __import__("numpy").random.default_rng(1)))
        _call(client, "POST", f"{base}/training", headers=auth, retry_on="the practice is not over yet")
        training = _call(client, "GET", base, headers=auth)["training"]
        rows = {r["session_id"]: r for r in exported(client, "live_sessions.csv")}
        assert rows[training["session_id"]]["reading"] == "live"
        assert rows[training["session_id"]]["algorithm"] == "coach"
        practice = _call(client, "GET", base, headers=auth)["practice"]
        assert rows[practice["session_id"]]["reading"] == "paper"  # the practice robot is everyone's
    from study.robot_study.protocol import RobotProtocol

    assert (RobotProtocol().reading, RobotProtocol().credit_indicator) == ("paper", False)
