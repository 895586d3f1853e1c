"""Two dog studies with different protocols and a robot study side by side on one server, a crowd in each
(`coachlab crowd --study SLUG`): one study's export, counts, balance and report never hold the other's rows."""

from __future__ import annotations

import csv
import json

import httpx
import pytest

from server.cli import main
from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import bearer
from tests.server.robot_study.conftest import SHORT as SHORT_ROBOT

pytestmark = pytest.mark.slow

TWO = {"conditions": {"improving": {"prior_label": "bad", "episodes": ["bad", "bad", "alright"], "alternative": "greater"},
                      "steady": {"prior_label": "alright", "episodes": ["alright"] * 3}}}


def test_two_dog_studies_and_a_robot_study_with_a_crowd_each_stay_apart(fresh_database_url, tmp_path, capsys):
    admin = bearer(ADMIN_TOKEN)
    with LiveServer(Settings(database_url=fresh_database_url, admin_token=ADMIN_TOKEN)) as server:
        robot = {**SHORT_ROBOT, "curve_every": 5}
        for slug, kind, protocol in (("first", "dog", None), ("second", "dog", TWO), ("third", "robot", robot)):
            assert httpx.post(f"{server.url}/api/admin/studies", headers=admin,
                              json={"slug": slug, "kind": kind, "protocol": protocol}).status_code == 201
            assert httpx.patch(f"{server.url}/api/admin/studies/{slug}", headers=admin,
                               json={"status": "open"}).status_code == 200
        for slug, n in (("first", 6), ("second", 4)):
            assert main(["crowd", "--url", server.url, "--study", slug, "--participants", str(n), "--concurrency", "3",
                         "--no-progress", "--seed", str(n)]) == 0
            assert f"completed {n}/{n} participants" in capsys.readouterr().out
        assert main(["crowd", "--url", server.url, "--study", "third", "--participants", "2", "--concurrency", "2",
                     "--no-progress"]) == 0
        assert "completed 2/2 robot-study participants" in capsys.readouterr().out
        studies = {s["slug"]: s for s in httpx.get(f"{server.url}/api/admin/studies", headers=admin).json()}
    first, second = studies["first"]["counts"]["synthetic"], studies["second"]["counts"]["synthetic"]
    assert {c: v["completed"] for c, v in first.items()} == {"improving": 2, "steady": 2, "degrading": 2}
    assert {c: v["completed"] for c, v in second.items()} == {"improving": 2, "steady": 2}  # balanced on its own
    assert studies["dog"]["counts"] == {} and studies["robot"]["counts"] == {}
    assert sum(v["completed"] for v in studies["third"]["counts"]["synthetic"].values()) == 2
    assert main(["crowd", "--url", "http://127.0.0.1:9", "--study", "nowhere", "--participants", "1"]) == 2
    assert main(["export", "--database-url", fresh_database_url, "--out", str(tmp_path / "all")]) == 0
    ids = {}
    for slug, n in (("first", 6), ("second", 4)):
        out = tmp_path / slug
        assert main(["export", "--database-url", fresh_database_url, "--study", slug, "--out", str(out)]) == 0
        people = list(csv.DictReader((out / "participants.csv").open()))
        answers = list(csv.DictReader((out / "responses.csv").open()))
        ids[slug] = {p["participant_id"] for p in people}
        assert len(people) == n and {p["study"] for p in people} == {slug}
        assert {r["participant_id"] for r in answers} == ids[slug] and {r["study"] for r in answers} == {slug}
        assert (tmp_path / "all" / slug / "participants.csv").read_text() == (out / "participants.csv").read_text()
        facts = json.loads((out / "study.json").read_text())
        assert facts["conditions"] == (["improving", "steady"] if slug == "second" else
                                       ["improving", "steady", "degrading"])
    assert not ids["first"] & ids["second"]
    assert list(csv.DictReader((tmp_path / "all" / "participants.csv").open())) == []  # the default study's: empty
    out = tmp_path / "third"
    assert main(["export", "--database-url", fresh_database_url, "--study", "third", "--out", str(out)]) == 0
    robots = list(csv.DictReader((out / "robot_participants.csv").open()))
    assert len(robots) == 2 and {p["study"] for p in robots} == {"third"}
    assert not {p["participant_id"] for p in robots} & (ids["first"] | ids["second"])
    assert not (out / "participants.csv").exists() and not (out / "responses.csv").exists()  # no dog files in it
    capsys.readouterr()
    assert main(["report", "robot", "--database-url", fresh_database_url, "--study", "third", "--cohort", "synthetic",
                 "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["participants"]["n"] == 2
    capsys.readouterr()
    assert main(["report", "dog", "--database-url", fresh_database_url, "--study", "second", "--cohort", "synthetic",
                 "--format", "json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert sorted(report["conditions"]) == ["improving", "steady"] and report["participants"]["n"] == 4
