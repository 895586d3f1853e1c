"""The live session: one decision per tick, checked scene edits, feedback credited and reported, exact snapshots."""

import math

import numpy as np
import pytest

from study.agents.realtime_coach import RealtimeCoachConfig
from study.live import Event, LiveSession, replay
from study.live.replay import LoggedEvent
from study.robot.turtlebot import ACTIONS

PAUSE, RESUME = Event("pause"), Event("resume")


def run(session, ticks, events_at=None):
    """Tick `ticks` times, handing events_at[k] to the k-th tick; the actions taken."""
    actions = []
    for k in range(ticks):
        frame = session.tick((events_at or {}).get(k, ()))
        actions.append(frame.action)
    return actions


def test_each_tick_takes_one_decision_and_reports_the_scene():
    s = LiveSession("coach", seed=3)
    start = tuple(s.env.robot.position)
    frames = [s.tick() for _ in range(30)]
    assert [f.step for f in frames] == list(range(1, 31))
    assert frames[-1].t == pytest.approx(30 * 0.033)
    assert all(f.action in range(len(ACTIONS)) and len(f.probs) == len(ACTIONS) for f in frames)
    assert sum(frames[0].probs) == pytest.approx(1.0)
    assert tuple(s.env.robot.position) != start and frames[-1].robot[:2] == tuple(s.env.robot.position)
    assert -math.pi <= frames[-1].robot[2] <= math.pi and frames[-1].mode == "train" and not frames[-1].paused


def test_pause_stops_the_clock_and_resume_continues():
    s = LiveSession("coach", seed=1)
    run(s, 5)
    paused = s.tick([PAUSE])
    assert paused.paused and paused.step == 5 and paused.action is None
    assert [s.tick().step for _ in range(3)] == [5, 5, 5]
    again = s.tick([PAUSE])  # redundant: ignored, not refused
    assert again.outcomes[0].status == "ignored"
    assert s.tick([RESUME]).step == 6


def test_objects_are_placed_inside_the_walls_and_clear_of_other_bodies():
    s = LiveSession("coach", seed=2)
    rx, ry = s.env.robot.position
    far = (-rx / abs(rx) * 1.2 if rx else 1.2, -ry / abs(ry) * 1.2 if ry else 1.2)
    [ok, outside, on_robot, nan] = s.apply([Event("place_ball", x=far[0], y=far[1]),
                                            Event("place_cylinder", x=1.95, y=0.0),
                                            Event("place_cylinder", x=rx + 0.2, y=ry),
                                            Event("place_cylinder", x=float("nan"), y=0.0)])
    assert ok.status == "applied" and tuple(s.env.ball.position) == pytest.approx(far)
    assert (outside.status, outside.detail) == ("refused", "outside the arena")
    assert (on_robot.status, on_robot.detail) == ("refused", "inside another body")
    assert nan.detail == "x and y must be numbers"
    [gone, again] = s.apply([Event("remove_ball"), Event("remove_ball")])
    assert (gone.status, again.status) == ("applied", "ignored") and not s.env.ball_present


def test_reset_robot_carries_it_clear_of_the_objects():
    s = LiveSession("coach", seed=4)
    for _ in range(20):
        [o] = s.apply([Event("reset_robot")])
        x, y, _ = o.pose
        assert abs(x) <= 1.1 and abs(y) <= 1.1
        assert all(math.dist((x, y), c) >= s.env.ROBOT_RADIUS + r for c, r in s.bodies(leave_out="robot"))


def test_feedback_lands_on_the_decision_shown_and_is_credited_d_back():
    s = LiveSession("coach", seed=5)
    run(s, 10)
    frame = s.tick([Event("feedback", 1.0)])
    [o] = frame.outcomes
    assert o.status == "applied" and o.step == 10 and frame.step == 11
    d = RealtimeCoachConfig().delay
    assert o.credited_step == 10 - d and o.credit.trace == 0.95 and len(o.credit.probs) == 5
    [four] = s.tick([Event("feedback", 4.0)]).outcomes
    assert four.credit.trace == 0.9999
    assert s.counts == {1.0: 1, 4.0: 1, -1.0: 0}
    refused = s.apply([Event("feedback", 2.0), Event("feedback", True), PAUSE, Event("feedback", -1.0)])
    assert [o.detail for o in refused] == ["feedback value must be 1, 4 or -1"] * 2 + [None, "session is paused"]


def test_test_mode_acts_greedily_and_learns_nothing():
    s = LiveSession("coach", seed=6)
    run(s, 8)
    s.tick([Event("mode", mode="test")])
    W = s.agent.model.W.copy()
    frames = [s.tick([Event("feedback", 1.0)] if k == 0 else []) for k in range(20)]
    assert frames[0].outcomes[0].detail == "learning is off in test mode"
    assert all(f.action == int(np.argmax(f.probs)) for f in frames)
    np.testing.assert_array_equal(s.agent.model.W, W)
    assert s.tick([Event("mode", mode="sideways")]).outcomes[0].detail == "mode must be train or test"


