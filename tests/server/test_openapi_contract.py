"""The OpenAPI document says what the server does: the bodies its schema refuses are the ones the
server refuses, and each documented refusal answers a body (and headers) its schema describes.

The broad sweep is tests/server/test_openapi_fuzz.py (schemathesis); these are the cases the issue
named, checked one by one on both backends.
"""

from __future__ import annotations

import csv
import io
import secrets

import jsonschema_rs
import pytest
import schemathesis

from server.participants.forms import not_blank
from tests.conftest import ADMIN_TOKEN
from tests.factories import QUESTIONNAIRE, bearer, current_trial, register

REGISTRATIONS = [
    ({"platform": "direct"}, True),
    ({"platform": "direct", "worker_id": "anything, as typed"}, True),
    ({"platform": "prolific", "worker_id": "p1", "study_id": "S", "session_id": "X"}, True),
    ({"platform": "mturk", "worker_id": "W1", "assignment_id": "A1", "hit_id": "H1"}, True),
    ({"platform": "mturk"}, False),  # MTurk and Prolific need a worker id
    ({"platform": "prolific", "study_id": "S"}, False),
    ({"platform": "mturk", "worker_id": "  \t "}, False),  # a blank one counts as missing
    ({"platform": "mturk", "worker_id": "W2", "assignment_id": "ASSIGNMENT_ID_NOT_AVAILABLE"}, False),  # a preview
    ({"platform": "mturk", "worker_id": "W2", "assignment_id": " ASSIGNMENT_ID_NOT_AVAILABLE "}, False),
    ({"platform": "direct", "worker_id": "a\rb"}, False),  # control characters
    ({"platform": "direct", "hit_id": "x" * 129}, False),
    ({"platform": "direct", "unknown": 1}, False),
    ({"platform": "twitter"}, False),
]


def component(spec: dict, name: str) -> jsonschema_rs.Validator:
    """A validator for one of the document's schemas, its references resolved within the document."""
    return jsonschema_rs.validator_for({"$ref": f"#/components/schemas/{name}", "components": spec["components"]})


def request_body(spec: dict, path: str) -> jsonschema_rs.Validator:
    """A validator for the JSON body the document gives POST `path`, its references resolved within the document."""
    schema = spec["paths"][path]["post"]["requestBody"]["content"]["application/json"]["schema"]
    return jsonschema_rs.validator_for({**schema, "components": spec["components"]})


def rows(api, name: str) -> list[dict]:
    reply = api.get(f"/api/admin/export/{name}", headers=bearer(ADMIN_TOKEN))
    assert reply.status_code == 200, reply.text
    return list(csv.DictReader(io.StringIO(reply.text)))


@pytest.mark.parametrize("path", ["/api/participants", "/api/participants/eligibility"])
def test_the_registration_bodies_the_schema_refuses_are_the_ones_the_server_refuses(api, path):
    spec = api.get("/openapi.json").json()
    operation = spec["paths"][path]["post"]
    assert operation["requestBody"]["content"]["application/json"]["schema"] == {"$ref": "#/components/schemas/Registration"}
    schema = component(spec, "Registration")
    for body, valid in REGISTRATIONS:
        assert schema.is_valid(body) == valid, body
        reply = api.post(path, json=body)
        assert (reply.status_code < 400) == valid, (body, reply.status_code, reply.text)
        if not valid:
            assert reply.status_code == 422


ROBOT_REGISTRATIONS = [
    ({"platform": "direct"}, True),
    ({"platform": "direct", "cohort": "synthetic", "budget_seconds": 10, "practice_seconds": 2}, True),
    ({"platform": "direct", "cohort": "synthetic", "practice_seconds": 2}, True),
    ({"platform": "direct", "budget_seconds": None, "practice_seconds": None}, True),
    ({"platform": "direct", "budget_seconds": 10}, False),  # a budget of its own: synthetic runs from a direct link only
    ({"platform": "direct", "cohort": "pilot", "practice_seconds": 2}, False),
    ({"platform": "prolific", "worker_id": "p9", "study_id": "S", "session_id": "X", "cohort": "synthetic",
      "budget_seconds": 10}, False),
    ({"platform": "direct", "cohort": "synthetic", "budget_seconds": 4}, False),  # under 5 s
]


def test_the_robot_registrations_the_schema_refuses_are_the_ones_the_server_refuses(api):
    spec = api.get("/openapi.json").json()
    schema = request_body(spec, "/api/robot-study/participants")
    for body, valid in ROBOT_REGISTRATIONS:
        assert schema.is_valid(body) == valid, body
        reply = api.post("/api/robot-study/participants", json=body)
        assert reply.status_code == (201 if valid else 422), (body, reply.text)
    started = api.get("/api/admin/robot-study/summary", headers=bearer(ADMIN_TOKEN)).json()["conditions"]
    assert sum(c["started"] for c in started.values()) == sum(valid for _, valid in ROBOT_REGISTRATIONS)


