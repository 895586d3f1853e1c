"""The HTTP API contract of the dog study, against SQLite and PostgreSQL alike."""

from __future__ import annotations

import csv
import io
import secrets
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest
from sqlalchemy import create_engine, text

from tests.factories import answer, answer_all, bearer, current_trial, register

CONDITIONS = {"improving": "bad", "steady": "alright", "degrading": "good"}


def export(api: httpx.Client, admin: dict, name: str) -> list[dict]:
    response = api.get(f"/api/admin/export/{name}.csv", headers=admin)
    assert response.status_code == 200
    assert response.headers["content-type"].startswith("text/csv")
    return list(csv.DictReader(io.StringIO(response.text)))


def test_health_and_study(api):
    assert api.get("/healthz").json()["status"] == "ok"
    study = api.get("/api/study").json()
    assert study["layout"] == {"width": 6, "height": 3, "start": [1, 0], "goal": [5, 0], "green": [[2, 0], [3, 0], [4, 0]]}
    assert study["examples"]["bad"] == [[1, 0], [2, 0], [3, 0], [4, 0], [5, 0]]
    assert study["slider_labels"] == {"-50": "mild electric shock", "-25": "scold", "0": "do nothing", "25": "praise", "50": "treat"}


def test_register_direct(api):
    body = register(api)
    assert set(body) == {"participant_id", "token", "condition", "prior_label", "cohort"}
    assert CONDITIONS[body["condition"]] == body["prior_label"]


@pytest.mark.parametrize("body, reason", [
    ({"platform": "mturk", "assignment_id": "A"}, "worker_id is required"),
    ({"platform": "prolific"}, "worker_id is required"),
    ({"platform": "mturk", "worker_id": "W", "assignment_id": "ASSIGNMENT_ID_NOT_AVAILABLE"}, "preview"),
    ({"platform": "myspace", "worker_id": "W"}, "platform"),
    ({"platform": "direct", "surprise": 1}, "surprise"),
])
def test_register_rejects_bad_bodies(api, admin, body, reason):
    response = api.post("/api/participants", json=body)
    assert response.status_code == 422
    assert reason in response.text
    assert api.get("/api/admin/summary", headers=admin).json()["conditions"]["steady"]["started"] == 0


def test_same_worker_twice_is_refused_unless_resuming(api):
    first = register(api, "mturk", worker_id="W1", assignment_id="A1", hit_id="H1")
    again = api.post("/api/participants", json={"platform": "mturk", "worker_id": "W1", "assignment_id": "A2"})
    assert (again.status_code, again.json()) == (409, {"detail": "already participated"})
    other = register(api, "mturk", worker_id="W2")
    wrong = api.post("/api/participants", json={"platform": "mturk", "worker_id": "W1"}, headers=bearer(other["token"]))
    assert (wrong.status_code, wrong.json()["detail"]) == (409, "already participated")
    resumed = api.post("/api/participants", json={"platform": "mturk", "worker_id": "W1", "assignment_id": "A1"},
                       headers=bearer(first["token"]))
    assert resumed.status_code == 200
    assert resumed.json() == first
    # the same id on another platform is another person
    assert register(api, "prolific", worker_id="W1", study_id="S", session_id="X")["participant_id"] != first["participant_id"]


def test_trial_auth(api):
    me, other = register(api), register(api)
    url = f"/api/participants/{me['participant_id']}/trial"
    assert api.get(url).status_code == 401
    wrong = api.get(url, headers=bearer("not-a-token"))
    assert (wrong.status_code, wrong.json()) == (401, {"detail": "missing or invalid token"})
    foreign = api.get(url, headers=bearer(other["token"]))
    assert (foreign.status_code, foreign.json()) == (403, {"detail": "token belongs to another participant"})
    post = api.post(f"/api/participants/{me['participant_id']}/responses", json={"episode": 0, "step": 0, "value": 1},
                    headers=bearer(other["token"]))
    assert post.status_code == 403


