"""Helpers for the live page's tests: the page's socket as the test sees it, and screen geometry.

What the page shows is checked against what the server sent, read off the real socket
(Playwright's view of the page's WebSocket), and against the screen's pixels, with metres
mapped to pixels from the canvas's box and TurtleBotEnv's arena, independently of the
page's own code.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time

import httpx
from PIL import Image

from study.robot.turtlebot import TurtleBotEnv
from tests.conftest import ADMIN_TOKEN
from tests.factories import bearer
from tests.static.pages import wait_until

PINK, BLUE, ORANGE = (255, 60, 170), (30, 60, 160), (255, 130, 0)  # as study/robot/topdown.py draws them
SIZES = {"desktop": (1280, 800), "tablet": (1024, 768), "tablet-portrait": (768, 1024)}


class Socket:
    """Every message the page gets from the server, as read off its real WebSocket."""

    def __init__(self, page):
        self.page = page
        self.messages: list[dict] = []
        page.on("websocket", self._watch)

    def _watch(self, ws) -> None:
        if "/ws/live/" in ws.url:
            ws.on("framereceived", lambda payload: self.messages.append(json.loads(payload)))

    def of(self, kind: str) -> list[dict]:
        return [m for m in self.messages if m["type"] == kind]

    def frame(self) -> dict:
        return self.of("frame")[-1]

    def wait(self, predicate, what: str, seconds: float = 15) -> None:
        deadline = time.monotonic() + seconds
        while not predicate():
            assert time.monotonic() < deadline, f"timed out waiting for {what}"
            self.page.wait_for_timeout(40)  # Playwright delivers socket events while it waits


def open_live(new_page, size="desktop", **options):
    width, height = SIZES[size]
    page = new_page(viewport={"width": width, "height": height}, **options)
    socket = Socket(page)
    return page, socket


def start(page, socket, site, path="/live/") -> None:
    page.goto(f"{site.url}{path}")
    page.wait_for_selector("body[data-connection=connected]")
    socket.wait(lambda: socket.of("frame") and socket.frame()["step"] > 0, "frames")


def to_screen(page, x: float, y: float) -> tuple[float, float]:
    """Where the arena point (x, y) metres is on the screen: the canvas box and the env's arena."""
    box = page.locator("#arena").bounding_box()
    half = TurtleBotEnv.ARENA / 2
    return box["x"] + (x + half) / TurtleBotEnv.ARENA * box["width"], box["y"] + (half - y) / TurtleBotEnv.ARENA * box["height"]


def to_arena(page, px: float, py: float) -> tuple[float, float]:
    box = page.locator("#arena").bounding_box()
    half = TurtleBotEnv.ARENA / 2
    return (px - box["x"]) / box["width"] * TurtleBotEnv.ARENA - half, half - (py - box["y"]) / box["height"] * TurtleBotEnv.ARENA


def pixel(page, px: float, py: float) -> tuple[int, int, int]:
    png = page.screenshot(clip={"x": px - 1, "y": py - 1, "width": 3, "height": 3})
    return Image.open(io.BytesIO(png)).convert("RGB").getpixel((1, 1))


def near(colour, expected, tolerance=40) -> bool:
    return all(abs(a - b) <= tolerance for a, b in zip(colour, expected))


def free_spot(frame: dict, away_from: dict) -> tuple[float, float]:
    """A point in the arena well clear of the robot, the cylinder and the ball's present place."""
    others = [frame["robot"], frame["cylinder"], away_from]
    spots = [(sx * 1.2, sy * 1.2) for sx in (-1, 0, 1) for sy in (-1, 0, 1)]
    return max(spots, key=lambda s: min(math.hypot(s[0] - o["x"], s[1] - o["y"]) for o in others if o))


def stored_events(site, session_id: str) -> list[dict]:
    """The session's stored events, from the admin API's live_events.csv, numbers as numbers."""
    text = httpx.get(f"{site.url}/api/admin/export/live_events.csv", headers=bearer(ADMIN_TOKEN)).text
    rows = [r for r in csv.DictReader(io.StringIO(text)) if r["session_id"] == session_id]
    number = lambda v: float(v) if v not in ("", None) else None  # noqa: E731
    return [{**r, "step": int(r["step"]), "value": int(r["value"]) if r["value"] else None,
             "x": number(r["x"]), "y": number(r["y"]), "credited_step": int(r["credited_step"]) if r["credited_step"] else None,
             "probs": json.loads(r["probs"]) if r["probs"] else None} for r in rows]


def within_reach(frame: dict, pose: dict) -> bool:
    """Whether the frame's robot is where it can have driven from `pose` (x, y, heading, step) by
    then: 0.2 m/s and 0.5 rad/s, 0.033 s a step (frames may be dropped for a slow page)."""
    robot, steps = frame["robot"], frame["step"] - pose["step"]
    turn = abs((robot["heading"] - float(pose["heading"]) + math.pi) % (2 * math.pi) - math.pi)
    return (math.dist((robot["x"], robot["y"]), (pose["x"], pose["y"])) <= 0.0066 * steps + 0.01
            and turn <= 0.0165 * steps + 0.01)


def counts(page) -> dict[str, int]:
    return {v: int(page.inner_text(f"[data-count='{v}']")) for v in ("1", "4", "-1")}


def press_and_see_ack(page, socket, key: str, value: int) -> dict:
    before, shown = len(socket.of("ack")), counts(page)[str(value)]
    page.keyboard.press(key)
    socket.wait(lambda: len(socket.of("ack")) > before, f"the ack of {key}")
    ack = socket.of("ack")[-1]
    assert ack["value"] == value
    wait_until(page, f"document.querySelector(\"[data-count='{value}']\").textContent === '{shown + 1}'")
    assert page.inner_text("#ack") == f"{'+' if value > 0 else '−'}{abs(value)} acknowledged at step {ack['step']}"
    return ack


def pause(page, socket, key_or_click) -> int:
    key_or_click()
    socket.wait(lambda: socket.frame()["paused"], "a paused frame")
    page.wait_for_selector("body[data-paused=true]")
    return socket.frame()["step"]