RIGHT = {"avoid": "The green squares", "goal": "To the yellow square, as fast as possible"}
CHECKS = [
    (RIGHT, True),
    ({**RIGHT, "avoid": "The yellow square"}, True),  # a wrong answer, but one of the choices
    ({"avoid": "The green squares"}, False),  # every question
    ({**RIGHT, "avoid": "lava"}, False),  # one of its choices
    ({**RIGHT, "colour": "green"}, False),  # its questions only
    ({**RIGHT, "avoid": 1}, False),
]
QUESTIONNAIRES = [
    ({**QUESTIONNAIRE, "learning": 8}, False),  # on the scale
    ({**QUESTIONNAIRE, "learning": 4.5}, False),  # a whole number
    ({**QUESTIONNAIRE, "learning": "5"}, False),
    ({**QUESTIONNAIRE, "change": "sideways"}, False),  # one of its choices
    ({**QUESTIONNAIRE, "mood": "ok"}, False),  # its items only
    ({k: v for k, v in QUESTIONNAIRE.items() if k != "change"}, False),  # every required item
    ({**QUESTIONNAIRE, "strategy": 3}, False),  # an answer in words
    ({**QUESTIONNAIRE, "strategy": " ", "comments": "x" * 2000}, True),  # optional text may be blank
]


def test_the_forms_answers_the_schema_refuses_are_the_ones_the_server_refuses(api):
    """The check's and the questionnaire's bodies as the protocol's forms take them (server.participants.form_routes.document_forms)."""
    spec = api.get("/openapi.json").json()
    me = register(api)
    pid, token = me["participant_id"], bearer(me["token"])
    check = request_body(spec, "/api/participants/{participant_id}/comprehension")
    attempt = 0
    for answers, valid in CHECKS:
        body = {"attempt": attempt + 1, "answers": answers}
        assert check.is_valid(body) == valid, answers
        reply = api.post(f"/api/participants/{pid}/comprehension", json=body, headers=token)
        assert reply.status_code == (201 if valid else 422), (answers, reply.text)
        attempt += valid
    assert {r["attempt"] for r in rows(api, "comprehension.csv")} == {"1", "2"}
    while (trial := current_trial(api, me))["phase"] in ("tutorial", "training"):
        api.post(f"/api/participants/{pid}/responses", json={"episode": trial["episode"], "step": trial["step"], "value": 0},
                 headers=token).raise_for_status()
    questionnaire = request_body(spec, "/api/participants/{participant_id}/questionnaire")
    for answers, valid in QUESTIONNAIRES:
        assert questionnaire.is_valid({"answers": answers}) == valid, answers
        reply = api.post(f"/api/participants/{pid}/questionnaire", json={"answers": answers}, headers=token)
        assert reply.status_code == (201 if valid else 422), (answers, reply.text)
    assert {r["item"] for r in rows(api, "questionnaire.csv")} == {"learning", "change", "dog_owner", "comments"}


def test_required_text_is_blank_to_the_schema_as_it_is_to_the_server():
    """JSON Schema's \\s is not Python's white space (U+FEFF is white space to it, U+001C not): not_blank() is
    the server's rule, str.strip, written as a pattern."""
    pattern = jsonschema_rs.validator_for({"type": "string", "pattern": not_blank()})
    for text in ["a", " a ", "\ufeff", "\u200b", "\x1c", "\x85", "\u3000", "\t\n\r ", " \u00a0\u2028", ""]:
        assert pattern.is_valid(text) == bool(text.strip()), repr(text)


