"""A study's participants on a real server (SQLite and PostgreSQL): its status rules, who may take part,
balance per study, and a token that works in its own study only."""

from __future__ import annotations

import pytest

from tests.factories import LiveSocket, answer_all, bearer, current_trial


def make(api, admin, slug: str, kind: str = "dog", status: str | None = "open", **body) -> None:
    r = api.post("/api/admin/studies", json={"slug": slug, "kind": kind, **body}, headers=admin)
    assert r.status_code == 201, r.text
    if status is not None:
        assert api.patch(f"/api/admin/studies/{slug}", json={"status": status}, headers=admin).status_code == 200


def join(api, slug: str, **ids):
    return api.post(f"/api/studies/{slug}/participants", json={"platform": "direct", **ids})


def test_the_page_of_a_study_says_its_kind_status_and_texts(api, admin):
    make(api, admin, "replication", protocol={"texts": {"title": "The replication"}}, status=None)
    page = api.get("/api/studies/replication").json()
    assert (page["kind"], page["status"], page["notice"], page["texts"]["title"]) == (
        "dog", "draft", "this study has not started", "The replication")
    assert page["example_order"] == ["bad", "alright", "good"]
    make(api, admin, "robots", kind="robot", protocol={"budget_seconds": 60})
    page = api.get("/api/studies/robots").json()
    assert (page["kind"], page["status"], page["notice"], page["budget_seconds"]) == ("robot", "open", None, 60)
    assert api.get("/api/studies/dog").json()["texts"] == api.get("/api/study").json()["texts"]


def test_the_page_shows_a_change_made_here_at_once_and_one_made_elsewhere_after_its_fresh_time(
        api, admin, live_server, capsys, monkeypatch):
    from server.cli import main
    from server.studies import service

    monkeypatch.setattr(service, "PAGE_FRESH_S", 60.0)  # a slow machine's pause must not look like the time passing
    make(api, admin, "s")
    assert api.get("/api/studies/s").json()["status"] == "open"
    api.patch("/api/admin/studies/s", json={"status": "paused"}, headers=admin)
    assert api.get("/api/studies/s").json()["notice"] == "this study is paused: it takes no new participants for now"
    assert main(["study", "--database-url", live_server.settings.database_url, "close", "s"]) == 0  # another process
    capsys.readouterr()
    assert api.get("/api/studies/s").json()["status"] == "paused"  # the page this app read, not yet PAGE_FRESH_S old
    assert join(api, "s").json() == {"detail": "this study is closed"}  # registration reads the row itself
    monkeypatch.setattr(service, "PAGE_FRESH_S", 0.0)
    assert api.get("/api/studies/s").json()["notice"] == "this study is closed"


def test_draft_paused_and_closed_studies_refuse_as_their_status_says(api, admin):
    make(api, admin, "s", status=None)
    r = join(api, "s")
    assert (r.status_code, r.json()) == (409, {"detail": "this study has not started"})
    api.patch("/api/admin/studies/s", json={"status": "open"}, headers=admin)
    inside, finished = join(api, "s").json(), join(api, "s").json()
    answer_all(api, finished)
    api.patch("/api/admin/studies/s", json={"status": "paused"}, headers=admin)
    r = join(api, "s")
    assert (r.status_code, r.json()) == (409, {"detail": "this study is paused: it takes no new participants for now"})
    trial = current_trial(api, inside)  # those already in continue
    assert api.post(f"/api/participants/{inside['participant_id']}/responses", headers=bearer(inside["token"]),
                    json={"episode": trial["episode"], "step": trial["step"], "value": 5}).status_code == 201
    api.patch("/api/admin/studies/s", json={"status": "closed"}, headers=admin)
    assert join(api, "s").json() == {"detail": "this study is closed"}
    r = api.get(f"/api/participants/{inside['participant_id']}/trial", headers=bearer(inside["token"]))
    assert (r.status_code, r.json()) == (409, {"detail": "this study is closed"})
    r = api.get(f"/api/participants/{finished['participant_id']}/trial", headers=bearer(finished["token"]))
    assert r.status_code == 200 and r.json()["phase"] == "done" and r.json()["completion_code"]


def test_once_per_study_and_its_exclusions(api, admin):
    make(api, admin, "first")
    make(api, admin, "second")
    make(api, admin, "third", exclude_studies=["first"])
    ids = {"platform": "prolific", "worker_id": "P1", "study_id": "S", "session_id": "X1"}
    assert api.post("/api/studies/first/participants", json=ids).status_code == 201
    assert api.post("/api/studies/first/participants", json=ids | {"session_id": "X2"}).json() == {
        "detail": "already participated"}
    assert api.post("/api/studies/second/participants", json=ids | {"session_id": "X3"}).status_code == 201
    r = api.post("/api/studies/third/eligibility", json=ids | {"session_id": "X4"})
    assert (r.status_code, r.json()) == (409, {"detail": "already participated"})
    assert api.post("/api/studies/third/participants", json=ids | {"session_id": "X4"}).status_code == 409
    assert api.post("/api/studies/third/participants", json=ids | {"worker_id": "P2"}).status_code == 201
    # the default studies keep today's rule: once across both
    assert api.post("/api/participants", json=ids | {"worker_id": "P3"}).status_code == 201
    assert api.post("/api/robot-study/participants", json=ids | {"worker_id": "P3", "session_id": "X9"}).json() == {
        "detail": "already participated"}


