"""Person-like trainers (study.robot.people) on constructed scenes: what they see, how they press, their hands."""

import math
from dataclasses import replace

import numpy as np
import pytest

from study.robot.people import PROFILE_NOTES, PROFILES, TRAINERS, Person, PersonConfig, person, seen_motion
from study.robot.trainers import DITHER, target_follow
from study.robot.turtlebot import BACKWARD, FORWARD, NOTHING, ROTATE_CCW, ROTATE_CW

DT = 0.033
STEADY = PersonConfig(lapse_every=0.0, wrong_sign=0.0, wrong_moment=0.0)  # no slips: every press is judged


def poses(v=0.0, w=0.0, seconds=0.4, shake=0.0):
    """(t, x, y, heading) of a robot driving at v m/s and turning at w rad/s from the origin, facing +x;
    `shake`: a back-and-forth turn of that many radians each decision on top."""
    out, x, y, h = [], 0.0, 0.0, 0.0
    for i in range(int(seconds / DT) + 1):
        out.append((i * DT, x, y, h + (shake if i % 2 else 0.0)))
        x, y, h = x + v * math.cos(h) * DT, y + v * math.sin(h) * DT, h + w * DT
    return out


def test_the_motion_seen_over_a_window_is_read_from_poses_alone():
    assert seen_motion(poses(w=0.5)) == ROTATE_CCW
    assert seen_motion(poses(w=-0.5)) == ROTATE_CW
    assert seen_motion(poses(v=0.2)) == FORWARD
    assert seen_motion(poses(v=-0.2)) == BACKWARD
    assert seen_motion(poses()) == NOTHING
    assert seen_motion(poses(shake=0.1)) == DITHER   # busy, going nowhere
    assert seen_motion(poses(seconds=0.03)) is None  # too short to say


def scene(pose, ball_bearing=0.4, distance=1.5):
    return {"robot": pose, "ball": {"distance": distance, "bearing": ball_bearing, "visible": True, "pos": (1.0, 0.5)},
            "cylinder": None}


def watch(trainer, w, seconds=30.0, action=NOTHING, ball_bearing=0.4):
    """Feed `seconds` of a robot turning at w rad/s (ball to its left), one decision at a time; the presses."""
    t, h = 0.0, 0.0
    for _ in range(int(seconds / DT)):
        trainer.watch(scene((0.0, 0.0, h), ball_bearing), action, t, DT, target_follow)
        t, h = t + DT, h + w * DT
    return trainer.due(t + 5.0)


def test_a_right_motion_is_rewarded_and_a_wrong_one_punished_late_and_at_a_persons_pace():
    right = watch(Person(STEADY, np.random.default_rng(0)), w=0.5)    # ball on the left, turning left
    wrong = watch(Person(STEADY, np.random.default_rng(0)), w=-0.5)   # turning away from it
    assert right and {v for _, v in right} == {1.0}
    assert wrong and {v for _, v in wrong} == {-1.0}
    for presses in (right, wrong):
        times = np.array([t for t, _ in presses])
        assert np.diff(times).min() >= STEADY.min_gap - 1e-9          # at most about two presses a second
        assert len(presses) < 30 / STEADY.min_gap
    # the first press reacts to the first judged moment (window's middle, once 0.75 of a window is seen)
    first_judged = math.ceil(0.75 * STEADY.window / DT) * DT - STEADY.window / 2
    assert STEADY.delay[0] - 1e-6 <= right[0][0] - first_judged <= STEADY.delay[1] + DT


def test_a_person_sees_poses_not_the_sampled_action():
    a = watch(Person(STEADY, np.random.default_rng(3)), w=0.5, action=FORWARD)
    b = watch(Person(STEADY, np.random.default_rng(3)), w=0.5, action=ROTATE_CW)
    assert a == b and a


def test_diminishing_returns_and_the_profiles_balance_of_reward_and_punishment():
    early = watch(Person(STEADY, np.random.default_rng(1)), w=0.5, seconds=10.0)
    late = watch(Person(STEADY, np.random.default_rng(1)), w=0.5, seconds=60.0)
    assert len(late) / 60.0 < len(early) / 10.0                         # fewer +1s once the robot is right

    def plus_share(profile):
        """+1s for a right motion against -1s for a wrong one, each judged fresh (2 s, before returns diminish)."""
        plus = minus = 0
        for seed in range(20):
            for w in (0.5, -0.5):
                p = watch(person(profile, {"lapse_every": 0.0}, np.random.default_rng(seed)), w=w, seconds=2.0)
                plus += sum(v > 0 for _, v in p)
                minus += sum(v < 0 for _, v in p)
        return plus / (plus + minus)
    assert plus_share("rewarder") > 0.55 and plus_share("punisher") < 0.4


def test_slips_and_lapses():
    slips = watch(Person(replace(STEADY, wrong_sign=0.5), np.random.default_rng(0)), w=0.5, seconds=60.0)
    assert {v for _, v in slips} == {1.0, -1.0}                           # some presses with the wrong sign
    never = watch(Person(replace(STEADY, lapse_every=0.5, lapse_seconds=3000.0), np.random.default_rng(0)), w=0.5)
    assert len(never) <= 1                                                # looking away, judging nothing


def test_every_profile_is_documented_and_builds():
    assert set(PROFILES) == set(PROFILE_NOTES) and TRAINERS == ("scripted", *PROFILES)
    for name in PROFILES:
        assert len(PROFILE_NOTES[name]) > 40
        assert isinstance(person(name), Person)
    with pytest.raises(ValueError, match="unknown trainer profile"):
        person("nobody")


def test_the_hands_move_the_ball_after_a_success_through_the_pages_message():
    """At the ball for a second in follow: the person drags the ball somewhere new in view (a place_ball event)."""
    from study.live import LiveSession
    from study.live.offline_trainer import LocalHands

    session = LiveSession("coach", seed=0)
    session.env.reset(seed=0, options={"robot": (0.0, 0.0, 0.0), "ball": (0.35, 0.0), "cylinder": None})
    log = []
    hands = LocalHands(session, log)
    p = Person(STEADY, np.random.default_rng(0))
    for i in range(int(1.2 / DT)):
        p.tend(hands, i * DT, "follow")
    moves = [o.event for o in log if o.event.kind == "place_ball"]
    assert len(moves) == 1
    gt = session.env.ground_truth()
    assert 0.9 - 0.05 <= gt["ball"]["distance"] <= 1.8 + 0.05 and abs(gt["ball"]["bearing"]) <= 0.45 + 1e-6
    p.tend(hands, 2.0, "push-pull")                                        # not a behaviour it moves the ball in
    assert len([o for o in log if o.event.kind == "place_ball"]) == 1
