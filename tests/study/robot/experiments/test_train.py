"""Short real training runs with the scripted trainer: the learners pick up ball following."""

import numpy as np
import pytest

from study.robot.experiments.train import RunSettings, train
from study.robot.experiments.unlearning import unlearning
from study.robot.turtlebot import FORWARD, ROTATE_CCW, ROTATE_CW, TurtleBotEnv

SCENES = [((1.5, 0.0), FORWARD), ((1.2 * np.cos(0.4), 1.2 * np.sin(0.4)), ROTATE_CCW),
          ((1.2 * np.cos(0.4), -1.2 * np.sin(0.4)), ROTATE_CW)]


def greedy_choices(agent):
    env = TurtleBotEnv()
    out = []
    for ball, _ in SCENES:
        env.reset(seed=0, options={"robot": (0.0, 0.0, 0.0), "ball": ball, "cylinder": None})
        out.append(agent.act(env.features(), greedy=True))
    return out


# The first event trainer (dithering not judged, a reminder every 2 s), as docs/results.md's first
# tables: the seeds below were chosen under it.
FIRST_TRAINER = {"dithering": "ignored", "wrong_reminder_seconds": 2.0}


@pytest.mark.slow
# Chosen seeds, not typical ones: runs whose greedy policy picked up approach and turning. A
# regression test that a run *can* learn this; how often runs do is docs/results.md's table.
@pytest.mark.parametrize("algorithm,seeds", [("coach", (0, 1)), ("tamer", (0,))])
def test_two_minutes_of_follow_training_teach_approach_and_turning(algorithm, seeds):
    right = 0
    for seed in seeds:
        r = train(RunSettings(behavior="follow", algorithm=algorithm, seed=seed, trainer=FIRST_TRAINER))
        assert r.feedback["+1"] > 10 and r.feedback["-1"] > 10
        right += sum(c == want for c, (_, want) in zip(greedy_choices(r.agent), SCENES))
    # untrained, the greedy choice is one fixed action: at most 1 of 3 scenes right
    assert right >= 2 * len(seeds) + 1


@pytest.mark.slow
def test_curriculum_runs_each_behaviour_and_logs_a_curve():
    for behavior in ("push-pull", "hide", "alternate", "cylinder"):
        r = train(RunSettings(behavior=behavior, algorithm="coach", seconds=12.0, seed=1, curve_every=4.0))
        assert [c["t"] for c in r.curve] == [4.0, 8.0, 12.0]
        assert sum(r.feedback.values()) > 0


@pytest.mark.slow
def test_unlearning_coach_keeps_staying_after_a_single_reward():
    r = unlearning("coach", seed=0)
    assert r["single_reward_given"]
    assert r["before"] == "nothing" and r["after"] == "nothing" and not r["unlearned"]


@pytest.mark.slow
def test_unlearning_one_reward_for_staying_lowers_tamers_stay_estimate_and_raises_coachs():
    tamer, coach = unlearning("tamer", seed=0), unlearning("coach", seed=0)
    assert tamer["single_reward_given"] and coach["single_reward_given"]
    assert tamer["before"] == "nothing" and tamer["stay_margin"]["before"] > 0
    # the +1's label (one press spread over 0.6 s) is below what TAMER predicted for staying
    assert tamer["stay_margin"]["after"] < tamer["stay_margin"]["before"] / 2
    assert coach["stay_margin"]["after"] > coach["stay_margin"]["before"]


@pytest.mark.slow
def test_unlearning_over_ten_seeds_the_reward_always_weakens_tamers_stay_and_sometimes_flips_it():
    runs = [unlearning("tamer", seed=s) for s in range(10)]
    rewarded = [r for r in runs if r["single_reward_given"]]
    assert len(rewarded) >= 8
    assert all(r["stay_margin"]["after"] < r["stay_margin"]["before"] for r in rewarded)
    assert any(r["unlearned"] and r["after"] == "forward" for r in rewarded)
