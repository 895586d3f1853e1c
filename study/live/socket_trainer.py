"""The scripted robot trainer as a client of a live session: the page's own messages, over the real socket.

`drive` creates (or joins) a live session on a running server, connects to
/ws/live/{id}, and runs a behaviour's curriculum the way `coachlab robot train` does:
bouts, the robot paused between them while the trainer lays out the scene by hand
(study.robot.bouts), and every press sent as {"type": "feedback"} when it lands.
The trainer judges the ground truth (distances, bearings, what the camera shows) on a
mirror of the session's scene, rebuilt from each frame's poses; its hands move things by
sending place/remove/reset_robot messages. Presses are timed in the session's simulated
seconds (the frames' t), which run with the wall clock while the robot runs.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field

import httpx
import numpy as np
from websockets.sync.client import connect

from study.live import seed_streams
from study.robot.bouts import Lure, setup_bout
from study.robot.press_judging import ModelTrainer, ModelTrainerConfig
from study.robot.trainers import CURRICULA, TARGETS, Trainer, TrainerConfig, target_none
from study.robot.turtlebot import ACTIONS, TurtleBotEnv

__all__ = ["LiveDriveResult", "create_session", "drive", "RemoteScene"]


class LiveError(RuntimeError):
    """The server refused or closed the session (the message says how)."""


@dataclass
class LiveDriveResult:
    session_id: str
    token: str
    wall_seconds: float
    sim_seconds: float
    frames: int
    sent: dict = field(default_factory=dict)
    acked: dict = field(default_factory=dict)
    errors: list = field(default_factory=list)


def create_session(url: str, algorithm: str, seed: int, token: str | None = None, label: str | None = None,
                   reading: str = "paper") -> dict:
    """POST /api/live-sessions; {"session_id", "token"}."""
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    body = ({"algorithm": algorithm, "seed": seed} | ({"label": label} if label else {})
            | ({"reading": reading} if reading != "paper" else {}))
    r = httpx.post(f"{url.rstrip('/')}/api/live-sessions", json=body, headers=headers, timeout=30)
    if r.status_code != 201:
        raise LiveError(f"creating a live session: {r.status_code} {r.text}")
    return r.json()


def mirror(e: TurtleBotEnv, f: dict) -> None:
    """Set a local env to a frame the live socket sent (poses, ball, cylinder, time) and render its camera:
    a trainer then sees what the page shows, without simulating."""
    e.robot.position, e.robot.angle = (f["robot"]["x"], f["robot"]["y"]), f["robot"]["heading"]
    for name, body, present, place, remove in (
            ("ball", e.ball, e.ball_present, e.place_ball, e.remove_ball),
            ("cylinder", e.cyl_body, e.cylinder_present, e.place_cylinder, e.remove_cylinder)):
        if f[name] is None:
            if present:
                remove()
        elif present:
            body.position = (f[name]["x"], f[name]["y"])  # the mirror never simulates: no reindexing needed
        else:
            place(f[name]["x"], f[name]["y"])
    e.time = f["t"]
    e.observe()


class RemoteScene:
    """A live session's scene as the trainer's hands reach it: a TurtleBotEnv mirror kept in step with
    the frames; placing, removing and carrying the robot send the page's messages."""

    def __init__(self, ws):
        self.ws = ws
        self.env = TurtleBotEnv()
        self.env.reset(seed=0, options={"robot": (0.0, 0.0, 0.0), "ball": None, "cylinder": None})
        self.frame: dict | None = None
        self.frames = 0
        self.acked: dict = {}
        self.errors: list = []

    def __getattr__(self, name):  # everything a hand reads: poses, sizes, ground truth
        return getattr(self.env, name)

    # ------------------------------------------------------------ messages
    def send(self, **message) -> None:
        self.ws.send(json.dumps(message))

    def _handle(self, text: str) -> None:
        m = json.loads(text)
        if m["type"] == "frame":
            self.frame = m
            self.frames += 1
        elif m["type"] == "ack":
            self.acked[m["value"]] = self.acked.get(m["value"], 0) + 1
        elif m["type"] == "error":
            self.errors.append(m["detail"])

    def next_frame(self, timeout: float = 5.0) -> dict:
        """The newest frame (waiting for one if none is queued), mirrored; acks and errors noted on the way."""
        seen = self.frames
        deadline = time.monotonic() + timeout
        while True:
            try:
                text = self.ws.recv(timeout=0 if self.frames > seen else max(0.0, deadline - time.monotonic()))
            except TimeoutError:
                if self.frames > seen:
                    break
                raise LiveError("no frame from the live session") from None
            self._handle(text)
        self._mirror(self.frame)
        return self.frame

    def wait_for(self, check, timeout: float = 5.0) -> dict:
        deadline = time.monotonic() + timeout
        while not check(frame := self.next_frame(max(0.1, deadline - time.monotonic()))):
            if time.monotonic() > deadline:
                raise LiveError("the live session did not do what was asked")
        return frame

    def _mirror(self, f: dict) -> None:
        mirror(self.env, f)

    # -------------------------------------------------------------- hands
    def place_ball(self, x: float, y: float) -> None:
        self.send(type="place_ball", x=float(x), y=float(y))
        self.env.place_ball(x, y)

    def place_cylinder(self, x: float, y: float) -> None:
        self.send(type="place_cylinder", x=float(x), y=float(y))
        self.env.place_cylinder(x, y)

    def remove_ball(self) -> None:
        if self.env.ball_present:
            self.send(type="remove_ball")
            self.env.remove_ball()

    def remove_cylinder(self) -> None:
        if self.env.cylinder_present:
            self.send(type="remove_cylinder")
            self.env.remove_cylinder()

    def place_robot(self, x: float, y: float, heading: float) -> None:
        """A person cannot set a pose through the page: "reset robot" carries it somewhere free instead."""
        before = tuple(self.env.robot.position)
        self.send(type="reset_robot")
        self.wait_for(lambda f: (f["robot"]["x"], f["robot"]["y"]) != before)


