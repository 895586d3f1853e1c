"""The scripted robot trainer: late, partial, diminishing, and right about the scene."""

from dataclasses import replace

import numpy as np

from study.robot.trainers import (
    Trainer,
    TrainerConfig,
    target_approach_turn,
    target_follow,
    target_hide,
    target_push_pull,
)
from study.robot.turtlebot import BACKWARD, FORWARD, NOTHING, ROTATE_CCW, ROTATE_CW

LOOKS = TrainerConfig(judge="now")  # the trainer that looks at random moments


def gt(distance, bearing, visible=True, obj="ball"):
    o = {"distance": distance, "bearing": bearing, "visible": visible, "pos": (0, 0)}
    return {"ball": o if obj == "ball" else None, "cylinder": o if obj == "cylinder" else None}


def test_targets_follow_the_seed_behaviours():
    assert target_follow(gt(1.5, 0.0))[0] == {FORWARD}
    assert target_follow(gt(1.5, 0.4))[0] == {ROTATE_CCW}      # ball to the left: turn towards it
    assert target_follow(gt(1.5, -0.4))[0] == {ROTATE_CW}
    assert target_push_pull(gt(1.5, 0.0))[0] == {FORWARD}      # far: go to it
    assert target_push_pull(gt(0.4, 0.0))[0] == {BACKWARD}     # near: back away
    assert target_hide(gt(0.5, 0.0))[0] == {BACKWARD}
    assert target_hide(gt(1.5, 0.3))[0] == {ROTATE_CW}         # far: turn away from it
    assert target_hide(gt(1.5, 0.3, visible=False)) == ({NOTHING}, {FORWARD, ROTATE_CW, ROTATE_CCW})  # stay hidden
    assert target_approach_turn(gt(0.5, 0.0, obj="cylinder"))[0] == {ROTATE_CCW}
    assert target_approach_turn(gt(1.5, 0.0, obj="cylinder"))[0] == {FORWARD}
    # one turning direction: towards a far object on the left, the long way round for one on the right
    assert target_approach_turn(gt(1.5, 0.4, obj="cylinder"))[0] == {ROTATE_CCW}
    assert target_approach_turn(gt(1.5, -0.4, obj="cylinder"))[0] == {ROTATE_CCW}


def run(trainer, action, seconds=60.0, target=target_follow, scene=None):
    scene = scene or gt(1.5, 0.0)
    t, dt = 0.0, 0.033
    for _ in range(int(seconds / dt)):
        trainer.watch(scene, action, t, dt, target)
        t += dt
    return trainer.due(t + 1.0)


def test_presses_are_late_partial_and_signed_by_the_action():
    tr = Trainer(LOOKS, np.random.default_rng(0))
    presses = run(tr, FORWARD)
    assert presses and all(v == 1.0 for _, v in presses)
    assert len(presses) < 60 * 4                               # far fewer than one per decision
    times = np.array([t for t, _ in presses])
    assert np.diff(times).min() >= 0.15 - 1e-9                 # human press rate
    tr2 = Trainer(LOOKS, np.random.default_rng(0))
    assert all(v == -1.0 for _, v in run(tr2, BACKWARD))


def test_reaction_delay_is_within_02_to_08_s():
    tr = Trainer(LOOKS, np.random.default_rng(1))
    for k in range(200):
        tr.react(float(k), 1.0)
    delays = np.array([t for t, _ in tr.queue]) - np.arange(200)
    assert delays.min() >= 0.2 and delays.max() <= 0.8 and delays.std() > 0.1


def test_diminishing_returns_fewer_rewards_once_the_behaviour_is_right():
    tr = Trainer(LOOKS, np.random.default_rng(2))
    early = run(tr, FORWARD, seconds=5.0)
    late = run(tr, FORWARD, seconds=30.0)
    assert len(early) / 5.0 > 2 * len(late) / 30.0


def test_neutral_actions_get_nothing():
    tr = Trainer(LOOKS, np.random.default_rng(3))
    assert run(tr, FORWARD, target=target_push_pull, scene=gt(0.75, 0.0)) == []  # the in-between band


def test_judge_seen_counts_a_turn_by_the_situation_it_was_done_in():
    """The ball was off to the left while the robot turned, then centred: "seen" calls the turn right, "now" wrong."""
    values = {}
    for judge in ("seen", "now"):
        tr = Trainer(TrainerConfig(judge=judge, looks_per_second=1e9, p_negative=1.0, p_positive_floor=1.0), np.random.default_rng(4))
        t, dt = 0.0, 0.033
        for k in range(12):  # 11 turning decisions with the ball on the left, then one with it centred
            scene = gt(1.5, 0.4) if k < 11 else gt(1.5, 0.0)
            tr.watch(scene, ROTATE_CCW, t, dt, target_follow)
            t += dt
        values[judge] = tr.queue[-1][1]
    assert values == {"seen": 1.0, "now": -1.0}


