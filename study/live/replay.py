"""Replaying a live session's log: the same events at the same steps must give the stored decisions.

A stored session is its settings (algorithm, seed, the learner's settings), its events,
each with the step it was applied at, in order, and its action log (the action of every
decision). `replay` drives a LiveSession, fresh from the seed or restored from a
checkpoint, through the log up to a step, comparing every decision with the stored one
and every press with the decision it was credited to. The server recovers a session
this way after a crash; `coachlab replay` checks a whole session from its seed.

Events stored at step s were applied before decision s + 1. While a session is paused
several ticks may pass at one step; applying all of that step's events in one tick is
the same, since a tick changes nothing but through its events and its decision.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from typing import NamedTuple

from study.live.events import Event, Frame, Outcome
from study.live.session import LiveSession
from study.robot.turtlebot import ACTIONS

__all__ = ["LoggedEvent", "Mismatch", "replay"]


class LoggedEvent(NamedTuple):
    """An event as stored: the step it was applied at, and (feedback) the decision it was credited to."""

    step: int
    event: Event
    credited_step: int | None = None


@dataclass(frozen=True)
class Mismatch:
    """Where a replay first disagreed with the log."""

    step: int
    what: str
    stored: object
    replayed: object

    def __str__(self) -> str:
        return f"step {self.step}: stored {self.what} {self.stored}, replayed {self.replayed}"


def _check(batch: list[LoggedEvent], outcomes) -> Mismatch | None:
    for logged, outcome in zip(batch, outcomes):
        if outcome.status != "applied":
            return Mismatch(logged.step, "event", f"{logged.event.kind} applied",
                            f"{outcome.status} ({outcome.detail or 'no change'})")
        if logged.event.kind == "feedback" and outcome.credited_step != logged.credited_step:
            return Mismatch(logged.step, "credit", logged.credited_step, outcome.credited_step)
    return None


def replay(session: LiveSession, events: Iterable[LoggedEvent], actions: Sequence[int] | None, upto: int,
           on_decision: Callable[[Frame, dict], None] | None = None,
           on_applied: Callable[[LiveSession, list[Outcome]], None] | None = None,
           scene: bool = True) -> Mismatch | None:
    """Drive `session` from its step to decision `upto` through `events` (in order, none applied yet).

    `actions[k]` is the stored action of decision `session.step + 1 + k`; None when the
    action log is not at hand (an export has only the events): the decisions are then not
    compared, only the presses' credit. Events stored at `upto` itself are applied at the
    end (the session was stopped before deciding again). `on_decision(frame, scene)`, if
    given, hears of every decision replayed: its frame (with the outcomes of the events
    applied just before it) and the scene's ground truth as the robot decided, the step's
    events applied. `on_applied(session, outcomes)`, if given, hears of every step's events (none, often)
    just after they were applied, before the decision they precede (there is none after the last step's):
    the session is then as its next decision will see it (`session.env.features()`, say), and a press is
    credited by the next decision's learning step (or a pause among the step's events: then already).
    `scene=False`: on_decision is given None for the scene (the ground truth searches the camera's labels for each object: a timeline does without).
    Returns the first disagreement, or None when the replay matches the log."""
    pending = deque(events)
    expected = iter(actions or ())
    while True:
        batch = []
        while pending and pending[0].step == session.step:
            batch.append(pending.popleft())
        if pending and pending[0].step < session.step:
            return Mismatch(pending[0].step, "log", "an event at this step", f"the session already at step {session.step}")
        if session.step >= upto:
            outcomes = session.apply([e.event for e in batch])
            if on_applied is not None:
                on_applied(session, outcomes)
            bad = _check(batch, outcomes)
            if bad is None and pending:
                return Mismatch(pending[0].step, "log", "an event after the last decision", f"step {upto}")
            return bad
        before = session.step
        if on_decision is None and on_applied is None:
            frame = session.tick([e.event for e in batch])
        else:  # the same tick, split so the session can be read between the events and the decision
            outcomes = session.apply([e.event for e in batch])
            if on_applied is not None:
                on_applied(session, outcomes)
            truth = session.env.ground_truth() if on_decision is not None and scene else None
            frame = replace(session.tick(()), outcomes=tuple(outcomes))
        bad = _check(batch, frame.outcomes)
        if bad is not None:
            return bad
        if frame.step == before:
            return Mismatch(before + 1, "action", "a decision", "none (the session is paused)")
        if on_decision is not None:
            on_decision(frame, truth)
        if actions is None:
            continue
        want = next(expected, None)
        if want is None:
            return Mismatch(frame.step, "log", "no action", ACTIONS[frame.action])
        if frame.action != want:
            return Mismatch(frame.step, "action", ACTIONS[want], ACTIONS[frame.action])
