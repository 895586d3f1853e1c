"""The live training page in Debian's Chromium, driven by Playwright, against a real server.

Each check reads what the server sent off the page's real socket and what the page drew
off the screen's pixels (tests/static/live_helpers.py).
"""

from __future__ import annotations

import csv
import io
import math

import httpx
import pytest

from server.core.config import Settings
from study.robot.turtlebot import ACTIONS, TurtleBotEnv
from tests.conftest import ADMIN_TOKEN, LiveServer
from tests.factories import bearer
from tests.static.conftest import Blip
from tests.static.live_helpers import (
    BLUE,
    ORANGE,
    PINK,
    SIZES,
    counts,
    free_spot,
    near,
    open_live,
    pause,
    pixel,
    press_and_see_ack,
    start,
    stored_events,
    to_arena,
    to_screen,
    within_reach,
)
from tests.static.pages import shot, wait_until

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def test_a_person_trains_the_robot_from_the_page(site, new_page):
    page, socket = open_live(new_page)
    start(page, socket, site, "/live/?seed=9")  # the ball in view from the start
    # the page's copy of the arena and the action order is the environment's
    scene = page.evaluate("import('/live/scene.js').then((m) => ({arena: m.ARENA, radius: m.RADIUS, actions: m.ACTIONS}))")
    assert scene == {"arena": TurtleBotEnv.ARENA, "actions": list(ACTIONS), "radius": {
        "robot": TurtleBotEnv.ROBOT_RADIUS, "ball": TurtleBotEnv.BALL_RADIUS, "cylinder": TurtleBotEnv.CYL_RADIUS}}
    session_id = page.get_attribute("body", "data-session")
    (listed,) = [s for s in httpx.get(f"{site.url}/api/admin/live-sessions", headers=bearer(ADMIN_TOKEN)).json()
                 if s["session_id"] == session_id]
    assert (listed["seed"], listed["algorithm"], listed["driven"]) == (9, "coach", True)

    # frames arrive and the robot moves; the page shows the server's step and camera
    first = socket.frame()
    socket.wait(lambda: socket.frame()["robot"] != first["robot"], "the robot to move")
    assert socket.frame()["step"] > first["step"]
    wait_until(page, "document.querySelector('#camera').naturalWidth === 80")
    names = page.eval_on_selector_all("#probs li", "lis => lis.map((li) => li.dataset.action)")
    assert names == list(ACTIONS)

    # each feedback key, acknowledged by the server and counted on the page; pressed once the
    # session is past its first d decisions, so that every press has a decision to credit
    socket.wait(lambda: socket.frame()["step"] >= 10, "ten decisions")
    pressed = [(key, value, press_and_see_ack(page, socket, key, value)["step"])
               for key, value in (("1", 1), ("ArrowUp", 1), ("4", 4), ("-", -1), ("ArrowDown", -1))]
    assert counts(page) == {"1": 2, "4": 1, "-1": 2}

    # t tests what the robot learned (learning off, so feedback is refused and not counted), t trains again
    page.keyboard.press("t")
    socket.wait(lambda: socket.frame()["mode"] == "test", "test mode")
    page.keyboard.press("1")
    socket.wait(lambda: socket.of("error"), "the refusal")
    assert socket.of("error")[-1]["detail"] == "learning is off in test mode"
    assert "learning is off" in page.inner_text("#ack") and page.inner_text("#mode-state") == "Testing (learning off)"
    page.keyboard.press("t")
    socket.wait(lambda: socket.frame()["mode"] == "train", "train mode")
    assert counts(page) == {"1": 2, "4": 1, "-1": 2}
    # r carries the robot: the frames show it where the server says it put it
    page.keyboard.press("r")
    socket.wait(lambda: [e for e in stored_events(site, session_id) if e["kind"] == "reset_robot"], "the reset to be stored")
    (reset,) = [e for e in stored_events(site, session_id) if e["kind"] == "reset_robot"]
    socket.wait(lambda: socket.frame()["step"] > reset["step"], "a frame after the reset")
    assert within_reach(next(f for f in socket.of("frame") if f["step"] > reset["step"]), reset)

    # drag the ball to a free spot: it is placed where it was dropped
    frame = socket.frame()
    ball = frame["ball"]
    target = free_spot(frame, ball)
    start_px, end_px = to_screen(page, ball["x"], ball["y"]), to_screen(page, *target)
    page.mouse.move(*start_px)
    page.mouse.down()
    page.mouse.move(*end_px, steps=12)
    page.mouse.up()
    dropped = to_arena(page, *end_px)
    socket.wait(lambda: socket.frame()["ball"] and math.dist((socket.frame()["ball"]["x"], socket.frame()["ball"]["y"]), dropped) < 0.02,
                "the ball where it was dropped")

    # pause (with a button focused: space pauses and does not press it): the step stops
    # advancing, and the robot and the ball are drawn where the server says they are
    page.focus("#mode")
    paused_at = pause(page, socket, lambda: page.keyboard.press(" "))
    assert socket.frame()["mode"] == "train"
    seen = len(socket.of("frame"))
    page.wait_for_timeout(1000)
    assert len(socket.of("frame")) > seen  # frames still come, slower
    assert {f["step"] for f in socket.of("frame")[seen:]} == {paused_at}
    assert page.inner_text("#step") == f"step {paused_at}" and page.inner_text("#run-state") == "paused"
    frame = socket.frame()
    robot = frame["robot"]
    behind = (robot["x"] - 0.1 * math.cos(robot["heading"]), robot["y"] - 0.1 * math.sin(robot["heading"]))
    assert near(pixel(page, *to_screen(page, *behind)), BLUE)
    assert near(pixel(page, *to_screen(page, frame["ball"]["x"], frame["ball"]["y"])), PINK)
    assert near(pixel(page, *end_px), PINK)
    if frame["cylinder"]:
        assert near(pixel(page, *to_screen(page, frame["cylinder"]["x"], frame["cylinder"]["y"])), ORANGE)
    shot(page, "live-desktop-paused", full_page=False)
    page.keyboard.press(" ")
    socket.wait(lambda: socket.frame()["step"] > paused_at, "the robot to continue")
    page.wait_for_selector("body[data-paused=false]")

    # a reload finds the same session, continuing where it was
    before_reload = socket.frame()["step"]
    page.reload()
    page.wait_for_selector("body[data-connection=connected]")
    assert page.get_attribute("body", "data-session") == session_id
    socket.wait(lambda: socket.frame()["step"] > before_reload, "the session to continue after the reload")
    wait_until(page, "document.querySelector(\"[data-count='1']\").textContent === '2'")
    assert counts(page) == {"1": 2, "4": 1, "-1": 2}
    shot(page, "live-desktop", full_page=False)

    # what the database holds is what was pressed, at the steps the acks named
    events = stored_events(site, session_id)
    feedback = [e for e in events if e["kind"] == "feedback"]
    assert [(e["value"], e["step"]) for e in feedback] == [(v, s) for _, v, s in pressed]
    assert all(e["credited_step"] is not None and len(e["probs"]) == len(ACTIONS) for e in feedback)  # with its credit
    placed = [e for e in events if e["kind"] == "place_ball"]  # as the ball was dragged, and where it was dropped
    assert len(placed) >= 1 and math.dist((placed[-1]["x"], placed[-1]["y"]), dropped) < 0.02
    assert [e["kind"] for e in events if e["kind"] in ("pause", "resume", "mode", "reset_robot")] == [
        "mode", "mode", "reset_robot", "pause", "resume"]


