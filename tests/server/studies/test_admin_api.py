"""The studies' admin API on a real server (SQLite and PostgreSQL): made, listed, changed, exported, refused."""

from __future__ import annotations

import csv
import io

import pytest

from tests.factories import answer_all, bearer


def test_a_study_is_created_as_a_draft_listed_and_opened(api, admin):
    r = api.post("/api/admin/studies", json={"slug": "pilot", "kind": "dog", "title": "Pilot",
                                             "protocol": {"texts": {"title": "A pilot"}}, "exclude_studies": ["dog"]},
                 headers=admin)
    assert r.status_code == 201, r.text
    assert {k: r.json()[k] for k in ("slug", "kind", "title", "status", "exclude_studies", "protocol")} == {
        "slug": "pilot", "kind": "dog", "title": "Pilot", "status": "draft", "exclude_studies": ["dog"],
        "protocol": {"texts": {"title": "A pilot"}}}
    listed = {s["slug"]: s for s in api.get("/api/admin/studies", headers=admin).json()}
    assert sorted(listed) == ["dog", "pilot", "robot"] and listed["dog"]["status"] == "open"
    r = api.patch("/api/admin/studies/pilot", json={"status": "open", "title": "The pilot"}, headers=admin)
    assert (r.status_code, r.json()["status"], r.json()["title"]) == (200, "open", "The pilot")
    assert r.json()["opened_at"] is not None
    shown = api.get("/api/admin/studies/pilot", headers=admin).json()
    assert shown["status"] == "open" and shown["facts"]["final_episode"] == 3


@pytest.mark.parametrize("body, code, detail", [
    ({"slug": "Not Safe", "kind": "dog"}, 422, ["body", "slug"]),
    ({"slug": "dog", "kind": "dog"}, 409, "a study with this slug exists already"),
    ({"slug": "x", "kind": "robot", "exclude_studies": ["nowhere"]}, 409,
     "exclude_studies names a study that does not exist"),
    ({"slug": "x", "kind": "dog", "protocol": {"layout": {"start": [0, 0], "goal": [0, 0]}}}, 409,
     "protocol.layout: start and goal are the same cell"),
    ({"slug": "x", "kind": "dog", "protocol": {"conditions": {}}}, 409,
     "protocol: a protocol needs at least one condition"),
    ({"slug": "x", "kind": "robot", "protocol": {"test_episodes": 99}}, 409,
     "protocol.test_episodes: Input should be less than or equal to 32"),
])
def test_bad_studies_are_refused_with_a_sentence_and_nothing_is_stored(api, admin, body, code, detail):
    before = api.get("/api/admin/studies", headers=admin).json()
    r = api.post("/api/admin/studies", json=body, headers=admin)
    if isinstance(detail, list):  # refused by the body's schema: the field at fault
        assert r.status_code == code and [e["loc"] for e in r.json()["detail"]] == [detail]
    else:
        assert (r.status_code, r.json()) == (code, {"detail": detail})
    assert api.get("/api/admin/studies", headers=admin).json() == before


def test_unknown_slugs_and_forbidden_changes(api, admin):
    for method, path in (("get", "/api/admin/studies/nowhere"), ("patch", "/api/admin/studies/nowhere"),
                         ("get", "/api/admin/studies/nowhere/export/responses.csv"),
                         ("get", "/api/studies/nowhere"), ("post", "/api/studies/nowhere/participants")):
        body = {"platform": "direct"} if "participants" in path else {} if method == "patch" else None
        r = api.request(method.upper(), path, json=body, headers=admin)
        assert (path, r.status_code, r.json()) == (path, 404, {"detail": "no study has this slug"})
    api.post("/api/admin/studies", json={"slug": "s", "kind": "robot"}, headers=admin)
    assert api.patch("/api/admin/studies/s", json={"status": "closed"}, headers=admin).status_code == 200
    r = api.patch("/api/admin/studies/s", json={"status": "open", "title": "again"}, headers=admin)
    assert r.status_code == 409 and r.json()["detail"].startswith("this status change is not allowed")
    shown = api.get("/api/admin/studies/s", headers=admin).json()
    assert (shown["status"], shown["title"]) == ("closed", "s")
    r = api.patch("/api/admin/studies/s", json={"exclude_studies": ["nowhere"]}, headers=admin)
    assert (r.status_code, r.json()["detail"]) == (409, "exclude_studies names a study that does not exist")
    assert api.get("/api/admin/studies", headers={"Authorization": "Bearer nope"}).status_code == 401


def test_a_study_exports_only_its_own_rows_with_a_study_column(api, admin):
    api.post("/api/admin/studies", json={"slug": "second", "kind": "dog"}, headers=admin)
    api.patch("/api/admin/studies/second", json={"status": "open"}, headers=admin)
    mine = api.post("/api/studies/second/participants", json={"platform": "direct"}).json()
    answer_all(api, mine)
    other = api.post("/api/participants", json={"platform": "direct"}).json()
    answer_all(api, other)
    for slug, me in (("second", mine), ("dog", other)):
        for name in ("responses.csv", "participants.csv", "questionnaire.csv"):
            r = api.get(f"/api/admin/studies/{slug}/export/{name}", headers=admin)
            rows = list(csv.DictReader(io.StringIO(r.text)))
            assert rows and {(row["participant_id"], row["study"]) for row in rows} == {(me["participant_id"], slug)}
    summary = api.get("/api/admin/summary", headers=admin).json()  # the default study's, its answers only
    assert summary["responses"] == len(export_rows(api, admin, "dog")) and summary["cohorts"]["live"] == 1
    old = list(csv.DictReader(io.StringIO(api.get("/api/admin/export/participants.csv", headers=admin).text)))
    assert [row["participant_id"] for row in old] == [other["participant_id"]]  # the old URL: the default study's
    facts = api.get("/api/admin/studies/second/export/study.json", headers=admin).json()
    assert facts["conditions"] == ["improving", "steady", "degrading"]
    r = api.get("/api/admin/studies/second/export/robot_curves.csv", headers=admin)
    assert (r.status_code, r.json()["detail"]) == (404, "this study's kind has no export file of this name")
    r = api.get(f"/api/participants/{mine['participant_id']}/trial", headers=bearer(mine["token"]))
    assert r.json()["phase"] == "done"


def export_rows(api, admin, slug: str) -> list[dict]:
    return list(csv.DictReader(io.StringIO(api.get(f"/api/admin/studies/{slug}/export/responses.csv",
                                                   headers=admin).text)))
