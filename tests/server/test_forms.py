"""The comprehension check, the questionnaire, cohorts and the pre-consent check, over HTTP on both backends."""

from __future__ import annotations

import csv
import io

import httpx

from tests.factories import (
    QUESTIONNAIRE,
    answer_all,
    bearer,
    current_trial,
    register,
    submit_questionnaire,
)

WRONG = {"avoid": "The yellow square", "goal": "To the yellow square, as fast as possible"}
RIGHT = {"avoid": "The green squares", "goal": "To the yellow square, as fast as possible"}


def _export(api: httpx.Client, admin: dict, name: str) -> list[dict]:
    response = api.get(f"/api/admin/export/{name}", headers=admin)
    assert response.status_code == 200, response.text
    return list(csv.DictReader(io.StringIO(response.text)))


def _check(api, me, attempt, answers):
    return api.post(f"/api/participants/{me['participant_id']}/comprehension", json={"attempt": attempt, "answers": answers},
                    headers=bearer(me["token"]))


def test_the_study_sends_texts_without_the_checks_answers(api):
    texts = api.get("/api/study").json()["texts"]
    assert texts["title"] == "Train a virtual dog" and texts["consent"]["duration"] == "About 3 minutes."
    assert [q["id"] for q in texts["comprehension"]["questions"]] == ["avoid", "goal"]
    assert "correct" not in str(texts["comprehension"])


def test_check_attempts_are_marked_and_stored_once_each(api, admin):
    me = register(api)
    first = _check(api, me, 1, WRONG)
    assert (first.status_code, first.json()) == (201, {"attempt": 1, "passed": False})
    assert _check(api, me, 1, WRONG).status_code == 200  # a retry of a lost answer
    assert (_check(api, me, 1, RIGHT).status_code, _check(api, me, 1, RIGHT).json()) == (409, {"detail": "already answered with other answers"})
    assert _check(api, me, 3, RIGHT).json() == {"detail": "not the next attempt"}
    assert _check(api, me, 2, {"avoid": "The green squares"}).status_code == 422  # every question
    assert _check(api, me, 2, {**RIGHT, "avoid": "lava"}).json()["detail"] == "'lava' is not a choice of question 'avoid'"
    assert _check(api, me, 2, RIGHT).json() == {"attempt": 2, "passed": True}
    rows = _export(api, admin, "comprehension.csv")
    assert [(r["attempt"], r["item"], r["answer"], r["correct"]) for r in rows] == [
        ("1", "avoid", "The yellow square", "0"), ("1", "goal", RIGHT["goal"], "1"),
        ("2", "avoid", "The green squares", "1"), ("2", "goal", RIGHT["goal"], "1")]
    (participant,) = _export(api, admin, "participants.csv")
    assert participant["comprehension_attempts"] == "2"


def test_the_questionnaire_comes_after_the_last_trial_and_before_the_code(api, admin):
    me = register(api)
    assert submit_questionnaire(api, me).json() == {"detail": "the questionnaire comes after the last trial"}
    while (trial := current_trial(api, me))["phase"] not in ("questionnaire", "done"):
        assert api.post(f"/api/participants/{me['participant_id']}/responses", headers=bearer(me["token"]),
                        json={"episode": trial["episode"], "step": trial["step"], "value": 0}).status_code == 201
    assert trial == {"phase": "questionnaire"}  # the code waits for the questionnaire
    assert submit_questionnaire(api, me, {"learning": 5}).json() == {"detail": "item 'change' needs an answer"}
    assert submit_questionnaire(api, me, {**QUESTIONNAIRE, "learning": 8}).json()["detail"] == "item 'learning': a whole number from 1 to 7"
    assert submit_questionnaire(api, me, {**QUESTIONNAIRE, "change": "sideways"}).status_code == 422
    assert submit_questionnaire(api, me, {**QUESTIONNAIRE, "mood": "ok"}).json() == {"detail": "no questionnaire item 'mood'"}
    stored = submit_questionnaire(api, me)
    assert (stored.status_code, stored.json()) == (201, {"items": 4})
    assert submit_questionnaire(api, me).status_code == 200  # a retry
    assert submit_questionnaire(api, me, {**QUESTIONNAIRE, "learning": 5.0}).status_code == 200  # 5.0 is 5: a retry too
    assert submit_questionnaire(api, me, {**QUESTIONNAIRE, "learning": 1}).status_code == 409
    assert current_trial(api, me)["phase"] == "done"
    rows = _export(api, admin, "questionnaire.csv")
    assert {r["item"]: r["answer"] for r in rows} == {"learning": "5", "change": "got worse", "dog_owner": "no",
                                                      "strategy": "'=praise good moves"}  # one row per answer, neutralised
    assert {r["cohort"] for r in rows} == {"live"} and {r["participant_id"] for r in rows} == {me["participant_id"]}


