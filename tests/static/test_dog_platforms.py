"""Crowd platforms on the page: one payment per worker, links without their ids, and errors in sentences."""

from __future__ import annotations

import json

import httpx
import pytest

from tests.conftest import ADMIN_TOKEN
from tests.factories import bearer
from tests.static.pages import (
    answer_everything,
    exported,
    shot,
    start,
    wait_for_turn,
    wait_until,
)

pytestmark = [pytest.mark.browser, pytest.mark.slow]
SANDBOX = "https%3A%2F%2Fworkersandbox.mturk.com"


def _summary(site) -> dict:
    return httpx.get(f"{site.url}/api/admin/summary", headers=bearer(ADMIN_TOKEN)).json()


def test_an_mturk_worker_on_a_second_assignment_is_told_to_return_it_before_consent(site, new_page):
    """Item 3: the old completion code never goes out with another assignment."""
    page = new_page()
    posted: list[str] = []
    page.context.route("https://workersandbox.mturk.com/**", lambda route: (
        posted.append(route.request.post_data), route.fulfill(status=200, body="<p>HIT submitted</p>", content_type="text/html")))
    page.goto(f"{site.url}/study/?workerId=W31&assignmentId=A31&hitId=H31&turkSubmitTo={SANDBOX}")
    start(page)
    answer_everything(page)
    code = page.inner_text("#completion-code")
    page.wait_for_url("https://workersandbox.mturk.com/mturk/externalSubmit")
    assert posted == [f"assignmentId=A31&completion_code={code}"]
    # the same browser, a new HIT
    page.goto(f"{site.url}/study/?workerId=W31&assignmentId=A32&hitId=H32&turkSubmitTo={SANDBOX}")
    page.wait_for_selector("#screen-blocked:not([hidden])")
    assert page.is_hidden("#screen-consent") and page.inner_text("#completion-code") == ""
    assert "return this HIT" in page.inner_text("#blocked-text")
    page.wait_for_timeout(3500)  # longer than the page waits before submitting a HIT
    assert len(posted) == 1
    # the first assignment's page still resumes to its own code
    page.goto(f"{site.url}/study/?workerId=W31&assignmentId=A31&hitId=H31")
    page.wait_for_selector("#screen-done:not([hidden])")
    assert page.inner_text("#completion-code") == code
    assert "paste it into the completion code box" in page.inner_text("#code-note")  # no turkSubmitTo: a bare code
    # a fresh browser is told before consent too
    fresh = new_page()
    fresh.goto(f"{site.url}/study/?workerId=W31&assignmentId=A33&hitId=H33&turkSubmitTo={SANDBOX}")
    fresh.wait_for_selector("#screen-blocked:not([hidden])")
    assert "return this HIT" in fresh.inner_text("#blocked-text")
    assert [p["assignment_id"] for p in exported(site, "participants") if p["assignment_id"].startswith("A3")] == ["A31"]


def test_a_prolific_participant_in_a_new_session_is_told_to_return_it(site, new_page):
    page = new_page()
    page.goto(f"{site.url}/study/?PROLIFIC_PID=P41&STUDY_ID=S4&SESSION_ID=X41")
    start(page)
    answer_everything(page)
    code = page.inner_text("#completion-code")
    assert "enter it on Prolific" in page.inner_text("#code-note")  # no completion link configured: a bare code
    page.goto(f"{site.url}/study/?PROLIFIC_PID=P41&STUDY_ID=S4&SESSION_ID=X42")
    page.wait_for_selector("#screen-blocked:not([hidden])")
    assert "return this submission on Prolific" in page.inner_text("#blocked-text")
    assert code not in page.content()


@pytest.mark.parametrize("query, platform", [
    ("PROLIFIC_PID=%7B%7B%25PROLIFIC_PID%25%7D%7D&STUDY_ID=S&SESSION_ID=X", "Prolific"),  # placeholders left in
    ("STUDY_ID=S5", "Prolific"),
    ("assignmentId=A5&hitId=H5&turkSubmitTo=" + SANDBOX, "Mechanical Turk"),
    ("workerId=W5&hitId=H5", "Mechanical Turk"),
])
def test_a_platform_link_without_its_ids_says_where_to_open_it(site, sized_page, query, platform):
    """Item 9: before consent, a sentence instead of a raw validation error; nobody is registered."""
    before = _summary(site)
    sized_page.goto(f"{site.url}/study/?{query}")
    sized_page.wait_for_selector("#screen-blocked:not([hidden])")
    assert sized_page.inner_text("#blocked-title") == f"Please open this study from {platform}"
    assert f"Go back to {platform}" in sized_page.inner_text("#blocked-text")
    assert sized_page.is_hidden("#error-banner")
    shot(sized_page, f"no-ids-{sized_page.size}")
    assert _summary(site) == before


def _error_text(page) -> str:
    page.wait_for_selector("#error-banner:not([hidden])")
    return page.inner_text("#error-text")


def test_errors_are_sentences_that_say_what_to_do(site, sized_page):
    """Item 9: a refused registration and a broken server answer, as a participant reads them."""
    page = sized_page
    raw = [{"type": "value_error", "loc": ["body"], "msg": "Value error, worker_id is required"}]
    page.route("**/api/participants", lambda route: route.fulfill(status=422, content_type="application/json",
                                                                  body=json.dumps({"detail": raw})))
    page.goto(f"{site.url}/study/")
    page.click("#consent")
    text = _error_text(page)
    assert text.startswith("This study link is not valid. Please open the study again")
    assert "value_error" not in text and "[" not in text and "saved" not in text  # nothing was saved
    page.unroute("**/api/participants")
    refusing = []  # the answers' route is in place before the page loads (not added between two key presses)

    def responses(route) -> None:
        if refusing:
            route.fulfill(status=404, content_type="application/json", body=json.dumps({"detail": "Not Found"}))
        else:
            route.continue_()

    page.route("**/responses", responses)
    page.reload()
    start(page)
    assert wait_for_turn(page) == "answer"
    page.keyboard.press("Enter")  # one answer saved...
    wait_until(page, "document.querySelector('#progress').textContent.startsWith('2 /')")
    assert wait_for_turn(page) == "answer"
    refusing.append(True)
    page.keyboard.press("Enter")  # ...then the next is refused
    text = _error_text(page)
    assert text.startswith("Something went wrong on our side. Reload the page to try again")
    assert "Your answers so far are saved." in text and "Not Found" not in text
    assert page.inner_text("#trial-status") == ""  # no "Saving..." left under the banner
    assert "Contact: " in text
    shot(page, f"error-{page.size}", full_page=False)
