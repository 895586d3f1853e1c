"""Tried as a new user would: a person-like trainer teaches follow on the real /live/ page, keys and drags only.

Starts `coachlab serve` on a fresh SQLite file, opens /live/?seed=S in Debian's Chromium (the page's
defaults: the live reading, the credit indicator on) and, for `--seconds` of the session's
clock, plays a study.robot.people profile at the page: it sees what the page shows (the robot's
and the ball's poses as the page draws them from the frames, and so what the camera faces),
presses the keys 1 and - (and 4 never), pauses and continues with the space bar, carries a stuck
robot away with r, and moves the ball by dragging it with the mouse (between bouts, and after a
success). The one cylinder is taken away as a keyboard user does: Tab to "Remove cylinder", Enter.
Then it stops the browser and the server and scores the session with `coachlab robot evaluate`.

    .venv/bin/python tests/bench/teach_live.py [--seed 5] [--seconds 180] [--trainer rewarder]
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from study.live.session import seed_streams  # noqa: E402
from study.live.socket_trainer import mirror  # noqa: E402
from study.robot.bouts import setup_bout  # noqa: E402
from study.robot.people import person  # noqa: E402
from study.robot.trainers import CURRICULA, TARGETS  # noqa: E402
from study.robot.turtlebot import TurtleBotEnv  # noqa: E402
from tests.conftest import CHROMIUM_FLAGS  # noqa: E402


class PageHands:
    """The page as a person's eyes and hands: a mirror of the scene from the frames the page receives
    (for what it shows), keys for presses, pause, reset and removing, the mouse for dragging objects."""

    def __init__(self, page):
        self.page = page
        self.frames: list[dict] = []
        self.acks: list[dict] = []
        self.env = TurtleBotEnv()
        self.env.reset(seed=0, options={"robot": (0.0, 0.0, 0.0), "ball": None, "cylinder": None})
        page.on("websocket", self._watch)

    def _watch(self, ws) -> None:
        if "/ws/live/" in ws.url:
            ws.on("framereceived", self._message)

    def _message(self, payload) -> None:
        m = json.loads(payload)
        if m["type"] == "frame":
            self.frames.append(m)
            del self.frames[:-50]
        elif m["type"] == "ack":
            self.acks.append(m)

    def __getattr__(self, name):  # poses, sizes, ground truth: what the page draws
        return getattr(self.env, name)

    # ---------------------------------------------------------------- seeing
    def frame(self) -> dict:
        self.page.wait_for_timeout(15)  # Playwright delivers socket events while it waits
        while not self.frames:
            self.page.wait_for_timeout(50)
        f = self.frames[-1]
        mirror(self.env, f)
        return f

    def wait(self, check, seconds: float = 10.0) -> dict:
        deadline = time.monotonic() + seconds
        while not check(f := self.frame()):
            if time.monotonic() > deadline:
                raise RuntimeError("the page did not show what was asked")
        return f

    # ---------------------------------------------------------------- hands
    def screen(self, x: float, y: float) -> tuple[float, float]:
        box = self.page.locator("#arena").bounding_box()
        half = TurtleBotEnv.ARENA / 2
        return (box["x"] + (x + half) / TurtleBotEnv.ARENA * box["width"],
                box["y"] + (half - y) / TurtleBotEnv.ARENA * box["height"])

    def _drag(self, what: str, x: float, y: float) -> None:
        f = self.frame()
        if f[what] is None:
            return
        mouse = self.page.mouse
        mouse.move(*self.screen(f[what]["x"], f[what]["y"]))
        mouse.down()
        sx, sy = self.screen(x, y)
        mouse.move(sx, sy, steps=5)
        mouse.up()
        self.wait(lambda fr: fr[what] is not None and math.dist((fr[what]["x"], fr[what]["y"]), (x, y)) < 0.05, 3.0)

    def place_ball(self, x: float, y: float) -> None:
        self._drag("ball", x, y)
        self.env.place_ball(x, y)

    def place_cylinder(self, x: float, y: float) -> None:
        self._drag("cylinder", x, y)

    def remove_ball(self) -> None:
        pass  # follow's bouts always show the ball

    def remove_cylinder(self) -> None:
        if self.frame()["cylinder"] is not None:  # a keyboard user: focus the button, press Enter
            self.page.focus("#cylinder")
            self.page.keyboard.press("Enter")
            self.wait(lambda fr: fr["cylinder"] is None)
            self.page.keyboard.press("Escape")
            self.page.evaluate("document.activeElement.blur()")  # so that the space bar pauses, not re-adds it

    def place_robot(self, x: float, y: float, heading: float) -> None:
        """A person cannot set a pose: "r" carries the robot somewhere free."""
        before = self.frame()["robot"]
        self.page.keyboard.press("r")
        self.wait(lambda fr: fr["robot"] != before)

    def key(self, name: str) -> None:
        self.page.keyboard.press(name)


def teach(url: str, seed: int, seconds: float, profile: str) -> dict:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_FLAGS)
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        hands = PageHands(page)
        page.goto(f"{url}/live/?seed={seed}")
        page.wait_for_selector("body[data-connection=connected]")
        hands.wait(lambda f: f["step"] > 0, 30.0)
        trainer = person(profile, None, seed_streams(seed)[2])
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(4)[3])
        (phase,) = CURRICULA["follow"]
        target = TARGETS[phase.target]
        t0 = hands.frame()["t"]
        pressed = {"1": 0, "-": 0}
        shown = []
        while hands.frame()["t"] - t0 < seconds:
            hands.key(" ")  # pause, lay out the scene by hand, continue
            hands.wait(lambda f: f["paused"])
            setup_bout(hands, phase, rng)
            trainer.pause()
            hands.key(" ")
            frame = hands.wait(lambda f: not f["paused"])
            bout_end = min(t0 + seconds, frame["t"] + phase.bout)
            gt, t = hands.env.ground_truth(), frame["t"]
            while frame["t"] < bout_end:
                frame = hands.frame()
                if frame["action"] is not None and frame["t"] > t and not frame["paused"]:
                    trainer.watch(gt, 0, t, frame["t"] - t, target)  # the action is not looked at: poses only
                gt, t = hands.env.ground_truth(), frame["t"]
                trainer.tend(hands, t, "follow")
                for _, value in trainer.due(t):
                    key = "1" if value > 0 else "-"
                    hands.key(key)
                    pressed[key] += 1
                if page.locator("#credited").is_visible():
                    text = page.inner_text("#credited")
                    if not shown or shown[-1] != text:
                        shown.append(text)
        hands.key(" ")
        hands.wait(lambda f: f["paused"])
        page.wait_for_timeout(1500)  # the last acks
        session_id = page.get_attribute("body", "data-session")
        page.screenshot(path=str(ROOT / "docs" / "live-taught.png"))
        browser.close()
    return {"session_id": session_id, "pressed": pressed, "acks": len(hands.acks), "credited_shown": shown[-3:],
            "simulated_seconds": round(t - t0, 1)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=180.0, help="session seconds of teaching (default 180)")
    ap.add_argument("--trainer", default="rewarder", help="a study.robot.people profile (default rewarder)")
    ap.add_argument("--port", type=int, default=8765)
    args = ap.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="teach-live-"))
    db = f"sqlite:///{folder / 'live.db'}"
    coachlab = str(ROOT / ".venv" / "bin" / "coachlab")
    server = subprocess.Popen([coachlab, "serve", "--port", str(args.port), "--database-url", db],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        url = f"http://127.0.0.1:{args.port}"
        import httpx

        for _ in range(200):
            try:
                httpx.get(f"{url}/live/", timeout=1)
                break
            except httpx.HTTPError:
                time.sleep(0.1)
        began = time.monotonic()
        out = teach(url, args.seed, args.seconds, args.trainer)
        out["wall_seconds"] = round(time.monotonic() - began, 1)
    finally:
        server.terminate()
        server.wait(30)
    command = [coachlab, "robot", "evaluate", out["session_id"], "--behavior", "follow", "--database-url", db]
    evaluated = subprocess.run([*command, "--format", "json"], capture_output=True, text=True, check=True)
    out["evaluate"] = json.loads(evaluated.stdout)
    print(json.dumps(out, indent=2))
    print("$ coachlab robot evaluate", out["session_id"], "--behavior follow")
    print(subprocess.run(command, capture_output=True, text=True).stdout)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
