"""A synthetic crowd: simulated participants driven through the real HTTP API.

Each participant makes the calls the study page makes (register as "direct" in
the "synthetic" cohort, then fetch the current trial and post an answer until the
phase is "done", tutorial and questionnaire included), answering with a feedback model of
`study.dog.trainers`. It loads a server the way a crowd would and fills the
database with data whose expected pattern is known, for `coachlab report`.
"""

from __future__ import annotations

import asyncio
import random
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Callable

import httpx
import numpy as np

from study.crowd import CrowdError, questionnaire_answers, study_paths
from study.dog.trainers import FeedbackModel, SimulatedParticipant, model_for
from study.envs.grid import GridLayout

RETRIES = 3
"""Attempts per request on a network error; answers are safe to resend (the server stores one)."""


@dataclass(frozen=True)
class Outcome:
    """What happened to one simulated participant."""

    condition: str | None
    responses: int
    completed: bool
    error: str = ""


@dataclass(frozen=True)
class CrowdResult:
    """What `coachlab crowd` prints: who completed, and the load the server took."""

    participants: int
    completed: int
    responses: int
    seconds: float
    by_condition: dict[str, int] = field(default_factory=dict)
    """Completed participants per condition."""
    errors: tuple[str, ...] = ()

    @property
    def responses_per_s(self) -> float:
        return self.responses / self.seconds if self.seconds > 0 else float("nan")


@dataclass(frozen=True)
class StudyView:
    """What a participant knows from /api/study: the grid and the example behaviours."""

    layout: GridLayout
    examples: dict[str, list[tuple[int, int]]]
    questionnaire: tuple[dict, ...] = ()
    """The questionnaire's items (empty: none)."""


def study_view(study: dict[str, Any]) -> StudyView:
    """Parse the /api/study body; a body without a layout is not a CoachLab study."""
    try:
        lay = study["layout"]
        layout = GridLayout(name="study", width=int(lay["width"]), height=int(lay["height"]),
                            start=tuple(lay["start"]), goal=tuple(lay["goal"]),
                            avoid=tuple(tuple(c) for c in lay["green"]))
        examples = {k: [tuple(c) for c in v] for k, v in study.get("examples", {}).items()}
        questionnaire = tuple((study.get("texts", {}).get("questionnaire") or {}).get("items", ()))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise CrowdError(f"/api/study is not a CoachLab study ({type(exc).__name__}: {exc})") from None
    return StudyView(layout, examples, questionnaire)


BUSY_RETRIES = 30
"""How many 503s (server busy) one request waits out, each for its Retry-After plus jitter, as the page does."""


async def _request(client: httpx.AsyncClient, method: str, url: str, **kwargs) -> httpx.Response:
    busy = 0
    attempt = 0
    while True:
        try:
            reply = await client.request(method, url, **kwargs)
        except httpx.TransportError:
            attempt += 1
            if attempt == RETRIES:
                raise
            await asyncio.sleep(0.2 * attempt)
            continue
        if reply.status_code != 503 or busy == BUSY_RETRIES:
            return reply
        busy += 1
        wait = float(reply.headers.get("Retry-After", "1")) if reply.headers.get("Retry-After", "").isdigit() else 1.0
        await asyncio.sleep(wait * (0.5 + random.random()))


