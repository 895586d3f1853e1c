"""The robot study's page in Chromium against the real server, with a short protocol: a person takes the whole
path (consent, instructions, practice, training with every key, a drag, a pause and a reload, the test, the
questionnaire, the debrief), every screen is photographed and measured at desktop and tablet sizes, and the
exports and the report show that participant."""

from __future__ import annotations

import csv
import io
import json

import httpx
import pytest

from server.cli import main
from tests.conftest import ADMIN_TOKEN
from tests.factories import bearer
from tests.server.robot_study.conftest import short_robot_server
from tests.static.live_helpers import SIZES, Socket, to_screen
from tests.static.pages import exported, shot, wait_until

pytestmark = [pytest.mark.browser, pytest.mark.slow]


@pytest.fixture(scope="module")
def robot_site(tmp_path_factory):
    folder = tmp_path_factory.mktemp("robot-page")
    with short_robot_server(folder, f"sqlite:///{folder / 'page.db'}", budget_seconds=8, practice_seconds=2) as server:
        yield server


def fits(page, name: str) -> None:
    """At each size: no scrolling on the live screens, the screen's controls inside the window, a photograph."""
    for size, (width, height) in SIZES.items():
        page.set_viewport_size({"width": width, "height": height})
        page.wait_for_timeout(150)  # the arena is resized by a ResizeObserver
        shot(page, f"robot-{name}-{size}", full_page=name not in ("practice", "training", "test"))
        if name in ("practice", "training", "test"):
            assert page.evaluate("document.scrollingElement.scrollHeight <= innerHeight + 1"), (name, size)
            canvas = "#test-arena" if name == "test" else "#arena"
            wanted = [canvas] + ([] if name == "test" else ["[data-feedback='1']", "[data-feedback='-1']", "#pause"])
            for selector in wanted:
                box = page.locator(selector).bounding_box()
                assert box["x"] >= 0 and box["y"] >= 0 and box["x"] + box["width"] <= width + 1 \
                    and box["y"] + box["height"] <= height + 1, (name, size, selector, box)
            arena = page.locator(canvas).bounding_box()
            assert arena["width"] >= 0.45 * min(width, height), (name, size, arena)
    page.set_viewport_size({"width": 1280, "height": 800})
    page.wait_for_timeout(150)


def csv_rows(site, name: str) -> list[dict]:
    text = httpx.get(f"{site.url}/api/admin/export/{name}.csv", headers=bearer(ADMIN_TOKEN)).text
    return list(csv.DictReader(io.StringIO(text)))


def step(page) -> int:
    return int(page.evaluate("document.body.dataset.step || -1"))


