"""A study's own link: one participant through a second dog study and one through a second robot study at
/s/{slug}/, each shown its study's texts and stored in that study only; a draft's link says it has not started."""

from __future__ import annotations

import csv
import io

import httpx
import pytest

from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import bearer
from tests.server.robot_study.conftest import SHORT as SHORT_ROBOT
from tests.static.pages import (
    answer_everything,
    fill_questionnaire,
    saved_participant,
    start,
)
from tests.static.test_dog_texts import SHORT

pytestmark = [pytest.mark.browser, pytest.mark.slow]

SECOND = {**SHORT, "texts": {**SHORT["texts"], "questionnaire": None, "title": "The replication"}}
ROBOT_SECOND = {**SHORT_ROBOT, "texts": {"title": "Teach the robot again", "questionnaire": None}}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    folder = tmp_path_factory.mktemp("links")
    with LiveServer(Settings(database_url=f"sqlite:///{folder / 'l.db'}", admin_token=ADMIN_TOKEN)) as live:
        admin = bearer(ADMIN_TOKEN)
        for slug, kind, protocol, status in (("replication", "dog", SECOND, "open"), ("later", "dog", None, None),
                                             ("robot-again", "robot", ROBOT_SECOND, "open")):
            r = httpx.post(f"{live.url}/api/admin/studies", headers=admin,
                           json={"slug": slug, "kind": kind, "protocol": protocol})
            assert r.status_code == 201, r.text
            if status:
                httpx.patch(f"{live.url}/api/admin/studies/{slug}", json={"status": status}, headers=admin)
        yield live


def export(server, slug: str, name: str) -> list[dict]:
    text = httpx.get(f"{server.url}/api/admin/studies/{slug}/export/{name}.csv", headers=bearer(ADMIN_TOKEN)).text
    return list(csv.DictReader(io.StringIO(text)))


def test_a_participant_takes_a_second_dog_study_by_its_link(server, page):
    page.goto(f"{server.url}/s/replication/")
    page.wait_for_selector("#screen-consent:not([hidden])")
    assert page.inner_text("#title") == "The replication" and "Dr A. Lovelace" in page.inner_text("#consent-facts")
    start(page)
    answer_everything(page)
    page.wait_for_selector("#screen-done:not([hidden])")
    me = saved_participant(page, "coachlab:s:replication:direct:direct")
    rows = export(server, "replication", "responses")
    assert rows and {(r["participant_id"], r["study"]) for r in rows} == {(me, "replication")}
    assert export(server, "dog", "responses") == []  # the default study holds none of them
    page.goto(f"{server.url}/study/")  # the default study, in the same browser: a new participant there
    page.wait_for_selector("#screen-consent:not([hidden])")
    assert page.inner_text("#title") != "The replication"
    start(page)
    answer_everything(page, until="questionnaire")
    fill_questionnaire(page)
    page.wait_for_selector("#screen-done:not([hidden])")
    assert [r["participant_id"] for r in export(server, "dog", "participants")] == [saved_participant(page)]


def test_a_drafts_link_says_it_has_not_started(server, page):
    page.goto(f"{server.url}/s/later/?cohort=pilot")
    page.wait_for_selector("#screen-blocked:not([hidden])")
    assert "This study has not started" in page.inner_text("#screen-blocked")
    assert httpx.get(f"{server.url}/s/nowhere/").json() == {"detail": "no study has this slug"}


def test_a_participant_takes_a_second_robot_study_by_its_link(server, page):
    page.goto(f"{server.url}/s/robot-again/")
    page.wait_for_selector("#screen-consent:not([hidden])")
    assert page.inner_text("#title") == "Teach the robot again"
    page.click("#consent")
    page.wait_for_selector("#screen-instructions:not([hidden])")
    assert "5 seconds" in page.inner_text("#screen-instructions")  # this study's budget, not the default's
    page.click("#instructions-next")
    page.wait_for_selector("#live-next:not([hidden])", timeout=60_000)  # the practice's time runs out
    page.click("#live-next")
    page.wait_for_selector("#screen-test:not([hidden])", timeout=120_000)
    page.wait_for_selector("#test-next:not([hidden])", timeout=180_000)
    page.click("#test-next")  # no questionnaire in this study: the debrief next
    page.wait_for_selector("#screen-done:not([hidden])")
    assert len(page.text_content("#completion-code")) == 10
    me = saved_participant(page, "coachlab:robot:s:robot-again:direct:direct")
    assert [r["participant_id"] for r in export(server, "robot-again", "robot_participants")] == [me]
    assert export(server, "robot", "robot_participants") == []  # the default robot study holds none of them