def test_a_token_works_in_its_own_study_only(api, admin):
    make(api, admin, "a")
    make(api, admin, "b")
    make(api, admin, "r", kind="robot")
    mine = join(api, "a").json()
    r = api.post("/api/studies/b/participants", json={"platform": "direct"}, headers=bearer(mine["token"]))
    assert (r.status_code, r.json()) == (403, {"detail": "token belongs to another study's participant"})
    robot = join(api, "r").json()
    me = f"/api/participants/{robot['participant_id']}"
    for method, path in (("GET", f"{me}/trial"), ("POST", f"{me}/responses"), ("POST", f"{me}/questionnaire")):
        r = api.request(method, path, headers=bearer(robot["token"]),
                        json=None if method == "GET" else {"episode": 0, "step": 0, "value": 1} if "resp" in path
                        else {"answers": {}})
        assert (path, r.status_code, r.json()) == (path, 403, {"detail": "token belongs to another study's participant"})
    r = api.get(f"/api/robot-study/participants/{mine['participant_id']}", headers=bearer(mine["token"]))
    assert (r.status_code, r.json()) == (403, {"detail": "token belongs to another study's participant"})
    assert api.get(f"/api/robot-study/participants/{robot['participant_id']}",
                   headers=bearer(robot["token"])).json()["phase"] == "practice"


def test_the_live_socket_refuses_another_studys_token_with_4403(api, admin, live_server):
    make(api, admin, "r1", kind="robot")
    make(api, admin, "r2", kind="robot")
    make(api, admin, "d")
    people = {name: join(api, slug).json() for name, slug in (("r1", "r1"), ("r1-other", "r1"), ("r2", "r2"), ("d", "d"))}
    practice = {slug: api.get(f"/api/robot-study/participants/{p['participant_id']}",
                              headers=bearer(p["token"])).json()["practice"] for slug, p in people.items() if slug != "d"}
    target = practice["r1"]
    for token, refused in (
            (practice["r2"]["token"], (4403, "token belongs to another study's participant")),  # its own session's
            (people["r2"]["token"], (4403, "token belongs to another study's participant")),  # the participant's own
            (people["d"]["token"], (4403, "token belongs to another study's participant")),
            (practice["r1-other"]["token"], (4403, "token belongs to another participant")),
            ("no-ones-token-" + "x" * 30, (4401, "missing or invalid token"))):
        with LiveSocket(live_server.url, target, token=token) as ws:
            assert ws.closed_with() == refused
    with LiveSocket(live_server.url, target) as ws:  # its own token still drives it
        assert ws.frame()["step"] >= 0


@pytest.mark.parametrize("n", [6])
def test_balance_is_per_study(api, admin, n):
    make(api, admin, "one", protocol={"conditions": {
        "steady": {"prior_label": "alright", "episodes": ["alright", "alright", "alright"]}}})
    make(api, admin, "two")
    for _ in range(n):
        assert join(api, "one").json()["condition"] == "steady"
    conditions = sorted(join(api, "two").json()["condition"] for _ in range(3))
    assert conditions == ["degrading", "improving", "steady"]  # study one's six steady count nothing here
    counts = {s["slug"]: s["counts"] for s in api.get("/api/admin/studies", headers=admin).json()}
    assert counts["one"]["live"]["steady"]["started"] == n and counts["two"]["live"]["steady"]["started"] == 1


def test_a_protocol_changes_only_before_live_participants_join(api, admin):
    make(api, admin, "p", status=None)
    r = api.patch("/api/admin/studies/p", json={"protocol": {"texts": {"title": "Second draft"}}}, headers=admin)
    assert r.status_code == 200 and api.get("/api/studies/p").json()["texts"]["title"] == "Second draft"
    r = api.patch("/api/admin/studies/p", json={"protocol": {"tutorial": ["nowhere"]}}, headers=admin)
    assert r.status_code == 409 and r.json()["detail"].startswith("protocol.tutorial.0")
    api.patch("/api/admin/studies/p", json={"status": "open"}, headers=admin)
    join(api, "p")
    r = api.patch("/api/admin/studies/p", json={"protocol": {}, "title": "t"}, headers=admin)
    assert (r.status_code, r.json()) == (409, {"detail": "a study's protocol is fixed once live participants have "
                                                         "joined: copy it to a new study"})
    shown = api.get("/api/admin/studies/p", headers=admin).json()
    assert (shown["protocol"], shown["title"]) == ({"texts": {"title": "Second draft"}}, "p")


def test_a_studys_link_serves_its_kinds_page(api, admin):
    make(api, admin, "robots", kind="robot")
    make(api, admin, "dogs")
    for slug, base, script in (("robots", "/robot-study/", "robot.js"), ("dogs", "/study/", "dog.js")):
        r = api.get(f"/s/{slug}/?PROLIFIC_PID=p&STUDY_ID=s&SESSION_ID=x")
        assert r.status_code == 200 and f'<base href="{base}">' in r.text and f'src="{script}"' in r.text
        assert "base-uri 'self'" in r.headers["content-security-policy"]
        assert api.get(f"/s/{slug}?cohort=pilot", follow_redirects=False).headers["location"] == f"/s/{slug}/?cohort=pilot"
    assert (api.get("/s/nowhere/").status_code, api.get("/s/nowhere/").json()) == (404, {"detail": "no study has this slug"})