def test_on_a_tablet_the_buttons_work_by_tap_and_a_finger_drags(site, new_page):
    page, socket = open_live(new_page, "tablet", has_touch=True, is_mobile=True)
    start(page, socket, site, "/live/?seed=10&algorithm=tamer")
    assert page.inner_text("#algorithm") == "· TAMER"
    for value in (1, 4, -1):
        before = len(socket.of("ack"))
        page.tap(f"[data-feedback='{value}']")
        socket.wait(lambda: len(socket.of("ack")) > before, f"the ack of the {value} button")
        assert socket.of("ack")[-1]["value"] == value
    wait_until(page, "document.querySelector(\"[data-count='-1']\").textContent === '1'")
    assert counts(page) == {"1": 1, "4": 1, "-1": 1}
    paused_at = pause(page, socket, lambda: page.tap("#pause"))
    assert page.inner_text("#pause") == "Continue"
    page.tap("#ball")  # take the ball away and put it back
    socket.wait(lambda: socket.frame()["ball"] is None, "the ball to go")
    page.wait_for_selector("#ball:has-text('Add ball')")
    page.tap("#ball")
    socket.wait(lambda: socket.frame()["ball"] is not None, "the ball to come back")
    # a finger drags the cylinder (real touch input through the DevTools protocol)
    frame = socket.frame()
    cylinder = frame["cylinder"]
    target = free_spot(frame, cylinder)
    (x0, y0), (x1, y1) = to_screen(page, cylinder["x"], cylinder["y"]), to_screen(page, *target)
    touch = page.context.new_cdp_session(page)
    touch.send("Input.dispatchTouchEvent", {"type": "touchStart", "touchPoints": [{"x": x0, "y": y0}]})
    for i in range(1, 11):
        touch.send("Input.dispatchTouchEvent", {"type": "touchMove", "touchPoints": [{"x": x0 + (x1 - x0) * i / 10, "y": y0 + (y1 - y0) * i / 10}]})
    page.wait_for_timeout(100)  # the finger rests before it lifts: a lift straight off a fast move is a fling
    touch.send("Input.dispatchTouchEvent", {"type": "touchEnd", "touchPoints": []})
    dropped = to_arena(page, x1, y1)
    socket.wait(lambda: socket.frame()["cylinder"] and math.dist((socket.frame()["cylinder"]["x"], socket.frame()["cylinder"]["y"]), dropped) < 0.02,
                "the cylinder where the finger lifted")
    assert socket.frame()["step"] == paused_at  # objects move while paused; the robot does not
    page.wait_for_timeout(300)
    assert near(pixel(page, x1, y1), ORANGE)
    shot(page, "live-tablet", full_page=False)
    page.tap("#pause")
    socket.wait(lambda: socket.frame()["step"] > paused_at, "the robot to continue")