async def run_participant(client: httpx.AsyncClient, view: StudyView, model: FeedbackModel,
                          rng: np.random.Generator, register: str = "/api/participants") -> Outcome:
    """One participant from registration (at `register`, the study's) to the completion code."""
    reply = await _request(client, "POST", register, json={"platform": "direct", "cohort": "synthetic"})
    if reply.status_code != 201:
        return Outcome(None, 0, False, f"register: HTTP {reply.status_code} {reply.text[:200]}")
    me = reply.json()
    base = f"/api/participants/{me['participant_id']}"
    headers = {"Authorization": f"Bearer {me['token']}"}
    person = SimulatedParticipant(rng, view.examples.get(me["prior_label"]) or (), view.layout, model)
    answered = 0
    trial = None  # what comes next, when the last answer's reply said (it does: one request per answer)
    while True:
        if trial is None:
            reply = await _request(client, "GET", f"{base}/trial", headers=headers)
            if reply.status_code != 200:
                return Outcome(me["condition"], answered, False, f"trial: HTTP {reply.status_code} {reply.text[:200]}")
            trial = reply.json()
        if trial["phase"] == "done":
            return Outcome(me["condition"], answered, True)
        if trial["phase"] == "questionnaire":
            body = {"answers": questionnaire_answers(view.questionnaire, rng)}
            reply = await _request(client, "POST", f"{base}/questionnaire", json=body, headers=headers)
            if reply.status_code not in (200, 201):
                return Outcome(me["condition"], answered, False, f"questionnaire: HTTP {reply.status_code} {reply.text[:200]}")
            trial = None
            continue
        answer = person.answer(trial)
        body = {"episode": trial["episode"], "step": trial["step"], "value": answer.value,
                "touched": answer.touched, "client_ms": round(answer.client_ms, 1)}
        reply = await _request(client, "POST", f"{base}/responses", json=body, headers=headers)
        if reply.status_code not in (200, 201):
            return Outcome(me["condition"], answered, False, f"answer: HTTP {reply.status_code} {reply.text[:200]}")
        answered += 1
        trial = reply.json().get("next")


async def run_crowd_async(url: str, participants: int, *, trainer: str = "policy-dependent",
                          concurrency: int = 10, seed: int = 0,
                          transport: httpx.AsyncBaseTransport | None = None,
                          on_done: Callable[[Outcome], None] | None = None, study: str | None = None) -> CrowdResult:
    """Run `participants` simulated people, at most `concurrency` at once, in the dog study `study` (a slug;
    None: the default one)."""
    page, _, register = study_paths("dog", study)
    model = model_for(trainer)
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(participants)]
    limits = httpx.Limits(max_connections=concurrency, max_keepalive_connections=concurrency)
    async with httpx.AsyncClient(base_url=url, transport=transport, limits=limits, timeout=30.0) as client:
        try:
            reply = await _request(client, "GET", page)
        except httpx.TransportError as exc:
            raise CrowdError(f"cannot reach {url}: {exc or type(exc).__name__}") from None
        if reply.status_code != 200:
            raise CrowdError(f"{url}{page} answered HTTP {reply.status_code}")
        view = study_view(reply.json())
        gate = asyncio.Semaphore(concurrency)

        async def one(rng: np.random.Generator) -> Outcome:
            async with gate:
                try:
                    outcome = await run_participant(client, view, model, rng, register)
                except httpx.HTTPError as exc:
                    outcome = Outcome(None, 0, False, f"{type(exc).__name__}: {exc}")
            if on_done is not None:
                on_done(outcome)
            return outcome

        start = time.perf_counter()
        outcomes = await asyncio.gather(*(one(rng) for rng in rngs))
        seconds = time.perf_counter() - start
    done = [o for o in outcomes if o.completed]
    return CrowdResult(participants=participants, completed=len(done),
                       responses=sum(o.responses for o in outcomes), seconds=seconds,
                       by_condition=_in_study_order(Counter(o.condition for o in done)),
                       errors=tuple(o.error for o in outcomes if o.error))


def _in_study_order(counts: Counter) -> dict[str, int]:
    order = {name: i for i, name in enumerate(("improving", "steady", "degrading"))}
    return dict(sorted(counts.items(), key=lambda kv: (order.get(kv[0], len(order)), kv[0])))


def run_crowd(url: str, participants: int, **kwargs: Any) -> CrowdResult:
    """Blocking wrapper of `run_crowd_async`."""
    return asyncio.run(run_crowd_async(url, participants, **kwargs))