def test_a_whole_number_is_an_integer_however_it_is_written(api):
    """JSON Schema's integer admits 20910.0: the server takes it as 20910 (server.participants.schemas.whole_number) and
    refuses a fraction, a string or a boolean as before, storing nothing."""
    me = register(api)
    pid, token = me["participant_id"], {**bearer(me["token"]), "Content-Type": "application/json"}
    trial = current_trial(api, me)
    url = f"/api/participants/{pid}/responses"
    for episode in (b"0.5", b'"0"', b"true"):
        reply = api.post(url, content=b'{"episode": %s, "step": %d, "value": 10}' % (episode, trial["step"]), headers=token)
        assert (reply.status_code, reply.json()["detail"][0]["loc"]) == (422, ["body", "episode"]), reply.text
    assert rows(api, "responses.csv") == []
    reply = api.post(url, content=b'{"episode": %d.0, "step": %de0, "value": 10}' % (trial["episode"], trial["step"]),
                     headers=token)
    assert reply.status_code == 201, reply.text
    assert (reply.json()["episode"], reply.json()["step"]) == (trial["episode"], trial["step"])
    assert [(r["episode"], r["step"]) for r in rows(api, "responses.csv")] == [(str(trial["episode"]), str(trial["step"]))]
    reply = api.post(f"/api/participants/{pid}/comprehension", content=b'{"attempt": 1.0, "answers": {"avoid": "The '
                     b'green squares", "goal": "To the yellow square, as fast as possible"}}', headers=token)
    assert (reply.status_code, reply.json()) == (201, {"attempt": 1, "passed": True})
    live = api.post("/api/live-sessions", content=b'{"algorithm": "coach", "seed": 536870913.0}', headers=token)
    assert live.status_code == 201, live.text
    listed = api.get("/api/admin/live-sessions", headers=bearer(ADMIN_TOKEN)).json()
    assert [s["seed"] for s in listed if s["session_id"] == live.json()["session_id"]] == [536870913]


def test_each_documented_refusal_answers_as_its_schema_says(api):
    schema = schemathesis.openapi.from_dict(api.get("/openapi.json").json())
    me = register(api)
    pid, token = me["participant_id"], bearer(me["token"])
    robot_token = secrets.token_urlsafe(32)
    robot = api.post("/api/robot-study/participants", json={"platform": "direct"}, headers=bearer(robot_token)).json()
    json_body = {"Content-Type": "application/json"}
    cases = [  # (operation, request, status, detail)
        ("POST /api/participants/{participant_id}/comprehension",
         dict(url=f"/api/participants/{pid}/comprehension", json={"attempt": 1, "answers": {}}, headers=token),
         422, "answer every question of the check: avoid, goal"),
        ("POST /api/participants", dict(url="/api/participants", json={"platform": "direct"}, headers=bearer("a" * 32)),
         422, "a new participant's token must be 32 to 128 random URL-safe characters"),
        ("POST /api/participants/{participant_id}/responses",
         dict(url=f"/api/participants/{pid}/responses", json={"episode": -1, "step": 0, "value": 0}, headers=token),
         422, None),
        ("POST /api/participants/{participant_id}/responses",
         dict(url=f"/api/participants/{pid}/responses", content=b'{"episode": ', headers={**token, **json_body}),
         422, None),  # JSON cut short: FastAPI's json_invalid, at the offset
        ("POST /api/participants/{participant_id}/responses",
         dict(url=f"/api/participants/{pid}/responses", content=b'{"episode": "\xff"}', headers={**token, **json_body}),
         400, "There was an error parsing the body"),  # not UTF-8
        ("POST /api/participants", dict(url="/api/participants", content=b"{" + b" " * 70_000 + b"}", headers=json_body),
         413, "request body over 64 KB"),
        ("GET /api/participants/{participant_id}/trial", dict(url=f"/api/participants/{pid}/trial"),
         401, "missing or invalid token"),
        ("GET /api/admin/summary", dict(url="/api/admin/summary", headers=token), 401,
         "the admin token or a collaborator token required"),  # a study route: the admin or its collaborator
        ("GET /api/participants/{participant_id}/trial",
         dict(url=f"/api/participants/{robot['participant_id']}/trial", headers=bearer(robot_token)),
         403, "token belongs to another study's participant"),
    ]
    for label, request, status, detail in cases:
        method = label.split()[0]
        reply = api.request(method, **request)
        assert reply.status_code == status, (label, reply.text)
        if detail is not None:
            assert reply.json() == {"detail": detail}
        operation = schema[label.split()[1]][method]
        assert str(status) in operation.definition.raw["responses"], label
        operation.validate_response(reply)  # raises if the body is not what the schema describes


def test_every_refusal_is_described_and_a_503_says_when_to_retry(api):
    spec = api.get("/openapi.json").json()
    operations = [op for path in spec["paths"].values() for op in path.values()]
    for op in operations:
        for status, response in op["responses"].items():
            if status.startswith(("4", "5")):
                assert response["content"]["application/json"]["schema"] == {"$ref": "#/components/schemas/Problem"}, \
                    (op["operationId"], status)
        assert op["responses"]["503"]["headers"]["Retry-After"]["required"] is True
    problem = component(spec, "Problem")
    assert problem.is_valid({"detail": "server busy: retry after Retry-After seconds"})
    assert problem.is_valid({"detail": [{"loc": ["body", "episode"], "msg": "too big", "type": "less_than_equal"}]})
    # registration: the bearer token is one alternative, none the other
    assert spec["paths"]["/api/participants"]["post"]["security"] == [{"HTTPBearer": []}, {}]