@pytest.mark.parametrize("size", SIZES)
def test_the_page_fits_the_screen_without_scrolling(site, new_page, size):
    page, socket = open_live(new_page, size, has_touch=size != "desktop")
    start(page, socket, site)
    width, height = SIZES[size]
    assert page.evaluate("[document.documentElement.scrollWidth, document.documentElement.scrollHeight]") == [width, height]
    boxes = {sel: page.locator(sel).bounding_box() for sel in ("#arena", "#camera", "#probs", "#ack", "#help")}
    boxes.update({f"button {i}": b.bounding_box() for i, b in enumerate(page.locator("button:visible").all())})
    for name, box in boxes.items():
        assert box["x"] >= 0 and box["y"] >= 0 and box["x"] + box["width"] <= width and box["y"] + box["height"] <= height, name
    arena = boxes["#arena"]
    assert abs(arena["width"] - arena["height"]) < 1 and arena["width"] >= 0.5 * min(width, height)
    for name, box in boxes.items():  # nothing lies on the arena
        if name != "#arena":
            assert (box["x"] >= arena["x"] + arena["width"] or box["y"] >= arena["y"] + arena["height"]
                    or box["x"] + box["width"] <= arena["x"] or box["y"] + box["height"] <= arena["y"]), name
    assert all(b["height"] >= 44 for n, b in boxes.items() if n.startswith("button") and size != "desktop")
    # what a screen reader announces: named images, meters, buttons
    assert page.get_by_role("img", name="The arena from above").count() == 1
    assert page.get_by_role("img", name="What the robot's camera sees").count() == 1
    assert page.get_by_role("meter", name="Probability of").count() == len(ACTIONS)
    for name in ("+1: good, 0 given", "+4: very good, 0 given", "−1: bad, 0 given", "Pause", "Test", "Reset robot"):
        assert page.get_by_role("button", name=name, exact=True).count() == 1, name
    shot(page, f"live-fit-{size}", full_page=False)