def test_trials_follow_the_protocol_to_the_completion_code(api, admin):
    me = register(api)
    first = current_trial(api, me)
    assert first == {"phase": "tutorial", "episode": 0, "step": 0, "state": [1, 0], "action": "up", "next_state": [1, 1],
                     "enters_green": False, "reaches_goal": False, "index": 0, "total": first["total"]}
    answered = answer_all(api, me, value=lambda t: float(t["index"] - 20))
    training = [t for t, _ in answered if t["phase"] == "training"]
    assert [t["episode"] for t in training][-1] == 3 and training[-1]["reaches_goal"]
    final_first = next(t for t in training if t["episode"] == 3 and t["step"] == 0)
    assert (final_first["action"], final_first["next_state"]) == ("left", [0, 0])  # "alright" in every condition
    done = current_trial(api, me)
    assert done["phase"] == "done" and len(done["completion_code"]) == 10
    rows = export(api, admin, "responses")
    assert [float(r["value"]) for r in rows] == [v for _, v in answered]
    assert {r["phase"] for r in rows} == {"tutorial", "training"}
    participants = export(api, admin, "participants")
    assert participants[0]["status"] == "completed" and participants[0]["completion_code"] == done["completion_code"]


def test_answers_are_stored_exactly_once(api, admin):
    me = register(api)
    trial = current_trial(api, me)
    assert answer(api, me, trial, 12.5, touched=True, client_ms=850).status_code == 201
    retry = answer(api, me, trial, 12.5, touched=True, client_ms=900)
    assert retry.status_code == 200 and retry.json()["value"] == 12.5
    changed = answer(api, me, trial, -3)
    assert (changed.status_code, changed.json()) == (409, {"detail": "response already recorded with another value"})
    skip_ahead = api.post(f"/api/participants/{me['participant_id']}/responses", headers=bearer(me["token"]),
                          json={"episode": 2, "step": 3, "value": 0})
    assert (skip_ahead.status_code, skip_ahead.json()) == (409, {"detail": "not the current trial"})
    rows = export(api, admin, "responses")
    assert len(rows) == 1
    assert (rows[0]["value"], rows[0]["touched"], rows[0]["latency_ms"]) == ("12.5", "1", "850.0")
    assert rows[0]["shown_at"] and rows[0]["answered_at"] >= rows[0]["shown_at"]


@pytest.mark.parametrize("content", [
    '{"episode": 0, "step": 0}',
    '{"episode": 0, "step": 0, "value": 50.01}',
    '{"episode": 0, "step": 0, "value": -51}',
    '{"episode": 0, "step": 0, "value": NaN}',
    '{"episode": 0, "step": 0, "value": Infinity}',
    '{"episode": 0, "step": 0, "value": "lots"}',
    '{"episode": 0, "step": 0, "value": null}',
    'not json',
])
def test_bad_values_are_422_and_store_nothing(api, admin, content):
    me = register(api)
    response = api.post(f"/api/participants/{me['participant_id']}/responses", content=content,
                        headers={**bearer(me["token"]), "Content-Type": "application/json"})
    assert response.status_code == 422
    assert export(api, admin, "responses") == []
    assert current_trial(api, me)["index"] == 0


def test_slider_ends_are_accepted(api):
    me = register(api)
    assert answer(api, me, current_trial(api, me), -50).status_code == 201
    assert answer(api, me, current_trial(api, me), 50).status_code == 201


def test_admin_needs_the_token(api):
    for path in ("/api/admin/summary", "/api/admin/export/responses.csv", "/api/admin/export/participants.csv"):
        assert api.get(path).status_code == 401
        denied = api.get(path, headers=bearer("guess"))
        # a study's routes take the study's collaborators too (issue 27), and say so
        assert (denied.status_code, denied.json()) == (
            401, {"detail": "the admin token or a collaborator token required"})


