"""The participant's page in Debian's Chromium, driven by Playwright, against a real server."""

from __future__ import annotations

import httpx
import pytest

from server.core.config import Settings
from study.dog.texts import DEFAULT_DEBRIEF
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import bearer
from tests.static.pages import (
    answer_everything,
    exported,
    fill_questionnaire,
    pass_check,
    saved_participant,
    set_by_keyboard,
    shot,
    start,
    wait_for_turn,
    wait_until,
)

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def test_a_participant_completes_the_study_through_the_page(site, animated_page):
    page = animated_page
    page.goto(f"{site.url}/study/")
    shot(page, "consent")
    page.click("#consent")
    page.wait_for_selector("#screen-instructions:not([hidden])")
    shot(page, "instructions")
    page.click("#instructions-next")
    pass_check(page)
    page.wait_for_timeout(1500)
    shot(page, "examples")
    page.click("#screen-examples [data-next]")
    page.click("#screen-tutorial-intro [data-next]")

    expected: list[float] = []
    training_answered = 0
    reloaded = False
    while (turn := wait_for_turn(page)) != "done":
        if turn == "prior":
            assert page.inner_text("#prior-label") in {"bad", "alright", "good"}
            shot(page, "prior")
            page.click("#screen-prior [data-next]")
            wait_until(page, "document.body.dataset.screen === 'trial'")
            continue
        if turn == "questionnaire":
            shot(page, "questionnaire")
            fill_questionnaire(page)
            continue
        title = page.inner_text("#trial-title")
        if training_answered == 4 and not reloaded:  # a reload mid-episode resumes at this very trial
            page.reload()
            assert wait_for_turn(page) == "answer"
            assert page.inner_text("#trial-title") == title
            reloaded = True
        n = len(expected)
        if n == 1:
            page.keyboard.press("Enter")  # untouched: "do nothing"
            expected.append(0.0)
        elif n == 2:  # the mouse: click three quarters of the way along the slider
            box = page.locator("#slider").bounding_box()
            page.mouse.click(box["x"] + box["width"] * 0.75, box["y"] + box["height"] / 2)
            shown = float(page.inner_text("#slider-value").split(" ")[0])
            assert 15 < shown < 35
            page.click("#submit")
            expected.append(shown)
        else:
            value = (n * 17) % 101 - 50
            set_by_keyboard(page, value)
            if n == 5:
                shot(page, "trial")
            page.keyboard.press("Enter")
            if n == 6:
                page.keyboard.press("Enter")  # an impatient double submit stores one answer
            expected.append(float(value))
        if "Walk" in title:
            training_answered += 1
    assert reloaded
    shot(page, "done")
    code = page.inner_text("#completion-code")
    assert page.inner_text("#code-note") == DEFAULT_DEBRIEF.code_note  # a bare code says what to do with it
    rows = exported(site, "responses", saved_participant(page))
    assert [float(r["value"]) for r in rows] == expected
    assert rows[1]["touched"] == "0" and rows[3]["touched"] == "1"
    assert all(float(r["latency_ms"]) > 0 for r in rows)
    (participant,) = exported(site, "participants", saved_participant(page))
    assert (participant["completion_code"], participant["status"]) == (code, "completed")
    page.reload()  # the debrief stays put
    page.wait_for_selector("#screen-done:not([hidden])")
    assert page.inner_text("#completion-code") == code


def test_mturk_preview_shows_the_task_and_registers_nobody(site, page):
    before = httpx.get(f"{site.url}/api/admin/summary", headers=bearer(ADMIN_TOKEN)).json()
    page.goto(f"{site.url}/?assignmentId=ASSIGNMENT_ID_NOT_AVAILABLE&hitId=H1")
    page.wait_for_selector("#preview-banner:not([hidden])")
    assert page.is_visible("#screen-instructions") and page.is_disabled("#instructions-next")
    shot(page, "preview")
    after = httpx.get(f"{site.url}/api/admin/summary", headers=bearer(ADMIN_TOKEN)).json()
    assert after == before


