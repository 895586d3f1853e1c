"""A study's own link: one participant through a second dog study at /s/{slug}/, which shows that study's texts
and stores its answers in that study; a draft's link says it has not started."""

from __future__ import annotations

import csv
import io

import httpx
import pytest

from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import bearer
from tests.static.pages import (
    answer_everything,
    fill_questionnaire,
    saved_participant,
    start,
)
from tests.static.test_dog_texts import SHORT

pytestmark = [pytest.mark.browser, pytest.mark.slow]

SECOND = {**SHORT, "texts": {**SHORT["texts"], "questionnaire": None, "title": "The replication"}}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    folder = tmp_path_factory.mktemp("links")
    with LiveServer(Settings(database_url=f"sqlite:///{folder / 'l.db'}", admin_token=ADMIN_TOKEN)) as live:
        admin = bearer(ADMIN_TOKEN)
        for slug, protocol, status in (("replication", SECOND, "open"), ("later", None, None)):
            r = httpx.post(f"{live.url}/api/admin/studies", headers=admin,
                           json={"slug": slug, "kind": "dog", "protocol": protocol})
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