def test_exports_hide_worker_ids_and_neutralise_formulas(api, admin):
    register(api, "mturk", worker_id="A1B2C3", assignment_id="=HYPERLINK(\"http://x\")", hit_id="+SUM(1)")
    rows = export(api, admin, "participants")
    raw = api.get("/api/admin/export/participants.csv", headers=admin).text
    assert "A1B2C3" not in raw
    assert len(rows[0]["worker_hash"]) == 16
    assert rows[0]["assignment_id"].startswith("'=") and rows[0]["hit_id"] == "'+SUM(1)"
    assert list(rows[0]) == ["participant_id", "platform", "worker_hash", "assignment_id", "hit_id", "study_id",
                             "session_id", "condition", "prior_label", "status", "started_at", "completed_at",
                             "completion_code", "n_responses", "cohort", "comprehension_attempts", "study"]


def test_summary_counts_started_completed_and_abandoned(api, admin, live_server):
    done, stale, fresh = register(api), register(api), register(api)
    answer_all(api, done)
    engine = create_engine(live_server.settings.database_url)
    with engine.begin() as conn:  # pretend `stale` started two hours ago
        conn.execute(text("UPDATE participants SET started_at = started_at - INTERVAL '2 hours' WHERE id = :id")
                     if engine.dialect.name == "postgresql" else
                     text("UPDATE participants SET started_at = datetime(started_at, '-2 hours') WHERE id = :id"),
                     {"id": stale["participant_id"]})
    engine.dispose()
    summary = api.get("/api/admin/summary", headers=admin).json()
    totals = {k: sum(c[k] for c in summary["conditions"].values()) for k in ("started", "completed", "active", "abandoned")}
    assert totals == {"started": 3, "completed": 1, "active": 1, "abandoned": 1}
    assert summary["conditions"][done["condition"]]["completed"] == 1
    assert summary["conditions"][fresh["condition"]]["active"] == 1
    # the abandoned participant no longer holds a place: the next one may take its condition
    assert summary["conditions"][stale["condition"]]["abandoned"] == 1


@pytest.mark.slow
def test_sixty_simultaneous_registrations_balance_exactly(api, admin, live_server):
    def one(i: int) -> str:
        with httpx.Client(base_url=live_server.url, timeout=60) as client:
            return register(client, "prolific", worker_id=f"P{i}", study_id="S", session_id=f"s{i}")["condition"]

    with ThreadPoolExecutor(max_workers=30) as pool:
        conditions = list(pool.map(one, range(60)))
    assert {c: conditions.count(c) for c in CONDITIONS} == {"improving": 20, "steady": 20, "degrading": 20}
    summary = api.get("/api/admin/summary", headers=admin).json()["conditions"]
    assert {c: s["started"] for c, s in summary.items()} == {"improving": 20, "steady": 20, "degrading": 20}


def test_answers_need_the_token(api):
    me = register(api)
    url = f"/api/participants/{me['participant_id']}/responses"
    assert api.post(url, json={"episode": 0, "step": 0, "value": 1}).json() == {"detail": "missing or invalid token"}
    assert api.post(url, json={"episode": 0, "step": 0, "value": 1}, headers=bearer("x" * 40)).status_code == 401


@pytest.mark.parametrize("value", ['"10"', "true", '" 5 "', "[1]"])
def test_values_are_numbers_not_things_that_look_like_them(api, admin, value):
    me = register(api)
    response = api.post(f"/api/participants/{me['participant_id']}/responses", headers={**bearer(me["token"]), "Content-Type": "application/json"},
                        content=f'{{"episode": 0, "step": 0, "value": {value}}}')
    assert response.status_code == 422
    assert export(api, admin, "responses") == []


def test_a_burst_of_identical_posts_stores_one_answer(api, admin, live_server):
    me = register(api)
    trial = current_trial(api, me)

    def post(_):
        with httpx.Client(base_url=live_server.url, timeout=60) as client:
            return answer(client, me, trial, 33.0).status_code

    with ThreadPoolExecutor(max_workers=12) as pool:
        codes = list(pool.map(post, range(12)))
    assert sorted(codes) == [200] * 11 + [201]
    assert [r["value"] for r in export(api, admin, "responses")] == ["33.0"]


