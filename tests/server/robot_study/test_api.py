"""The robot study's API on SQLite and PostgreSQL: balanced and blind assignment, the one-participation rule
across both studies, the phases in order, and every bad input answered with a stable detail and nothing stored."""

from __future__ import annotations

import secrets
from collections import Counter
from concurrent.futures import ThreadPoolExecutor

import pytest

from tests.conftest import ADMIN_TOKEN
from tests.factories import bearer, register

DIRECT = {"platform": "direct"}


def join(client, body=None, token=None) -> tuple[dict, str]:
    token = token or secrets.token_urlsafe(32)
    r = client.post("/api/robot-study/participants", json=body or DIRECT, headers=bearer(token))
    assert r.status_code == 201, r.text
    return r.json(), token


def state(client, me, token):
    r = client.get(f"/api/robot-study/participants/{me['participant_id']}", headers=bearer(token))
    assert r.status_code == 200, r.text
    return r.json()


def summary(client) -> dict:
    r = client.get("/api/admin/robot-study/summary", headers=bearer(ADMIN_TOKEN))
    assert r.status_code == 200, r.text
    return r.json()


def test_the_study_tells_its_figures_and_texts_but_not_the_algorithms(robot_api):
    study = robot_api.get("/api/robot-study").json()
    assert (study["behavior"], study["budget_seconds"], study["test_episodes"]) == ("follow", 5.0, 2)
    assert "5 seconds" in " ".join(study["texts"]["instructions"]["paragraphs"])
    assert "algorithms" not in study and "{algorithm}" in study["texts"]["debrief"]["paragraphs"][0]


def test_assignment_is_balanced_blind_and_race_safe(robot_api):
    before = {a: c["started"] for a, c in summary(robot_api)["conditions"].items()}
    with ThreadPoolExecutor(8) as pool:
        joined = list(pool.map(lambda _: join(robot_api), range(8)))
    for me, token in joined:
        assert set(me) == {"participant_id", "token", "cohort"}  # nothing says which learner
        s = state(robot_api, me, token)
        assert (s["phase"], s["algorithm"], s["training"], s["done"]) == ("practice", None, None, None)
        assert s["practice"]["limit_step"] == 31 and s["objects"] == ["ball"]
    after = {a: c["started"] for a, c in summary(robot_api)["conditions"].items()}
    added = Counter({a: after[a] - before.get(a, 0) for a in after})
    assert set(added) == {"coach", "tamer"} and abs(added["coach"] - added["tamer"]) <= abs(
        before.get("coach", 0) - before.get("tamer", 0)) and sum(added.values()) == 8
    assert abs(after["coach"] - after["tamer"]) <= 1
    me, token = joined[0]
    again = robot_api.post("/api/robot-study/participants", json=DIRECT, headers=bearer(token))
    assert (again.status_code, again.json()["participant_id"]) == (200, me["participant_id"])  # a retry resumes


def test_a_worker_takes_part_once_across_both_studies(robot_api):
    worker = {"platform": "prolific", "worker_id": f"W{secrets.token_hex(3)}", "study_id": "S", "session_id": "A"}
    dog = register(robot_api, **worker)
    r = robot_api.post("/api/robot-study/participants", json=worker, headers=bearer(secrets.token_urlsafe(32)))
    assert (r.status_code, r.json()) == (409, {"detail": "already participated"})
    r = robot_api.post("/api/participants/eligibility", json=worker)
    assert (r.status_code, r.json()) == (409, {"detail": "already participated"})
    other = {**worker, "worker_id": worker["worker_id"] + "x"}
    me, token = join(robot_api, other)
    r = robot_api.post("/api/participants", json=other)
    assert (r.status_code, r.json()) == (409, {"detail": "already participated"})
    # each study's token opens only its own study's doors
    r = robot_api.get(f"/api/participants/{me['participant_id']}/trial", headers=bearer(token))
    assert (r.status_code, r.json()) == (403, {"detail": "token belongs to another study's participant"})
    r = robot_api.get(f"/api/robot-study/participants/{dog['participant_id']}", headers=bearer(dog["token"]))
    assert (r.status_code, r.json()) == (403, {"detail": "token belongs to another study's participant"})


@pytest.mark.parametrize("body, detail", [
    ({**DIRECT, "budget_seconds": 30}, "a budget of its own is for synthetic participants from a direct link only"),
    ({"platform": "prolific", "worker_id": "P1", "study_id": "S", "session_id": "A", "cohort": "synthetic",
      "practice_seconds": 2}, "a budget of its own is for synthetic participants from a direct link only"),
])
def test_own_budgets_are_refused_outside_synthetic_direct_runs(robot_api, body, detail):
    before = summary(robot_api)
    r = robot_api.post("/api/robot-study/participants", json=body, headers=bearer(secrets.token_urlsafe(32)))
    assert (r.status_code, r.json()) == (422, {"detail": detail})
    assert summary(robot_api) == before


@pytest.mark.parametrize("body", [
    {**DIRECT, "cohort": "synthetic", "budget_seconds": 1}, {**DIRECT, "cohort": "synthetic", "budget_seconds": "60"},
    {**DIRECT, "algorithm": "coach"}, {"platform": "mturk"}, {},
])
def test_bad_registrations_are_422_and_store_nothing(robot_api, body):
    before = summary(robot_api)
    r = robot_api.post("/api/robot-study/participants", json=body, headers=bearer(secrets.token_urlsafe(32)))
    assert r.status_code == 422 and isinstance(r.json()["detail"], list)
    assert summary(robot_api) == before
    weak = robot_api.post("/api/robot-study/participants", json=DIRECT, headers=bearer("short"))
    assert (weak.status_code, weak.json()) == (422, {"detail": "a new participant's token must be 32 to 128 random URL-safe characters"})


def test_the_phases_come_in_order(robot_api):
    me, token = join(robot_api)
    base = f"/api/robot-study/participants/{me['participant_id']}"
    for path, detail in (("/training", "the practice is not over yet"), ("/test", "the practice comes first")):
        r = robot_api.post(base + path, headers=bearer(token))
        assert (r.status_code, r.json()) == (409, {"detail": detail})
    r = robot_api.post(base + "/questionnaire", json={"answers": {"learned": 3, "difficulty": 4}}, headers=bearer(token))
    assert (r.status_code, r.json()) == (409, {"detail": "the questionnaire comes after the test"})
    assert state(robot_api, me, token)["phase"] == "practice"
    for headers, code, detail in (({}, 401, "missing or invalid token"), (bearer("x" * 40), 401, "missing or invalid token")):
        r = robot_api.get(base, headers=headers)
        assert (r.status_code, r.json()) == (code, {"detail": detail})
    other, other_token = join(robot_api)
    r = robot_api.get(base, headers=bearer(other_token))
    assert (r.status_code, r.json()) == (403, {"detail": "token belongs to another participant"})
    assert robot_api.get(base + "/test", params={"first": -1}, headers=bearer(token)).status_code == 422


def test_the_live_sessions_open_with_the_participants_derived_token_only(robot_api):
    me, token = join(robot_api)
    practice = state(robot_api, me, token)["practice"]
    r = robot_api.get(f"/api/live-sessions/{practice['session_id']}", headers=bearer(practice["token"]))
    assert r.status_code == 200 and r.json()["algorithm"] == "coach"  # the practice robot, the same for everyone
    assert robot_api.get(f"/api/live-sessions/{practice['session_id']}", headers=bearer(token)).status_code == 401
    assert state(robot_api, me, token)["practice"]["token"] == practice["token"]  # a reload finds it again