def test_cohorts_mark_pilots_and_simulations_and_keep_the_live_balance(api, admin):
    pilots = [register(api, cohort="pilot") for _ in range(2)]
    synthetic = register(api, cohort="synthetic")
    live = [register(api) for _ in range(3)]
    assert [p["cohort"] for p in pilots + [synthetic] + live] == ["pilot", "pilot", "synthetic", "live", "live", "live"]
    assert sorted(p["condition"] for p in live) == ["degrading", "improving", "steady"]  # pilots hold no live place
    assert api.post("/api/participants", json={"platform": "direct", "cohort": "test"}).status_code == 422
    answer_all(api, live[0])
    rows = _export(api, admin, "responses.csv")
    assert {r["cohort"] for r in rows} == {"live"}
    cohorts = {p["participant_id"]: p["cohort"] for p in _export(api, admin, "participants.csv")}
    assert cohorts[synthetic["participant_id"]] == "synthetic" and cohorts[pilots[0]["participant_id"]] == "pilot"
    assert api.get("/api/admin/summary", headers=admin).json()["cohorts"] == {"live": 3, "pilot": 2, "synthetic": 1}


def test_a_worker_on_another_assignment_is_refused_before_consent(api):
    body = {"platform": "mturk", "worker_id": "W8", "assignment_id": "A8", "hit_id": "H8"}
    check = lambda b, token=None: api.post("/api/participants/eligibility", json=b, headers=bearer(token) if token else {})
    assert check(body).json() == {"status": "new"}
    me = register(api, **body)
    assert check(body, me["token"]).json() == {"status": "resume"}
    other = {**body, "assignment_id": "A9", "hit_id": "H9"}
    assert (check(other, me["token"]).status_code, check(other).json()) == (409, {"detail": "already participated"})
    refused = api.post("/api/participants", json=other, headers=bearer(me["token"]))  # never resumes the old code
    assert (refused.status_code, refused.json()) == (409, {"detail": "already participated"})
    prolific = {"platform": "prolific", "worker_id": "P8", "study_id": "S", "session_id": "X1"}
    them = register(api, **prolific)
    assert api.post("/api/participants", json={**prolific, "session_id": "X2"}, headers=bearer(them["token"])).status_code == 409
    assert check({"platform": "mturk", "assignment_id": "A1"}).status_code == 422


def test_a_pilot_server_marks_everyone_pilot_but_a_simulation_stays_synthetic(tmp_path):
    from server.core.config import Settings
    from tests.conftest import ADMIN_TOKEN, LiveServer

    settings = Settings(database_url=f"sqlite:///{tmp_path / 'p.db'}", admin_token=ADMIN_TOKEN, cohort="pilot")
    with LiveServer(settings) as server, httpx.Client(base_url=server.url) as client:
        assert [register(client, **extra)["cohort"] for extra in ({}, {"cohort": "pilot"}, {"cohort": "synthetic"})] == [
            "pilot", "pilot", "synthetic"]
        assert client.post("/api/participants", json={"platform": "direct", "cohort": "live"}).json()["cohort"] == "pilot"
