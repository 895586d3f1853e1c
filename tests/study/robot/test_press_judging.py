"""Quality and advantage of the robot's decisions, the trainers that press by them, and a judged replay."""

import numpy as np
import pytest

from study.live import LiveSession
from study.live.offline_trainer import drive
from study.live.replay import LoggedEvent
from study.robot.press_judging import (
    ModelTrainer,
    ModelTrainerConfig,
    advantage_of,
    credit_lag,
    judge_log,
    quality_of,
)
from study.robot.trainers import TARGETS, target_follow
from study.robot.turtlebot import BACKWARD, FORWARD, NOTHING, ROTATE_CCW, ROTATE_CW
from tests.study.robot.test_trainers import gt


def test_quality_is_the_targets_judgement_of_every_action():
    assert quality_of(target_follow, gt(1.5, 0.0)).tolist() == [1, -1, -1, -1, -1]     # ahead, far: forward only
    near = quality_of(target_follow, gt(0.3, 0.0))                                       # at the ball
    assert near[[FORWARD, NOTHING]].tolist() == [1, 1] and near[BACKWARD] == -1
    assert near[[ROTATE_CW, ROTATE_CCW]].tolist() == [0, 0]                             # turning: anything goes
    assert quality_of(target_follow, {"ball": None, "cylinder": None}).tolist() == [0] * 5
    q = quality_of(target_follow, gt(1.5, 0.4))
    assert advantage_of(q, [0.2] * 5, ROTATE_CCW) == pytest.approx(1 - (1 - 4) / 5)    # right, uniform policy
    assert advantage_of(q, np.eye(5)[ROTATE_CCW], ROTATE_CCW) == 0.0                   # right, and what it does anyway
    assert advantage_of(q, np.eye(5)[ROTATE_CCW], FORWARD) == -2.0


def presses_of(model, probs, action, seconds=20.0):
    trainer = ModelTrainer(ModelTrainerConfig(model=model), np.random.default_rng(1))
    t, dt = 0.0, 0.033
    for _ in range(int(seconds / dt)):
        trainer.watch(gt(1.5, 0.0), action, t, dt, target_follow, probs=probs)
        t += dt
    return [v for _, v in trainer.due(t + 1.0)]


def test_the_advantage_trainer_is_silent_where_the_robot_already_does_right():
    always_forward = np.eye(5)[FORWARD]
    assert presses_of("advantage", always_forward, FORWARD) == []
    quality = presses_of("quality", always_forward, FORWARD)
    assert len(quality) > 20 and quality.count(1.0) > 0.9 * len(quality)
    wrong = presses_of("advantage", always_forward, BACKWARD)                       # a slip: far worse than usual
    assert len(wrong) > 20 and wrong.count(-1.0) > 0.9 * len(wrong)
    uniform = presses_of("advantage", [0.2] * 5, BACKWARD)                          # wrong, but so is most of it
    assert 0 < len(uniform) < len(wrong)


@pytest.mark.parametrize("algorithm", ["coach", "tamer"])
def test_a_judged_replay_follows_the_log_and_credits_every_press(algorithm):
    live = LiveSession(algorithm, seed=7)
    run = drive(live, "follow", 12.0, ModelTrainer(ModelTrainerConfig("quality"), live.trainer_rng),
                np.random.default_rng(8))
    log = [LoggedEvent(o.step, o.event, o.credited_step) for o in run.log]
    judged = judge_log(LiveSession(algorithm, seed=7), log, live.step, TARGETS["follow"], actions=run.actions)
    assert judged.mismatch is None and judged.action.tolist() == run.actions
    assert judged.quality.shape == judged.probs.shape == (live.step, 5)
    assert np.allclose(judged.probs.sum(axis=1), 1.0)
    pressed = [o for o in run.log if o.event.kind == "feedback"]
    assert len(judged.presses) == len(pressed) > 10
    lag = credit_lag(live.agent, live.env.dt)
    for stored, press in zip(pressed, judged.presses):
        assert press.credited_step == stored.credited_step
        if press.credited_step is not None:
            assert press.step - press.credited_step >= lag
            assert judged.creditable[press.credited_step - 1] and judged.train[press.credited_step - 1]
            assert press.probs == pytest.approx(stored.credit.probs)
    bouts = int(judged.last_of_bout.sum())
    assert bouts >= 2 and int((~judged.creditable).sum()) == bouts * lag
    # without the action log the replay checks the credit alone, and judges the same decisions
    again = judge_log(LiveSession(algorithm, seed=7), log, live.step, TARGETS["follow"])
    assert again.mismatch is None and np.array_equal(again.quality, judged.quality)


def test_a_replay_of_another_seed_says_where_it_parts_from_the_log():
    live = LiveSession("coach", seed=7)
    run = drive(live, "follow", 8.0, ModelTrainer(ModelTrainerConfig("quality"), live.trainer_rng),
                np.random.default_rng(8))
    log = [LoggedEvent(o.step, o.event, o.credited_step) for o in run.log]
    judged = judge_log(LiveSession("coach", seed=8), log, live.step, TARGETS["follow"], actions=run.actions)
    assert judged.mismatch is not None
