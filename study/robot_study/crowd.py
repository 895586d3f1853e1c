"""A synthetic crowd for the robot study: simulated people taking the whole path over the real API.

Each participant makes the page's calls (the texts, eligibility, registration as a
synthetic participant from a direct link, the practice over its socket, the training,
the test, the questionnaire) and trains the robot with the robot issue's scripted trainer
(study.robot.trainers) over the live socket, as `coachlab robot live` does
(study.live.socket_trainer.drive, on the session's own clock, so pauses between bouts do not use
up the budget). Every person differs: a trainer seed of their own and a person-like
variation drawn from it (`Person.draw`): their reaction delay range, how fast and how
often they press, how readily they give -1, and how often they press twice for a new
right action. Sessions run in real time, so a synthetic run brings shorter budgets of its
own (the server accepts those from synthetic participants on a direct link only).
"""

from __future__ import annotations

import json
import secrets
import time
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace

import httpx
import numpy as np
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from study.crowd import CrowdError, questionnaire_answers, study_paths
from study.live.socket_trainer import LiveError, drive
from study.robot.press_judging import ModelTrainerConfig
from study.robot.trainers import TrainerConfig
from study.robot.turtlebot import DT

__all__ = ["Person", "Outcome", "RobotCrowdResult", "take_part", "run_crowd"]

WAIT = 1.0  # s between retries of a phase the server says is not over yet


@dataclass(frozen=True)
class Person:
    """One simulated participant: their seed and how they give feedback."""

    seed: int
    trainer: TrainerConfig | ModelTrainerConfig

    @classmethod
    def draw(cls, seed: int, trainer: str = "scripted") -> Person:
        """`trainer`: "scripted" (study.robot.trainers, varied as below), or "quality" / "advantage"
        (study.robot.press_judging, with looks every 0.25-0.5 s and a slope of 2-6 of their own)."""
        rng = np.random.default_rng([seed, 17])
        if trainer != "scripted":
            return cls(seed, ModelTrainerConfig(trainer, looks_per_second=round(float(rng.uniform(2.0, 4.0)), 3),
                                                slope=round(float(rng.uniform(2.0, 6.0)), 3)))
        low = float(rng.uniform(0.15, 0.4))
        return cls(seed, replace(TrainerConfig(),
                                 delay=(round(low, 3), round(low + float(rng.uniform(0.3, 0.7)), 3)),
                                 min_gap=round(float(rng.uniform(0.12, 0.3)), 3),
                                 reminder_seconds=round(float(rng.uniform(1.2, 3.0)), 3),
                                 p_negative=round(float(rng.uniform(0.4, 0.95)), 3),
                                 improvement_below=round(float(rng.uniform(0.0, 0.6)), 3)))


@dataclass(frozen=True)
class Outcome:
    participant_id: str | None
    algorithm: str | None
    completed: bool
    score: float | None = None
    presses: dict = field(default_factory=dict)
    error: str = ""


@dataclass(frozen=True)
class RobotCrowdResult:
    participants: int
    completed: int
    seconds: float
    by_algorithm: dict[str, int]
    scores: dict[str, list[float]]
    errors: tuple[str, ...] = ()


class _Refused(RuntimeError):
    pass


def _call(client: httpx.Client, method: str, path: str, *, ok=(200, 201), retry_on: str | None = None,
          patience: float = 30.0, **kw) -> dict:
    """One request; a 409 whose detail is `retry_on` (a phase not over yet) is retried for `patience` s."""
    deadline = time.monotonic() + patience
    while True:
        reply = client.request(method, path, **kw)
        if reply.status_code in ok:
            return reply.json()
        if retry_on is not None and reply.status_code == 409 and reply.json().get("detail") == retry_on \
                and time.monotonic() < deadline:
            time.sleep(WAIT)
            continue
        raise _Refused(f"{method} {path}: HTTP {reply.status_code} {reply.text[:200]}")


def _practise(ws_url: str, live: dict, rng: np.random.Generator) -> None:
    """Press a key now and then until the practice robot's time is up."""
    with connect(f"{ws_url}/ws/live/{live['session_id']}?token={live['token']}", open_timeout=30) as ws:
        next_press = time.monotonic() + float(rng.uniform(0.5, 1.5))
        while True:
            message = json.loads(ws.recv(timeout=10))
            if message["type"] != "frame":
                continue
            if message["step"] >= live["limit_step"]:
                return
            if time.monotonic() >= next_press:
                ws.send(json.dumps({"type": "feedback", "value": int(rng.choice([1, 1, 4, -1]))}))
                next_press = time.monotonic() + float(rng.uniform(0.5, 1.5))