def test_after_a_network_blip_the_page_reconnects_by_itself(site, new_page):
    with Blip(site.port) as blip:
        page, socket = open_live(new_page)
        start(page, socket, blip)
        press_and_see_ack(page, socket, "1", 1)
        blip.cut()
        page.wait_for_selector("body[data-connection=reconnecting]")
        page.wait_for_selector("body[data-connection=connected]")
        assert page.get_attribute("body", "data-reconnects") == "1"
        assert page.inner_text("#reconnected").startswith("reconnected by itself")
        step = socket.frame()["step"]
        socket.wait(lambda: socket.frame()["step"] > step, "the robot to carry on")
        press_and_see_ack(page, socket, "4", 4)
        assert counts(page) == {"1": 1, "4": 1, "-1": 0}
        # a press refused while paused is answered (the error names it), so it is not left unconfirmed below
        pause(page, socket, lambda: page.keyboard.press(" "))
        page.keyboard.press("1")
        socket.wait(lambda: socket.of("error") and socket.of("error")[-1]["of"] == "feedback", "the refusal")
        page.wait_for_selector("#ack:has-text('Paused: feedback counts only while the robot runs.')")
        page.keyboard.press(" ")
        page.wait_for_selector("body[data-paused=false]")
        # a press whose ack is lost: the page says so, does not resend it, and the server's counts settle it
        blip.deaf = True
        page.keyboard.press("-")
        session_id = page.get_attribute("body", "data-session")
        socket.wait(lambda: [e["value"] for e in stored_events(site, session_id) if e["kind"] == "feedback"] == [1, 4, -1],
                    "the press to be stored")
        blip.cut()
        blip.deaf = False
        page.wait_for_selector("#ack:has-text('1 press not confirmed')")
        page.wait_for_selector("#ack:has-text('Of the 1 unconfirmed press, 1 reached the server and counts.')")
        assert counts(page) == {"1": 1, "4": 1, "-1": 1} and page.get_attribute("body", "data-reconnects") == "2"


def test_the_page_carries_on_through_a_server_restart(tmp_path, new_page):
    """The server stops (its sockets close) and a new one starts on the same database and address."""
    settings = Settings(database_url=f"sqlite:///{tmp_path / 'restart.db'}", admin_token=ADMIN_TOKEN)
    first = LiveServer(settings)
    with first, Blip(first.port) as blip:
        page, socket = open_live(new_page)
        start(page, socket, blip)
        acked = press_and_see_ack(page, socket, "4", 4)["step"]
        first.__exit__(None, None, None)
        page.wait_for_selector("body[data-connection=reconnecting]")
        stopped = len(socket.of("frame"))
        with LiveServer(settings) as second:
            blip.target = second.port
            page.wait_for_selector("body[data-connection=connected]", timeout=30000)
            socket.wait(lambda: len(socket.of("frame")) > stopped + 30, "frames from the new server")
            after = socket.of("frame")[stopped:]
            assert after[0]["step"] >= acked and after[-1]["step"] > after[0]["step"]  # it continues, not from 0
            assert counts(page) == {"1": 0, "4": 1, "-1": 0}
            press_and_see_ack(page, socket, "1", 1)
            assert [e["value"] for e in stored_events(second, page.get_attribute("body", "data-session"))
                    if e["kind"] == "feedback"] == [4, 1]


def test_a_second_tab_waits_while_the_first_drives(site, new_page):
    page, socket = open_live(new_page)
    start(page, socket, site)
    second = page.context.new_page()  # same browser profile, so the same stored session
    second.goto(f"{site.url}/live/")
    second.wait_for_selector("body[data-connection=elsewhere]")
    assert "another window" in second.inner_text("#connection-state")
    assert socket.frame()["step"] > 0 and page.get_attribute("body", "data-connection") == "connected"
    page.close()
    second.wait_for_selector("body[data-connection=connected]", timeout=20000)
    assert second.get_attribute("body", "data-session") == page_session(second)