@pytest.mark.slow
@pytest.mark.parametrize("algorithm", ["coach", "tamer"])
def test_the_same_events_at_the_same_steps_give_the_same_decisions_and_a_snapshot_continues_exactly(algorithm):
    events = {5: [Event("feedback", 1.0)], 40: [Event("feedback", -1.0), Event("feedback", 1.0)],
              60: [PAUSE], 61: [Event("place_ball", x=0.0, y=0.0), Event("reset_robot")], 62: [RESUME],
              90: [Event("feedback", 4.0)], 120: [Event("mode", mode="test")], 150: [Event("mode", mode="train")]}
    first = LiveSession(algorithm, seed=7)
    actions = run(first, 200, events)
    second = LiveSession(algorithm, seed=7)
    assert run(second, 200, events) == actions
    np.testing.assert_array_equal(first.agent.model.W, second.agent.model.W)
    # a snapshot midway continues exactly as the session that was never interrupted
    third = LiveSession(algorithm, seed=7)
    head = run(third, 100, events)
    resumed = LiveSession.restore(third.snapshot())
    tail = run(resumed, 100, {k - 100: e for k, e in events.items() if k >= 100})
    assert head + tail == actions
    np.testing.assert_array_equal(resumed.agent.model.W, first.agent.model.W)
    assert LiveSession(algorithm, seed=8).tick().probs is not None
    assert run(LiveSession(algorithm, seed=8), 60) != actions[:60]


def test_a_tamer_press_is_spread_over_the_decisions_its_delay_window_covers():
    s = LiveSession("tamer", seed=9)
    run(s, 30)
    [o] = s.tick([Event("feedback", 1.0)]).outcomes
    shares = o.credit.shares
    assert o.credit.trace is None and sum(share for _, share in shares) == pytest.approx(1.0)
    backs = [b for b, _ in shares]
    assert min(backs) >= 5 and max(backs) <= 25  # 0.2..0.8 s back at 33 ms a decision
    assert o.credited_step == 30 - o.credit.back


def logged_run(algorithm, seed, ticks, events_at):
    """A session run with events, and its log as the server stores it: applied events with their steps, actions."""
    s = LiveSession(algorithm, seed=seed)
    log, actions = [], []
    for k in range(ticks):
        frame = s.tick(events_at.get(k, ()))
        log += [LoggedEvent(o.step, o.event, o.credited_step) for o in frame.outcomes if o.status == "applied"]
        if frame.action is not None:
            actions.append(frame.action)
    return s, log, actions


EVENTS = {3: [Event("feedback", 1.0)], 20: [Event("feedback", -1.0)], 30: [PAUSE],
          31: [Event("place_ball", x=0.5, y=0.5), Event("reset_robot")], 35: [RESUME],
          50: [Event("feedback", 4.0), Event("mode", mode="test")], 70: [Event("mode", mode="train")],
          90: [Event("feedback", 1.0), PAUSE]}


@pytest.mark.parametrize("algorithm", ["coach", "tamer"])
def test_replay_reproduces_a_logged_session_and_names_the_first_mismatch(algorithm):
    s, log, actions = logged_run(algorithm, 11, 100, EVENTS)
    again = LiveSession(algorithm, seed=11)
    assert replay(again, log, actions, upto=s.step) is None
    assert again.step == s.step and again.paused
    np.testing.assert_array_equal(again.agent.model.W, s.agent.model.W)
    wrong = list(actions)
    wrong[40] = (wrong[40] + 1) % 5
    bad = replay(LiveSession(algorithm, seed=11), log, wrong, upto=s.step)
    assert bad.step == 41 and bad.what == "action"
    assert replay(LiveSession(algorithm, seed=12), log, actions, upto=s.step) is not None  # another seed
    # from a checkpoint: restore, then the rest of the log
    head, head_log, head_actions = logged_run(algorithm, 11, 60, EVENTS)
    rest = [e for e in log if e not in head_log]
    resumed = LiveSession.restore(head.snapshot())
    assert replay(resumed, rest, actions[len(head_actions):], upto=s.step) is None
    np.testing.assert_array_equal(resumed.agent.model.W, s.agent.model.W)


def test_a_time_budget_ends_the_session_after_its_last_decision_learning_from_it():
    s = LiveSession("coach", seed=10, limit_step=20)
    run(s, 19)
    W = s.agent.model.W.copy()
    last = s.tick([Event("feedback", 1.0)])  # a press on decision 19, credited when decision 20 closes it
    assert last.step == 20 and last.action is not None and last.paused and s.finished
    assert not np.array_equal(s.agent.model.W, W), "the budget's last press was learned from"
    after = [s.tick(e) for e in ([RESUME], [Event("feedback", 1.0)], [PAUSE], [])]
    assert [f.step for f in after] == [20] * 4 and all(f.action is None for f in after)
    assert [o.detail for o in after[0].outcomes + after[1].outcomes] == ["time is up", "time is up"]
    assert after[2].outcomes[0].status == "ignored"
    assert s.apply([Event("place_ball", x=1.5, y=1.5)])[0].status == "applied"  # the scene can still be tidied
    assert LiveSession.restore(s.snapshot()).finished
    with pytest.raises(ValueError):
        LiveSession("coach", seed=10, limit_step=0)


def test_a_session_under_the_authors_reading_sees_tiles_acts_greedily_and_drives_at_5_hz():
    from study.robot.readings import configs_of

    config, robot = configs_of("authors", "coach")
    s = LiveSession("coach", seed=12, agent_config=config, robot_config=robot)
    assert s.env.features().shape == (72,) and s.agent.model.W.shape == (5, 72)
    assert (s.env.config.command_period, s.env.config.forward_speed) == (0.2, 0.1)  # the env's tests check what these do
    actions, presses = [], {k: [Event("feedback", -1.0)] for k in range(9, 60, 10)}  # -1s, so that the argmax moves
    for k in range(60):
        frame = s.tick(presses.get(k, ()))
        assert frame.action == int(np.argmax(frame.probs))  # greedy in train mode too
        actions.append(frame.action)
    assert len(set(actions)) > 1
    again = LiveSession("coach", seed=12, agent_config=config, robot_config=robot)
    assert run(again, 60, presses) == actions
