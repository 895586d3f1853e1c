"""What a participant does on the page, step by step, for the page tests."""

from __future__ import annotations

import csv
import io
import time
from pathlib import Path

import httpx

from tests.conftest import ADMIN_TOKEN
from tests.factories import bearer

ARTIFACTS = Path("test-artifacts")
RIGHT = {"avoid": "The green squares", "goal": "To the yellow square, as fast as possible"}
"""The default comprehension check's right answers."""


def exported(site, name: str, participant_id: str | None = None) -> list[dict]:
    text = httpx.get(f"{site.url}/api/admin/export/{name}.csv", headers=bearer(ADMIN_TOKEN)).text
    return [r for r in csv.DictReader(io.StringIO(text)) if participant_id in (None, r["participant_id"])]


def wait_until(page, expression: str, arg=None, timeout: float = 30_000):
    """Wait until `expression` (or a function of `arg`) is truthy in the page or frame, and return it.

    What `page.wait_for_function` does, but that one runs the expression through the page's eval(),
    which the pages' Content-Security-Policy refuses (no 'unsafe-eval'); `evaluate` goes through the
    DevTools protocol, which the policy does not govern. Playwright delivers page events while it waits."""
    deadline = time.monotonic() + timeout / 1000
    while not (value := page.evaluate(expression, arg)):
        if time.monotonic() > deadline:
            raise TimeoutError(f"timed out after {timeout:.0f} ms waiting for {expression}")
        page.wait_for_timeout(20)
    return value


def served_trials(page) -> list[dict]:
    """Every trial the server serves the page from now on, in order: GET .../trial's answer and each
    answer's reply (its `next`)."""
    trials: list[dict] = []

    def seen(response) -> None:
        if response.ok and response.url.endswith("/trial"):
            trials.append(response.json())
        elif response.ok and response.url.endswith("/responses"):
            trials.append(response.json()["next"])

    page.on("response", seen)
    return trials


def saved_participant(page, key: str = "coachlab:direct:direct") -> str:
    return page.evaluate(f"JSON.parse(localStorage.getItem('{key}')).participant_id")


def pass_check(page, answers: dict = RIGHT) -> None:
    page.wait_for_selector("#screen-comprehension:not([hidden])")
    for name, value in answers.items():
        page.check(f"#check input[name={name}][value='{value}']")
    page.click("#check button[type=submit]")


def start(page) -> None:
    """From consent to the first practice trial."""
    page.click("#consent")
    page.click("#instructions-next")
    pass_check(page)
    page.click("#screen-examples [data-next]")
    page.click("#screen-tutorial-intro [data-next]")


def fill_questionnaire(page) -> None:
    page.check("#questionnaire input[name=learning][value='6']")
    page.check("#questionnaire input[name=change][value='got better']")
    page.check("#questionnaire input[name=dog_owner][value='yes']")
    page.fill("#questionnaire textarea[name=strategy]", "I praised moves towards the star.")
    page.click("#questionnaire button[type=submit]")
    wait_until(page, "document.body.dataset.screen !== 'questionnaire'")


def answer_everything(page, move=lambda page: None, until: str = "done") -> None:
    """Answer every trial (after `move` sets the slider) and the default questionnaire, until the screen `until`."""
    while (turn := wait_for_turn(page)) != until:
        assert turn not in ("done", "blocked"), turn
        if turn == "prior":
            page.click("#screen-prior [data-next]")
            wait_until(page, "document.body.dataset.screen === 'trial'")
            continue
        if turn == "questionnaire":
            fill_questionnaire(page)
            continue
        move(page)
        page.keyboard.press("Enter")


def wait_for_turn(page) -> str:
    """Wait until the page asks for an answer, or shows the prior, the questionnaire or the debrief; say which."""
    wait_until(page, "document.body.dataset.awaiting === 'answer' || "
                           "['prior', 'questionnaire', 'done', 'blocked'].includes(document.body.dataset.screen)")
    return "answer" if page.evaluate("document.body.dataset.awaiting") == "answer" else page.evaluate("document.body.dataset.screen")


def set_by_keyboard(page, value: int) -> None:
    page.focus("#slider")
    page.keyboard.press("Home")
    tens, ones = divmod(value + 50, 10)
    for _ in range(tens):
        page.keyboard.press("PageUp")
    for _ in range(ones):
        page.keyboard.press("ArrowRight")


def shot(page, name: str, full_page: bool = True) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=full_page)
