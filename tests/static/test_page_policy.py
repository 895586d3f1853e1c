"""The participant pages under their Content-Security-Policy in Chromium: each works as a person uses it,
and the console shows no error at all (a refused script, style, image, fetch or WebSocket would be one);
MTurk can frame the dog study and another site cannot; `/docs` runs Swagger UI from this server alone.

Every page test also fails on any CSP violation (`new_page` in conftest.py), so the longer
walks through the pages (a whole dog study with its MTurk submission, the robot study to its
debrief, live training) check the policy too; these tests touch each thing the policy admits.
"""

from __future__ import annotations

import pytest

from tests.conftest import CHROMIUM_FLAGS
from tests.server.robot_study.conftest import short_robot_server
from tests.static.conftest import REPORT_VIOLATIONS
from tests.static.live_helpers import Socket, press_and_see_ack
from tests.static.live_helpers import start as start_live
from tests.static.pages import pass_check, set_by_keyboard, wait_for_turn, wait_until

pytestmark = [pytest.mark.browser, pytest.mark.slow]
SANDBOX = "https://workersandbox.mturk.com"


def console_errors(page) -> list[str]:
    errors: list[str] = []
    page.on("console", lambda m: errors.extend([m.text] if m.type == "error" else []))
    return errors


def camera_shows_a_frame(page) -> None:
    """The robot's camera image, a PNG data: URL from the server, has loaded (img-src data:)."""
    wait_until(page, "document.querySelector('#camera').naturalWidth === 80", timeout=15_000)


def test_the_dog_study_page_works_under_its_policy(site, animated_page):
    page = animated_page
    errors = console_errors(page)
    response = page.goto(f"{site.url}/study/")
    assert "frame-ancestors" in response.headers["content-security-policy"]
    page.click("#consent")
    page.click("#instructions-next")
    pass_check(page)
    page.wait_for_timeout(1500)  # the three example dogs walk (styles set from the script)
    page.click("#screen-examples [data-next]")
    page.click("#screen-tutorial-intro [data-next]")
    for value in (20, -30, 0):
        assert wait_for_turn(page) == "answer"
        set_by_keyboard(page, value)
        page.keyboard.press("Enter")
    wait_for_turn(page)
    assert page.evaluate("document.querySelector('.grid-slot svg, .grid-slot [role=img]') !== null")
    assert errors == []


@pytest.fixture(scope="module")
def robot_site(tmp_path_factory):
    folder = tmp_path_factory.mktemp("robot-policy")
    with short_robot_server(folder, f"sqlite:///{folder / 'page.db'}", budget_seconds=8, practice_seconds=4) as server:
        yield server


def test_the_robot_study_page_works_under_its_policy(robot_site, new_page):
    page = new_page(viewport={"width": 1280, "height": 800})
    errors = console_errors(page)
    socket = Socket(page)
    page.goto(f"{robot_site.url}/robot-study/")
    page.click("#consent")
    page.click("#instructions-next")
    page.wait_for_selector("#screen-live:not([hidden])")
    socket.wait(lambda: socket.of("frame"), "frames over the WebSocket")
    camera_shows_a_frame(page)
    page.keyboard.press("1")
    socket.wait(lambda: socket.of("ack"), "the press acknowledged")
    wait_until(page, "document.querySelector('[data-count=\"1\"]').textContent === '1'")
    assert errors == []


def test_the_live_page_works_under_its_policy(site, new_page):
    page = new_page(viewport={"width": 1280, "height": 800})
    errors = console_errors(page)
    socket = Socket(page)
    start_live(page, socket, site)
    camera_shows_a_frame(page)
    press_and_see_ack(page, socket, "1", 1)
    assert errors == []


@pytest.fixture(scope="module")
def internet_browser(browser, chromium):
    """Chromium that lets a page of a public origin (MTurk's, fulfilled by Playwright) frame the study on
    127.0.0.1: Local Network Access checks, which keep websites from reaching a machine's own servers,
    would otherwise stand in for the internet that lies between MTurk and a real study server."""
    b = browser.browser_type.launch(executable_path=chromium, args=[*CHROMIUM_FLAGS, "--disable-features=LocalNetworkAccessChecks"])
    yield b
    b.close()


def framed(browser, site, parent: str):
    """A page of origin `parent` holding the dog study in an iframe, as an external HIT does; its console errors."""
    context = browser.new_context()
    context.add_init_script(REPORT_VIOLATIONS)
    page = context.new_page()
    errors = console_errors(page)
    page.route(f"{parent}/**", lambda route: route.fulfill(status=200, content_type="text/html", body=(
        f'<iframe src="{site.url}/study/?workerId=WF1&assignmentId=AF1&hitId=HF1&turkSubmitTo={SANDBOX}"'
        ' width="1000" height="800"></iframe>')))
    page.goto(f"{parent}/mturk/preview")
    return page, errors


def test_mturk_may_frame_the_study_and_another_site_may_not(site, internet_browser):
    page, errors = framed(internet_browser, site, SANDBOX)
    (study,) = [f for f in page.frames if f.url.startswith(site.url)]
    study.wait_for_selector("#screen-consent:not([hidden])")
    study.click("#consent")
    study.wait_for_selector("#screen-instructions:not([hidden])")
    assert errors == []
    page.context.close()

    page, errors = framed(internet_browser, site, "https://example.org")
    page.wait_for_timeout(1000)
    assert [f for f in page.frames if f.url.startswith(site.url)] == []  # the frame shows Chromium's error page
    assert any("frame-ancestors" in e for e in errors), errors
    page.context.close()


def test_docs_run_swagger_ui_from_this_server_alone(site, new_page):
    page = new_page()
    errors = console_errors(page)
    requested: list[str] = []
    page.on("request", lambda r: requested.append(r.url))
    page.goto(f"{site.url}/docs")
    page.click("#operations-study-get_study_api_study_get .opblock-summary")
    page.click("button.try-out__btn")
    page.click("button.execute")
    page.wait_for_selector(".live-responses-table tbody .response-col_status")
    assert page.inner_text(".live-responses-table tbody .response-col_status") == "200"
    page.click("button.authorize")
    page.wait_for_selector(".modal-ux input")
    assert requested and all(url.startswith(site.url) for url in requested), requested
    assert errors == []
