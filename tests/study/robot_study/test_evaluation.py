"""Scoring a participant's robot: the learner rebuilt at given steps from the log, and the watched test episode."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from study.live import Event, LiveSession
from study.live.replay import LoggedEvent
from study.robot import scoring
from study.robot_study.evaluation import (
    curve_steps,
    learners_at,
    placements,
    success_share,
    watched_episode,
)


def test_the_learner_at_each_step_is_rebuilt_from_the_log_without_touching_the_session():
    events = {3: [Event("feedback", 1.0)], 30: [Event("feedback", -1.0)], 44: [Event("pause")],
              45: [Event("place_ball", x=1.0, y=-1.0), Event("resume")], 70: [Event("feedback", 4.0)]}
    live = LiveSession("coach", seed=11, limit_step=90)
    log, actions, weights = [], [], {0: live.agent.model.W.copy()}
    for k in range(95):
        frame = live.tick(events.get(k, ()))
        log += [LoggedEvent(o.step, o.event, o.credited_step) for o in frame.outcomes if o.status == "applied"]
        if frame.action is not None:
            actions.append(frame.action)
        weights[live.step] = live.agent.model.W.copy()
    marks = curve_steps(90, 30)
    assert marks == [0, 30, 60, 90]
    fresh = LiveSession("coach", seed=11, limit_step=90)
    learners, mismatch = learners_at(fresh, log, actions, marks)
    assert mismatch is None and len(learners) == 4
    for step, agent in zip(marks, learners):
        np.testing.assert_array_equal(agent.model.W, weights[step])
    assert not np.array_equal(learners[1].model.W, learners[3].model.W)  # it learned in between
    tampered = list(actions)
    tampered[40] = (tampered[40] + 1) % 5
    learners, mismatch = learners_at(LiveSession("coach", seed=11, limit_step=90), log, tampered, marks)
    assert len(learners) == 2 and mismatch.step == 41 and mismatch.what == "action"


@pytest.mark.slow  # greedy rollouts with the camera: several seconds each on a loaded machine
def test_a_watched_episode_is_the_success_measures_own_episode_with_its_poses():
    agent = LiveSession("tamer", seed=12).agent
    before = copy.deepcopy(agent.model.W)
    first = watched_episode(agent, "follow", 0, seed=2)
    again = watched_episode(agent, "follow", 0, seed=2)
    assert first == again  # the same placements for everyone: the set's seed and the episode's number
    assert first.success == scoring.episode(copy.deepcopy(agent), "follow", 0, placements(2, 0))
    np.testing.assert_array_equal(agent.model.W, before)
    t, x, y, heading, bx, by, cx, cy = first.frames[0]
    assert t == 0.0 and bx is not None and cx is None  # follow: the ball alone
    assert first.frames[-1][0] == first.seconds and 0 < first.seconds <= scoring.LIMITS["follow"] + 0.1
    assert all(b[0] - a[0] > 0 for a, b in zip(first.frames, first.frames[1:]))
    other = watched_episode(agent, "follow", 1, seed=2)
    assert other.frames[0] != first.frames[0]  # a fresh placement


@pytest.mark.slow
def test_the_probe_share_is_the_share_of_its_episodes_done():
    agent = LiveSession("coach", seed=13).agent
    share = success_share(agent, "follow", 2, seed=1)
    wins = [scoring.episode(copy.deepcopy(agent), "follow", k, placements(1, k)) for k in range(2)]
    assert share == sum(wins) / 2