def test_mturk_worker_submits_the_hit_and_cannot_return(site, new_page):
    query = "workerId=WK9&assignmentId=AS9&hitId=H9&turkSubmitTo=https%3A%2F%2Fworkersandbox.mturk.com"
    page = new_page(viewport={"width": 390, "height": 844}, has_touch=True, is_mobile=True)  # a phone
    submitted: list[str] = []

    def mturk(route):
        submitted.append(route.request.post_data)
        route.fulfill(status=200, body="<p>HIT submitted</p>", content_type="text/html")

    page.route("https://workersandbox.mturk.com/**", mturk)
    lost = []

    def lose_first_answer(route):  # the server commits the registration, the answer never arrives
        if not lost:
            lost.append(route.fetch().status)
            route.abort("connectionreset")
        else:
            route.continue_()

    page.route("**/api/participants", lose_first_answer)
    page.goto(f"{site.url}/study/?{query}")
    start(page)
    assert lost == [201]  # ...and the retry resumed the same participant instead of a 409

    def tap(page):
        box = page.locator("#slider").bounding_box()
        page.touchscreen.tap(box["x"] + box["width"] * 0.9, box["y"] + box["height"] / 2)
        if page.inner_text("#trial-title").startswith("Walk 2"):
            shot(page, "trial-phone")

    answer_everything(page, tap)
    code = page.inner_text("#completion-code")
    shot(page, "done-phone")
    page.wait_for_url("https://workersandbox.mturk.com/mturk/externalSubmit")
    assert submitted == [f"assignmentId=AS9&completion_code={code}"]
    (row,) = [p for p in exported(site, "participants") if p["assignment_id"] == "AS9"]
    rows = exported(site, "responses", row["participant_id"])
    assert row["status"] == "completed" and len(rows) == int(row["n_responses"])
    assert all(float(r["value"]) > 30 and r["touched"] == "1" for r in rows)
    # the same worker in a fresh browser is told they already took part
    again = new_page()
    again.goto(f"{site.url}/study/?{query}")
    again.wait_for_selector("#screen-blocked:not([hidden])")
    assert "already taken part" in again.inner_text("#blocked-title")


def test_a_foreign_submit_target_gets_no_form(site, page):
    page.goto(f"{site.url}/study/?workerId=WK10&assignmentId=AS10&hitId=H&turkSubmitTo=javascript%3Aalert(1)%2F%2F")
    start(page)
    answer_everything(page)
    assert page.is_hidden("#mturk-form") and page.inner_text("#completion-code")


def test_prolific_participants_return_to_prolific(tmp_path, new_page):
    url = "https://app.prolific.com/submissions/complete?cc=CL4B"
    settings = Settings(database_url=f"sqlite:///{tmp_path / 'p.db'}", admin_token=ADMIN_TOKEN, prolific_completion_url=url)
    with LiveServer(settings) as server:
        assert url not in httpx.get(f"{server.url}/api/study").text  # not given away before the end
        page = new_page()
        page.route("https://app.prolific.com/**", lambda route: route.fulfill(status=200, body="ok"))
        page.goto(f"{server.url}/study/?PROLIFIC_PID=PP1&STUDY_ID=S1&SESSION_ID=X1")
        start(page)
        page.reload()  # resumes mid-practice
        answer_everything(page)
        page.wait_for_url(url)


def test_reload_on_every_introductory_screen_stays_there(site, page):
    page.goto(f"{site.url}/study/")
    page.click("#consent")
    for screen, act in (("instructions", lambda: page.click("#instructions-next")),
                        ("comprehension", lambda: pass_check(page)),
                        ("examples", lambda: page.click("#screen-examples [data-next]")),
                        ("tutorial-intro", None)):
        page.wait_for_selector(f"#screen-{screen}:not([hidden])")
        page.reload()
        page.wait_for_selector(f"#screen-{screen}:not([hidden])")
        if act:
            act()
