"""The researcher's texts, the comprehension check, the questionnaire and a pilot link, on the page."""

from __future__ import annotations

import json

import pytest

from server.core.config import Settings
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.static.pages import (
    RIGHT,
    answer_everything,
    exported,
    pass_check,
    saved_participant,
    shot,
)

pytestmark = [pytest.mark.browser, pytest.mark.slow]

SHORT = {  # a quick study (two conditions, short walks) with the researcher's own texts
    "layout": {"width": 4, "height": 2, "start": [0, 0], "goal": [3, 0], "green": [[1, 0], [2, 0]]},
    "behaviours": {"bad": ["right", "right", "right"], "good": ["up", "right", "right", "right", "down"],
                   "alright": ["up", "right", "right", "right", "down"]},
    "tutorial": ["up"],
    "conditions": {"improving": {"prior_label": "bad", "episodes": ["bad", "alright"]},
                   "steady": {"prior_label": "alright", "episodes": ["alright", "alright"]}},
    "texts": {
        "title": "Teach a puppy",
        "consent": {"researcher": "Dr A. Lovelace", "institution": "Analytical University", "contact": "ada@example.org",
                    "ethics_approval": "AU-IRB 2026-042", "payment": "£1.50 through the platform",
                    "duration": "About 2 minutes.", "summary": "A study of how people teach a puppy.",
                    "points": ["You may stop at any time."], "agree": "I consent"},
        "questionnaire": {"heading": "One last question", "intro": "Thanks!", "items": [
            {"id": "believed", "kind": "scale", "question": "Was the puppy learning?", "scale_min": 1, "scale_max": 5,
             "min_label": "no", "max_label": "yes"},
            {"id": "how", "kind": "text", "question": "How did you decide?", "required": False}]},
    },
}


@pytest.fixture(scope="module")
def short_site(tmp_path_factory):
    folder = tmp_path_factory.mktemp("texts")
    (folder / "protocol.json").write_text(json.dumps(SHORT))
    settings = Settings(database_url=f"sqlite:///{folder / 't.db'}", admin_token=ADMIN_TOKEN,
                        protocol_file=folder / "protocol.json")
    with LiveServer(settings) as server:
        yield server


def test_the_page_shows_the_researchers_texts_and_stores_check_and_questionnaire(short_site, new_page):
    page = new_page(viewport={"width": 390, "height": 844}, has_touch=True, is_mobile=True)
    page.goto(f"{short_site.url}/study/?cohort=pilot")
    page.wait_for_selector("#screen-consent:not([hidden])")
    assert page.title() == "Teach a puppy · CoachLab" and page.inner_text("#title") == "Teach a puppy"
    facts = page.inner_text("#consent-facts")
    for value in ("Dr A. Lovelace", "Analytical University", "ada@example.org", "AU-IRB 2026-042", "£1.50", "About 2 minutes."):
        assert value in facts
    assert page.inner_text("#consent") == "I consent"
    page.click("#consent")
    page.click("#instructions-next")
    pass_check(page, {**RIGHT, "avoid": "The grey squares"})  # wrong: the instructions again
    page.wait_for_selector("#screen-instructions:not([hidden])")
    assert page.is_visible("#instructions-retry") and "read the task again" in page.inner_text("#instructions-retry")
    shot(page, "check-retry-portrait")
    page.click("#instructions-next")
    pass_check(page)
    page.wait_for_selector("#screen-examples:not([hidden])")
    page.click("#screen-examples [data-next]")
    page.click("#screen-tutorial-intro [data-next]")
    answer_everything(page, until="questionnaire")
    assert page.inner_text("#questionnaire-heading") == "One last question"
    shot(page, "questionnaire-custom-portrait")
    page.check("#questionnaire input[name=believed][value='4']")
    page.fill("#questionnaire textarea[name=how]", "Treats near the goal.")
    page.click("#questionnaire button[type=submit]")
    page.wait_for_selector("#screen-done:not([hidden])")
    assert "pre-programmed" in page.inner_text("#debrief")  # the default debrief discloses the design
    assert "ada@example.org" in page.inner_text("#debrief-contact")
    me = saved_participant(page)
    check = exported(short_site, "comprehension", me)
    assert [(r["attempt"], r["item"], r["correct"]) for r in check] == [("1", "avoid", "0"), ("1", "goal", "1"),
                                                                          ("2", "avoid", "1"), ("2", "goal", "1")]
    answers = exported(short_site, "questionnaire", me)
    assert {r["item"]: r["answer"] for r in answers} == {"believed": "4", "how": "Treats near the goal."}
    (participant,) = exported(short_site, "participants", me)
    assert (participant["cohort"], participant["comprehension_attempts"]) == ("pilot", "2")
    assert {r["cohort"] for r in exported(short_site, "responses", me)} == {"pilot"}