def _until_spent(client: httpx.Client, base: str, auth: dict, which: str, run, attempts: int = 6) -> None:
    """Run the practice or the training until its budget is spent, reconnecting after a dropped
    socket as the page does (a reconnect continues the session where it stopped)."""
    for attempt in range(attempts):
        live = _call(client, "GET", base, headers=auth)[which]
        if live["step"] >= live["limit_step"]:
            return
        try:
            run(live)
        except (LiveError, ConnectionClosed, OSError, TimeoutError) as exc:
            if attempt == attempts - 1:
                raise _Refused(f"the {which} session kept failing: {type(exc).__name__}: {exc}") from None
            time.sleep(WAIT * (attempt + 1))


def take_part(url: str, person: Person, *, budget_seconds: float | None, practice_seconds: float | None,
              test_timeout: float = 1800.0, study: str | None = None) -> Outcome:
    """One participant from the texts to the completion code (see the module docstring), in the robot study
    `study` (a slug; None: the default one)."""
    page, eligibility, register = study_paths("robot", study)
    token = secrets.token_urlsafe(32)
    ws_url = url.replace("http://", "ws://").replace("https://", "wss://")
    rng = np.random.default_rng([person.seed, 23])
    me = None
    with httpx.Client(base_url=url, timeout=60.0) as client:
        try:
            texts = _call(client, "GET", page)
            who = {"platform": "direct", "cohort": "synthetic"}
            _call(client, "POST", eligibility, json=who)
            own = {k: v for k, v in (("budget_seconds", budget_seconds), ("practice_seconds", practice_seconds)) if v}
            me = _call(client, "POST", register, json=who | own,
                       headers={"Authorization": f"Bearer {token}"})
            auth = {"Authorization": f"Bearer {token}"}
            base = f"/api/robot-study/participants/{me['participant_id']}"
            _until_spent(client, base, auth, "practice", lambda live: _practise(ws_url, live, rng))
            _call(client, "POST", f"{base}/training", headers=auth, retry_on="the practice is not over yet")
            acked: Counter = Counter()

            def train(live: dict) -> None:
                result = drive(url, live["session_id"], live["token"], texts["behavior"],
                               live["limit_step"] * DT - live["t"], person.seed, person.trainer, clock="session",
                               limit_step=live["limit_step"])
                acked.update(result.acked)

            _until_spent(client, base, auth, "training", train)
            _call(client, "POST", f"{base}/test", headers=auth, retry_on="the training time is not used up yet")
            deadline = time.monotonic() + test_timeout
            while (test := _call(client, "GET", f"{base}/test", params={"first": 1000}, headers=auth))["score"] is None:
                if time.monotonic() > deadline:
                    raise _Refused("the test did not finish in time")
                time.sleep(2 * WAIT)
            items = tuple((texts["texts"].get("questionnaire") or {}).get("items", ()))
            if items:
                answers = questionnaire_answers(items, rng) | {"strategy": "scripted trainer"}
                answers = {k: v for k, v in answers.items() if any(i["id"] == k for i in items)}
                _call(client, "POST", f"{base}/questionnaire", json={"answers": answers}, headers=auth)
            state = _call(client, "GET", base, headers=auth)
            if state["phase"] != "done":
                raise _Refused(f"ended in phase {state['phase']}")
            return Outcome(me["participant_id"], state["algorithm"], True, test["score"], dict(acked))
        except (_Refused, httpx.HTTPError, OSError, TimeoutError, RuntimeError, ConnectionClosed) as exc:
            return Outcome(me and me["participant_id"], None, False, error=f"{type(exc).__name__}: {exc}")


def run_crowd(url: str, participants: int, *, concurrency: int = 4, seed: int = 0,
              budget_seconds: float | None = None, practice_seconds: float | None = None, trainer: str = "scripted",
              on_done: Callable[[Outcome], None] | None = None, study: str | None = None) -> RobotCrowdResult:
    """`participants` simulated people, at most `concurrency` at once, person k with seed `seed + k`
    and a trainer of the kind `trainer` (Person.draw)."""
    page = study_paths("robot", study)[0]
    try:
        reply = httpx.get(f"{url}{page}", timeout=30)
    except httpx.TransportError as exc:
        raise CrowdError(f"cannot reach {url}: {exc or type(exc).__name__}") from None
    if reply.status_code != 200:
        raise CrowdError(f"{url}{page} answered HTTP {reply.status_code}: not a CoachLab robot study")

    def one(k: int) -> Outcome:
        outcome = take_part(url, Person.draw(seed + k, trainer), budget_seconds=budget_seconds,
                            practice_seconds=practice_seconds, study=study)
        if on_done is not None:
            on_done(outcome)
        return outcome

    start = time.perf_counter()
    with ThreadPoolExecutor(concurrency) as pool:
        outcomes = list(pool.map(one, range(participants)))
    done = [o for o in outcomes if o.completed]
    scores: dict[str, list[float]] = {}
    for o in done:
        scores.setdefault(o.algorithm, []).append(o.score)
    return RobotCrowdResult(participants, len(done), time.perf_counter() - start,
                            dict(sorted(Counter(o.algorithm for o in done).items())), scores,
                            tuple(o.error for o in outcomes if o.error))