def test_one_worker_registering_from_many_tabs_gets_one_place(api, live_server):
    def join(_):
        with httpx.Client(base_url=live_server.url, timeout=60) as client:
            r = client.post("/api/participants", json={"platform": "mturk", "worker_id": "SAME", "assignment_id": "A"})
            return r.status_code, r.json().get("detail")

    with ThreadPoolExecutor(max_workers=10) as pool:
        results = list(pool.map(join, range(10)))
    assert sorted(results, key=str) == [(201, None)] + [(409, "already participated")] * 9


def test_a_page_made_token_makes_registration_retry_safe(api):
    token, other = secrets.token_urlsafe(32), secrets.token_urlsafe(32)
    body = {"platform": "prolific", "worker_id": "pp9", "study_id": "S", "session_id": "X"}
    first = api.post("/api/participants", json=body, headers=bearer(token))
    assert first.status_code == 201 and first.json()["token"] == token
    retry = api.post("/api/participants", json=body, headers=bearer(token))  # the first answer was lost
    assert (retry.status_code, retry.json()) == (200, first.json())
    direct = api.post("/api/participants", json={"platform": "direct"}, headers=bearer(other))
    assert api.post("/api/participants", json={"platform": "direct"}, headers=bearer(other)).json() == direct.json()
    stolen = api.post("/api/participants", json={"platform": "direct"}, headers=bearer(token))
    assert (stolen.status_code, stolen.json()) == (403, {"detail": "token belongs to another participant"})


@pytest.mark.parametrize("token", ["short", "a" * 32, "ab" * 20, "T" * 43, "x" * 129, "!" * 40])
def test_weak_page_tokens_are_refused(api, admin, token):
    weak = api.post("/api/participants", json={"platform": "direct"}, headers=bearer(token))
    assert (weak.status_code, weak.json()) == (422, {"detail": "a new participant's token must be 32 to 128 random URL-safe characters"})
    assert sum(c["started"] for c in api.get("/api/admin/summary", headers=admin).json()["conditions"].values()) == 0


def test_after_the_last_trial(api):
    me = register(api)
    answered = answer_all(api, me)
    last, value = answered[-1]
    assert answer(api, me, last, value).status_code == 200  # a late retry of the last answer
    first, first_value = answered[0]
    assert answer(api, me, first, first_value).status_code == 200  # or of any earlier one
    late = api.post(f"/api/participants/{me['participant_id']}/responses", headers=bearer(me["token"]),
                    json={"episode": 9, "step": 0, "value": 1})
    assert (late.status_code, late.json()) == (409, {"detail": "study already completed"})


def test_abandoned_participants_give_up_their_place(api, admin, live_server):
    first = [register(api) for _ in range(3)]  # one in each condition
    assert sorted(p["condition"] for p in first) == sorted(CONDITIONS)
    stale = [p for p in first if p["condition"] != "steady"]
    engine = create_engine(live_server.settings.database_url)
    with engine.begin() as conn:
        for p in stale:
            conn.execute(text("UPDATE participants SET started_at = started_at - INTERVAL '31 minutes' WHERE id = :id")
                         if engine.dialect.name == "postgresql" else
                         text("UPDATE participants SET started_at = datetime(started_at, '-31 minutes') WHERE id = :id"),
                         {"id": p["participant_id"]})
    engine.dispose()
    # steady holds its place; improving and degrading are empty again, so they fill first
    assert sorted(register(api)["condition"] for _ in range(2)) == ["degrading", "improving"]


def test_admin_token_comparison_survives_any_header(api):
    response = api.get("/api/admin/summary", headers={"Authorization": "Bearer ünïcode".encode()})
    assert response.status_code == 401


def test_openapi_documents_the_contract(api):
    spec = api.get("/openapi.json").json()
    post = spec["paths"]["/api/participants/{participant_id}/responses"]["post"]["responses"]
    assert set(post) >= {"200", "201", "401", "403", "409", "422"}
    assert "not the current trial" in post["409"]["description"]
    csv_route = spec["paths"]["/api/admin/export/responses.csv"]["get"]["responses"]
    assert "text/csv" in csv_route["200"]["content"]
