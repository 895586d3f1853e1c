"""The participant's page in Debian's Chromium, driven by Playwright, against a real server."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import httpx
import pytest

from server.config import Settings
from tests.conftest import ADMIN_TOKEN, CHROMIUM_FLAGS, LiveServer
from tests.factories import bearer

ARTIFACTS = Path("test-artifacts")
pytestmark = [pytest.mark.browser, pytest.mark.slow]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    url = f"sqlite:///{tmp_path_factory.mktemp('page') / 'page.db'}"
    with LiveServer(Settings(database_url=url, admin_token=ADMIN_TOKEN)) as server:
        yield server


@pytest.fixture(scope="module")
def browser(chromium):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=CHROMIUM_FLAGS)
        yield b
        b.close()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1100, "height": 900})
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    yield page
    context.close()
    assert errors == [], errors


def responses_csv(site) -> list[dict]:
    text = httpx.get(f"{site.url}/api/admin/export/responses.csv", headers=bearer(ADMIN_TOKEN)).text
    return list(csv.DictReader(io.StringIO(text)))


def wait_for_turn(page) -> str:
    """Wait until the page asks for an answer, or shows the prior or the debrief; say which."""
    page.wait_for_function("document.body.dataset.awaiting === 'answer' || ['prior', 'done'].includes(document.body.dataset.screen)")
    return "answer" if page.evaluate("document.body.dataset.awaiting") == "answer" else page.evaluate("document.body.dataset.screen")


def set_by_keyboard(page, value: int) -> None:
    page.focus("#slider")
    page.keyboard.press("Home")
    tens, ones = divmod(value + 50, 10)
    for _ in range(tens):
        page.keyboard.press("PageUp")
    for _ in range(ones):
        page.keyboard.press("ArrowRight")


def shot(page, name: str) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=True)


def test_a_participant_completes_the_study_through_the_page(site, page):
    page.goto(f"{site.url}/study/")
    shot(page, "consent")
    page.click("#consent")
    page.wait_for_selector("#screen-instructions:not([hidden])")
    shot(page, "instructions")
    page.click("#screen-instructions [data-next]")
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
            page.wait_for_function("document.body.dataset.screen === 'trial'")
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
    rows = responses_csv(site)
    assert [float(r["value"]) for r in rows] == expected
    assert rows[1]["touched"] == "0" and rows[3]["touched"] == "1"
    assert all(float(r["latency_ms"]) > 0 for r in rows)
    participant = httpx.get(f"{site.url}/api/admin/export/participants.csv", headers=bearer(ADMIN_TOKEN)).text
    assert code in participant and "completed" in participant
    page.reload()  # the debrief stays put
    page.wait_for_selector("#screen-done:not([hidden])")
    assert page.inner_text("#completion-code") == code


def test_mturk_preview_registers_nobody(site, page):
    before = httpx.get(f"{site.url}/api/admin/summary", headers=bearer(ADMIN_TOKEN)).json()
    page.goto(f"{site.url}/?assignmentId=ASSIGNMENT_ID_NOT_AVAILABLE&hitId=H1")
    page.wait_for_selector("#preview-banner:not([hidden])")
    assert page.is_disabled("#consent")
    after = httpx.get(f"{site.url}/api/admin/summary", headers=bearer(ADMIN_TOKEN)).json()
    assert after == before


def test_mturk_worker_gets_the_submit_form_and_cannot_return(site, browser):
    query = "workerId=WK9&assignmentId=AS9&hitId=H9&turkSubmitTo=https%3A%2F%2Fworkersandbox.mturk.com"
    context = browser.new_context(viewport={"width": 390, "height": 844})  # a phone
    page = context.new_page()
    page.goto(f"{site.url}/study/?{query}")
    page.click("#consent")
    page.click("#screen-instructions [data-next]")
    page.click("#screen-examples [data-next]")
    page.click("#screen-tutorial-intro [data-next]")
    while (turn := wait_for_turn(page)) != "done":
        if turn == "prior":
            page.click("#screen-prior [data-next]")
            page.wait_for_function("document.body.dataset.screen === 'trial'")
            continue
        page.keyboard.press("ArrowUp")
        if page.inner_text("#trial-title").startswith("Walk 2"):
            shot(page, "trial-phone")
        page.keyboard.press("Enter")
    form = page.locator("#mturk-form")
    assert form.is_visible()
    assert form.get_attribute("action") == "https://workersandbox.mturk.com/mturk/externalSubmit"
    assert page.input_value("#mturk-form input[name=assignmentId]") == "AS9"
    assert page.input_value("#mturk-form input[name=completion_code]") == page.inner_text("#completion-code")
    shot(page, "done-phone")
    context.close()
    # the same worker in a fresh browser is told they already took part
    other = browser.new_context()
    page = other.new_page()
    page.goto(f"{site.url}/study/?{query}")
    page.click("#consent")
    page.wait_for_selector("#screen-blocked:not([hidden])")
    assert "already taken part" in page.inner_text("#blocked-title")
    other.close()