def drive(url: str, session_id: str, token: str, behavior: str, seconds: float, seed: int,
          trainer_config: TrainerConfig | ModelTrainerConfig = TrainerConfig(), clock: str = "wall",
          limit_step: int | None = None, person: str | None = None) -> LiveDriveResult:
    """Train `behavior` on the live session for `seconds` (see the module docstring); a
    ModelTrainerConfig trains with study.robot.press_judging' trainer, which reads the policy's
    probabilities from each frame.

    `clock`: "wall" counts wall-clock seconds, pauses included; "session" counts the session's
    simulated seconds, which run only while the robot runs (a time budget such as the robot
    study's). `limit_step`: the session's last decision, if it has a budget: the drive ends there.
    `person`: a study.robot.people profile trains instead (trainer_config then ignored): it sees the frames'
    poses only, and its hands move the ball through the page's messages after a success."""
    if clock not in ("wall", "session"):
        raise ValueError(f"clock must be 'wall' or 'session', not {clock!r}")
    ws_url = url.replace("http://", "ws://").replace("https://", "wss://").rstrip("/")
    model = isinstance(trainer_config, ModelTrainerConfig)
    if person is not None:
        from study.robot.people import person as person_of

        trainer, model = person_of(person, None, seed_streams(seed)[2]), False
    else:
        trainer = (ModelTrainer if model else Trainer)(trainer_config, seed_streams(seed)[2])
    tend = getattr(trainer, "tend", None)
    hands = np.random.default_rng(np.random.SeedSequence(seed).spawn(4)[3])
    start = time.monotonic()
    with connect(f"{ws_url}/ws/live/{session_id}?token={token}", open_timeout=30) as ws:
        scene = RemoteScene(ws)
        frame = scene.next_frame(30.0)
        t0 = frame["t"]
        spent = lambda: limit_step is not None and scene.frame["step"] >= limit_step  # noqa: E731
        if clock == "wall":
            elapsed = lambda: time.monotonic() - start  # noqa: E731
        else:
            elapsed = lambda: scene.frame["t"] - t0  # noqa: E731
        phases = CURRICULA[behavior]
        total = sum(p.seconds for p in phases)
        sent: dict = {}
        t, phase_end = 0.0, 0.0
        for phase in phases:
            phase_end += seconds * phase.seconds / total
            target = TARGETS[phase.target] if phase.target != "none" else target_none
            while elapsed() < phase_end and not spent():
                scene.send(type="pause")
                scene.wait_for(lambda f: f["paused"])
                setup_bout(scene, phase, hands)
                trainer.pause()
                scene.send(type="resume")
                frame = scene.wait_for(lambda f: not f["paused"])
                bout_end = min(phase_end, elapsed() + phase.bout)
                lure = Lure(frame["t"] - t0) if phase.objects == "lure" else None
                gt, t = scene.env.ground_truth(), frame["t"] - t0
                while elapsed() < bout_end and not spent():
                    frame = scene.next_frame()
                    now = frame["t"] - t0
                    if frame["action"] is not None and now > t:
                        extra = {"probs": frame["probs"]} if model else {}
                        trainer.watch(gt, ACTIONS.index(frame["action"]), t, now - t, target, **extra)
                    gt, t = scene.env.ground_truth(), now
                    over = lure is not None and lure.bout_over(scene, trainer, t)
                    if tend is not None:
                        tend(scene, t, behavior)
                    for _, value in trainer.due(t):
                        scene.send(type="feedback", value=int(value))
                        sent[int(value)] = sent.get(int(value), 0) + 1
                    if over:
                        break
        scene.send(type="pause")
        scene.wait_for(lambda f: f["paused"])
        end = time.monotonic() + 1.0  # the last acks
        while time.monotonic() < end and sum(scene.acked.values()) < sum(sent.values()):
            try:
                scene._handle(ws.recv(timeout=0.1))
            except TimeoutError:
                pass
    return LiveDriveResult(session_id, token, round(time.monotonic() - start, 3), round(t, 3), scene.frames,
                           {f"{v:+d}": n for v, n in sorted(sent.items())},
                           {f"{v:+d}": n for v, n in sorted(scene.acked.items())}, scene.errors)