def test_a_person_takes_the_whole_path_and_the_exports_and_report_show_them(robot_site, new_page, capsys):
    page = new_page(viewport={"width": 1280, "height": 800})
    socket = Socket(page)
    page.goto(f"{robot_site.url}/robot-study/")
    page.wait_for_selector("#screen-consent:not([hidden])")
    fits(page, "consent")
    page.click("#consent")
    page.wait_for_selector("#screen-instructions:not([hidden])")
    words = page.text_content("#screen-instructions")
    for said in ("+1", "+4", "-1", "differential feedback", "diminishing returns", "8 seconds", "2 seconds"):
        assert said in words
    fits(page, "instructions")
    page.click("#instructions-next")

    # the practice: a robot that cannot learn, a press acknowledged, then its time runs out
    page.wait_for_selector("#screen-live:not([hidden])")
    wait_until(page, "Number(document.body.dataset.step) > 3")
    practice = page.evaluate("document.body.dataset.session")
    page.keyboard.press("1")
    wait_until(page, "document.querySelector('[data-count=\"1\"]').textContent === '1'")
    fits(page, "practice")
    page.wait_for_selector("#live-next:not([hidden])", timeout=60_000)
    assert page.text_content("#time-left") == "0:00" and page.text_content("#overlay") == "Time is up"
    page.click("#live-next")

    # the training: each key acknowledged, a drag moves the ball, space pauses the clock, a reload continues
    wait_until(page, f"document.body.dataset.session && document.body.dataset.session !== '{practice}'")
    training = page.evaluate("document.body.dataset.session")
    wait_until(page, "Number(document.body.dataset.step) > 10")
    assert page.text_content("[data-count='1']") == "0"  # the practice's presses are not the training's
    for key in ("1", "4", "ArrowDown"):
        page.keyboard.press(key)
    socket.wait(lambda: len([m for m in socket.of("ack")]) >= 4, "three acks in training")
    acked = [m["value"] for m in socket.of("ack")][-3:]
    assert sorted(acked) == [-1, 1, 4]
    ball = socket.frame()["ball"]
    start_px = to_screen(page, ball["x"], ball["y"])
    end_px = to_screen(page, 0.0 if abs(ball["x"]) > 0.5 else 1.2, 0.0 if abs(ball["y"]) > 0.5 else -1.2)
    page.mouse.move(*start_px)
    page.mouse.down()
    page.mouse.move(*end_px, steps=8)
    page.mouse.up()
    page.keyboard.press(" ")
    wait_until(page, "document.body.dataset.paused === 'true'")
    held = step(page)
    page.wait_for_timeout(600)
    assert step(page) == held and "paused" in page.text_content("#run-state")
    fits(page, "training")
    page.keyboard.press(" ")
    wait_until(page, f"Number(document.body.dataset.step) > {held}")
    page.reload()
    page.wait_for_selector("#screen-live:not([hidden])")
    wait_until(page, f"document.body.dataset.session === '{training}' && Number(document.body.dataset.step) > {held}")
    assert page.text_content("[data-count='4']") == "1"  # the counts come back with the session

    # the test, replayed while it is computed, then the questions and the debrief
    page.wait_for_selector("#screen-test:not([hidden])", timeout=120_000)
    wait_until(page, "document.body.dataset.testEpisode !== undefined", timeout=180_000)
    page.wait_for_timeout(500)
    fits(page, "test")
    page.wait_for_selector("#test-next:not([hidden])", timeout=180_000)
    score = page.text_content("#test-score")
    assert score.startswith("Your robot did it in ") and score.endswith(" of 2 tests.")
    page.click("#test-next")
    page.wait_for_selector("#screen-questionnaire:not([hidden])")
    page.check("input[name=learned][value='5']")
    page.check("input[name=difficulty][value='2']")
    page.fill("textarea[name=strategy]", "+1 when it turned to the ball")
    fits(page, "questionnaire")
    page.click("#questionnaire button[type=submit]")
    page.wait_for_selector("#screen-done:not([hidden])")
    code = page.text_content("#completion-code")
    debrief = page.text_content("#debrief")
    assert len(code) == 10 and ("learned with COACH" in debrief or "learned with TAMER" in debrief)
    fits(page, "done")

    # what the researcher gets
    me = page.evaluate("JSON.parse(localStorage.getItem('coachlab:robot:direct:direct')).participant_id")
    [row] = [r for r in exported(robot_site, "robot_participants", me)]
    algorithm = "coach" if "learned with COACH" in debrief else "tamer"  # the debrief names both
    assert (row["algorithm"], row["status"], row["cohort"], row["completion_code"]) == (algorithm, "completed", "live", code)
    assert (row["feedback_plus1"], row["feedback_plus4"], row["feedback_minus1"]) == ("1", "1", "1")
    assert f"{row['test_successes']} of 2" in score
    events = [e for e in csv_rows(robot_site, "live_events") if e["session_id"] == training]
    kinds = [e["kind"] for e in events]
    assert kinds[0] == "remove_cylinder" and "place_ball" in kinds and "pause" in kinds and "resume" in kinds
    assert sorted(e["value"] for e in events if e["kind"] == "feedback") == ["-1", "1", "4"]
    answers = {a["item"]: a["answer"] for a in exported(robot_site, "robot_questionnaire", me)}
    # a text starting with "+" would be a formula in a spreadsheet: the export neutralises it with a quote
    assert answers == {"learned": "5", "difficulty": "2", "strategy": "'+1 when it turned to the ball"}
    assert main(["report", "--study", "robot", "--database-url", robot_site.settings.database_url,
                 "--format", "json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown["study"] == "robot" and shown["participants"]["n"] == 1
    assert shown["algorithms"][algorithm]["n"] == 1 and shown["algorithms"][algorithm]["mean"] == float(row["score"])
    assert shown["mann_whitney"]["pvalue"] is None  # one participant: not computable, and said so