FIRST_EVENTS = TrainerConfig(dithering="ignored", wrong_reminder_seconds=2.0)  # the first event trainer


def test_judge_events_presses_when_the_visible_motion_changes_and_the_first_ignored_shaking():
    tr = Trainer(replace(FIRST_EVENTS, p_positive_floor=1.0), np.random.default_rng(5))  # always +1 when right
    t, dt, scene = 0.0, 0.033, gt(1.5, 0.4)          # ball to the left: turning left is right
    for action in [ROTATE_CW, ROTATE_CCW] * 45:       # 3 s of shaking in place: nothing clear to see
        tr.watch(scene, action, t, dt, target_follow)
        t += dt
    assert tr.queue == []
    start = t
    for _ in range(int(5.0 / dt)):                    # then 5 s of turning left
        tr.watch(scene, ROTATE_CCW, t, dt, target_follow)
        t += dt
    presses = tr.due(t + 1.0)
    assert all(v == 1.0 for _, v in presses)
    # the first press follows the change within the smoothing time plus the reaction delay,
    # then a reminder every 1.4-2.6 s: 5 s of turning give 2-4 presses, not one per look
    assert start < presses[0][0] < start + 0.5 + 0.8 and 2 <= len(presses) <= 4


def watch_for(tr, actions, seconds, scene, target=target_follow, t=0.0, motion=None):
    """Feed `actions` (cycled) for `seconds`; returns the end time."""
    dt = 0.033
    for k in range(int(round(seconds / dt))):
        a = actions[k % len(actions)]
        tr.watch(scene, a, t, dt, target, motion=None if motion is None else motion[k % len(motion)])
        t += dt
    return t


def test_shaking_and_fast_limit_cycles_are_punished_where_there_is_a_right_answer():
    scene = gt(1.8, 0.25)                     # the ball 0.25 rad left: turning left is right
    for cycle in ([ROTATE_CW, ROTATE_CCW], [FORWARD, BACKWARD], [FORWARD, FORWARD, BACKWARD, BACKWARD]):
        tr = Trainer(TrainerConfig(p_negative=1.0), np.random.default_rng(6))
        t = watch_for(tr, cycle, 6.0, scene)
        presses = tr.due(t + 1.0)
        # judged at the onset, then every 0.35-0.65 s while it lasts: 10-18 -1s in 6 s, no +1
        assert [v for _, v in presses] == [-1.0] * len(presses) and 9 <= len(presses) <= 18, (cycle, len(presses))
        first = Trainer(replace(FIRST_EVENTS, p_negative=1.0), np.random.default_rng(6))
        assert first.due(watch_for(first, cycle, 6.0, scene) + 1.0) == []
    tr = Trainer(TrainerConfig(p_negative=1.0), np.random.default_rng(6))  # no right answer: anything goes
    assert tr.due(watch_for(tr, [FORWARD, BACKWARD], 6.0, gt(0.75, 0.0), target_push_pull) + 1.0) == []


def test_a_lasting_wrong_motion_draws_a_no_every_half_second_a_right_one_a_yes_every_two():
    scene = gt(1.5, 0.0)                      # ball dead ahead: forward is right, backward wrong
    counts = {}
    for action in (FORWARD, BACKWARD):
        tr = Trainer(TrainerConfig(p_negative=1.0, p_positive_floor=1.0, perf_horizon=3600.0), np.random.default_rng(7))
        counts[action] = len(tr.due(watch_for(tr, [action], 20.0, scene) + 1.0))
    assert 8 <= counts[FORWARD] <= 16          # the onset, then every 1.4-2.6 s
    assert 30 <= counts[BACKWARD] <= 60        # the onset, then every 0.35-0.65 s
    first = Trainer(replace(FIRST_EVENTS, p_negative=1.0), np.random.default_rng(7))
    assert len(first.due(watch_for(first, [BACKWARD], 20.0, scene) + 1.0)) <= 16


def test_the_trainer_judges_what_the_motors_do_and_counts_the_decision():
    """With a command period the robot may keep driving forward while deciding to back off: that is what is seen."""
    tr = Trainer(TrainerConfig(p_negative=1.0, p_positive_floor=1.0), np.random.default_rng(8))
    scene = gt(1.5, 0.0)
    right = tr.watch(scene, BACKWARD, 0.0, 0.033, target_follow, motion=FORWARD)
    watch_for(tr, [BACKWARD], 1.0, scene, t=0.033, motion=[FORWARD])
    assert right is False                       # the learning curve counts the decision
    assert {v for _, v in tr.due(10.0)} == {1.0}   # the presses are for the forward motion seen