def page_session(page) -> str:
    return page.evaluate("JSON.parse(localStorage.getItem('coachlab:live')).session_id")


def test_a_gamepad_gives_feedback_like_the_wii_remote(site, new_page):
    page, socket = open_live(new_page)
    # a standard-mapping gamepad the test presses (headless Chromium has no real one)
    page.add_init_script("""
      window.pad = {index: 0, id: 'test pad', connected: true, mapping: 'standard',
                    buttons: Array.from({length: 17}, () => ({pressed: false, value: 0})), axes: [0, 0, 0, 0]};
      navigator.getGamepads = () => [window.pad];
    """)
    start(page, socket, site)
    page.wait_for_selector("#gamepad-state:has-text('gamepad connected')")
    for button, value in ((0, 1), (3, 4), (1, -1), (12, 1), (7, -1)):
        before = len(socket.of("ack"))
        page.evaluate(f"window.pad.buttons[{button}].pressed = true")
        socket.wait(lambda: len(socket.of("ack")) > before, f"the ack of button {button}")
        page.evaluate(f"window.pad.buttons[{button}].pressed = false")
        page.wait_for_timeout(100)
        assert [a["value"] for a in socket.of("ack")[before:]] == [value]  # held = one press
    pause(page, socket, lambda: page.evaluate("window.pad.buttons[9].pressed = true"))


def test_where_the_server_asks_for_a_token_the_page_says_so_and_takes_one(tmp_path, new_page):
    settings = Settings(database_url=f"sqlite:///{tmp_path / 'token.db'}", admin_token=ADMIN_TOKEN, live_create="admin")
    with LiveServer(settings) as server:
        page, socket = open_live(new_page)
        page.goto(f"{server.url}/live/")
        page.wait_for_selector("#banner:not([hidden])")
        assert "?token=" in page.inner_text("#banner-text") and not socket.messages
        assert httpx.get(f"{server.url}/api/admin/live-sessions", headers=bearer(ADMIN_TOKEN)).json() == []
        start(page, socket, server, f"/live/?token={ADMIN_TOKEN}")
        assert page.is_hidden("#banner")


def test_the_page_defaults_to_the_live_reading_and_says_what_each_press_was_credited_to(site, new_page):
    """On by default: after a press's ack, "credited: <action>, <s> s before your press" from the ack's `credited`,
    for a moment; ?credit=off turns it off; ?reading=paper makes the paper's robot."""
    from server.live.messages import CREDITED

    page, socket = open_live(new_page)
    start(page, socket, site, "/live/?seed=9")
    session_id = page.get_attribute("body", "data-session")
    exported = httpx.get(f"{site.url}/api/admin/export/live_sessions.csv", headers=bearer(ADMIN_TOKEN)).text
    (row,) = [r for r in csv.DictReader(io.StringIO(exported)) if r["session_id"] == session_id]
    assert row["reading"] == "live"
    socket.wait(lambda: socket.frame()["step"] > 60, "a second of decisions")
    ack = press_and_see_ack(page, socket, "1", 1)
    credited = ack["credited"]
    assert credited["action"] in CREDITED and 0.2 <= credited["seconds"] <= 1.5
    page.wait_for_selector("#credited:not([hidden])")
    assert page.inner_text("#credited") == f"credited: {credited['action']}, {credited['seconds']:.1f} s before your press"
    shot(page, "live-credited")
    page.wait_for_selector("#credited[hidden]", state="attached", timeout=5000)  # gone after a moment

    page2, socket2 = open_live(new_page)
    start(page2, socket2, site, "/live/?seed=9&credit=off&reading=paper")
    socket2.wait(lambda: socket2.frame()["step"] > 30, "decisions")
    ack = press_and_see_ack(page2, socket2, "1", 1)
    assert ack["credited"]["seconds"] == 0.2  # the paper's decision d = 6 back
    page2.wait_for_timeout(300)
    assert page2.locator("#credited").is_hidden()
