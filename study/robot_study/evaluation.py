"""Scoring a participant's robot: the watched test, the probe set, and the learner along the way.

All three use the offline study's success measure (study.robot.scoring.episode, greedy, learning
off). Each episode k of a set draws its placements from its own generator,
`default_rng([seed, k])`, so that an episode can be computed on its own (the test is
streamed to the page one episode at a time) and every participant's robot meets the same
placements: the test set (`test_seed`) for the final score, the probe set (`probe_seed`)
for the training curve. Neither set is one the robot trained on.

`learners_at` rebuilds the learner as it was at given steps of a stored session by
replaying its log (study.live.replay): the curve is measured on copies, so measuring it
changes nothing about the session.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from study.live import LiveSession, Mismatch, replay
from study.live.replay import LoggedEvent
from study.robot import scoring
from study.robot.turtlebot import TurtleBotEnv

__all__ = ["WatchedEpisode", "placements", "watched_episode", "success_share", "curve_steps", "learners_at"]

FRAME_EVERY = 2
"""A watched episode keeps every second decision's poses (15 per simulated second)."""


def placements(seed: int, k: int) -> np.random.Generator:
    """The generator of episode k of a set."""
    return np.random.default_rng([seed, k])


@dataclass(frozen=True)
class WatchedEpisode:
    """One test episode as the page replays it."""

    k: int
    success: bool
    seconds: float
    """Simulated seconds the episode lasted."""
    frames: list
    """[t, robot x, y, heading, ball x, y, cylinder x, y] per kept decision (None for an absent object), mm."""


def _pose(env: TurtleBotEnv) -> list:
    r = lambda v: round(float(v), 3)  # noqa: E731  millimetres
    x, y = env.robot.position
    ball = [r(v) for v in env.ball.position] if env.ball_present else [None, None]
    cyl = [r(v) for v in env.cyl_body.position] if env.cylinder_present else [None, None]
    return [r(env.time), r(x), r(y), r(env.robot.angle), *ball, *cyl]


def watched_episode(agent, behavior: str, k: int, seed: int) -> WatchedEpisode:
    """Test episode k of the set `seed`, with the poses a watcher sees."""
    env, frames, n = TurtleBotEnv(), [], [0]

    def keep(e):
        if n[0] % FRAME_EVERY == 0:
            frames.append(_pose(e))
        n[0] += 1

    ok = scoring.episode(copy.deepcopy(agent), behavior, k, placements(seed, k), env, on_step=keep)
    if frames[-1][0] != round(env.time, 3):
        frames.append(_pose(env))
    return WatchedEpisode(k, bool(ok), round(env.time, 3), frames)


def success_share(agent, behavior: str, episodes: int, seed: int) -> float:
    """Share of the set's first `episodes` episodes the robot does (the probe set's measure)."""
    env = TurtleBotEnv()
    wins = sum(bool(scoring.episode(copy.deepcopy(agent), behavior, k, placements(seed, k), env))
               for k in range(episodes))
    return wins / episodes


def curve_steps(limit_step: int, every_steps: int) -> list[int]:
    """Where the training curve is measured: step 0, every `every_steps` decisions, and the last one."""
    steps = list(range(0, limit_step, every_steps))
    return steps + [limit_step]


def learners_at(session: LiveSession, events: Sequence[LoggedEvent], actions: Sequence[int],
                steps: Sequence[int]) -> tuple[list, Mismatch | None]:
    """Copies of the session's learner right after decision `step`, for each of `steps` (ascending),
    replaying its log from its current step; stops at the first disagreement with the log
    (returned with the copies made so far). Events after the last step are not replayed."""
    learners, pending = [], list(events)  # in the stored order: by step, then as applied
    for step in steps:
        # events stored at the mark itself wait for the next stretch: they were applied with decision step + 1
        cut = next((i for i, e in enumerate(pending) if e.step >= step), len(pending))
        batch, pending = pending[:cut], pending[cut:]
        start = session.step
        mismatch = replay(session, batch, actions[start:step], upto=step)
        if mismatch is not None:
            return learners, mismatch
        learners.append(copy.deepcopy(session.agent))
    return learners, None
