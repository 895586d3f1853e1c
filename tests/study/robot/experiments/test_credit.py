"""The credit diagnostic: its journal names the decision COACH really credits, and its shares are sane."""

import json

import numpy as np
import pytest

from server.cli import main
from study.agents.realtime_coach import RealtimeCoach
from study.robot.experiments.credit import (
    JournalTrainer,
    credit,
    score_press,
    situation_rates,
)
from study.robot.experiments.train import RunSettings, train
from study.robot.features import N_FEATURES
from study.robot.trainers import TrainerConfig
from study.robot.turtlebot import BACKWARD, FORWARD


class CreditRecordingCoach(RealtimeCoach):
    """Real-time COACH that notes which of its decisions each nonzero feedback was credited to."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.decisions: list = []          # every decision's features, kept alive so ids stay unique
        self.index_of: dict[int, int] = {}
        self.credited: list[int] = []

    def act(self, x, greedy=None, probs=None):
        a = super().act(x, greedy, probs)
        self.decisions.append(self.history[-1][0])
        self.index_of[id(self.decisions[-1])] = len(self.decisions) - 1
        return a

    def learn(self, presses, now):
        if presses and len(self.history) > self.config.delay:
            self.credited += [self.index_of[id(self.history[0][0])]] * len(presses)
        return super().learn(presses, now)


@pytest.mark.slow
def test_the_journal_credits_the_decision_realtime_coach_updates():
    agent = CreditRecordingCoach(N_FEATURES, rng=np.random.default_rng(3))
    r = train(RunSettings(behavior="push-pull", seed=3, seconds=30.0), agent=agent, trainer_class=JournalTrainer)
    journal = r.trainer
    assert len(journal.steps) == len(agent.index_of) == len(agent.decisions)  # one journal entry per decision
    credited = [p["landed_after"] - agent.config.delay for p in journal.presses
                if p["landed_after"] - agent.config.delay >= p["bout_start"]]
    assert len(credited) > 20
    assert credited == agent.credited  # push-pull has no +4, so every landed press is a +1 or -1
    assert len(journal.presses) == r.feedback["+1"] + r.feedback["-1"]


def test_score_press_on_a_hand_built_journal():
    R, W = frozenset({FORWARD}), frozenset({BACKWARD})
    steps = [(FORWARD, R, W), (FORWARD, R, W), (BACKWARD, R, W), (FORWARD, R, W), (BACKWARD, R, W),
             (FORWARD, frozenset(), frozenset())]
    plus = {"value": 1.0, "seen": BACKWARD, "landed_after": 4, "bout_start": 0}
    s = score_press(steps, plus, d=2, lam=0.5)   # credits decision 2 (BACKWARD), then 1 and 0 (FORWARD)
    assert s["action_matches"] and not s["deserved"]
    assert s["trace_deserved"] == pytest.approx((0.5 + 0.25) / 1.75)
    s = score_press(steps, plus | {"value": -1.0}, d=2, lam=0.5)
    assert s["deserved"] and s["trace_deserved"] == pytest.approx(1 / 1.75)
    assert score_press(steps, plus | {"landed_after": 1}, d=2, lam=0.5) is None    # nothing d back yet
    assert score_press(steps, plus | {"bout_start": 3}, d=2, lam=0.5) is None      # d back is before the pause
    assert score_press(steps, plus | {"landed_after": 7}, d=2, lam=0.5) is None    # "anything goes" there
    assert situation_rates(steps) == {R: (3 / 5, 2 / 5)}


@pytest.mark.slow
def test_reminders_land_on_the_motion_judged_and_onsets_less_often():
    """docs/results.md's reading of `coachlab robot credit` (the first event trainer's table), on two seeds."""
    first_trainer = {"dithering": "ignored", "wrong_reminder_seconds": 2.0}
    kinds = credit("follow", seeds=range(2), seconds=60.0, trainer_config=first_trainer)["summary"]
    assert {"+1 onset", "-1 onset", "-1 reminder"} <= set(kinds)
    assert kinds["-1 reminder"]["action_matches"] >= 0.8
    assert kinds["-1 onset"]["action_matches"] < kinds["-1 reminder"]["action_matches"]


@pytest.mark.slow
def test_journal_needs_the_event_trainer_and_the_command_refuses_bad_input(capsys):
    with pytest.raises(ValueError, match="judge='events'"):
        JournalTrainer(TrainerConfig(judge="now"))
    assert main(["robot", "credit", "--seeds", "0"]) == 2
    assert "--seeds must be 1-1000000, not 0" in capsys.readouterr().err
    assert main(["robot", "credit", "--behavior", "hide", "--seeds", "1", "--seconds", "20", "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["behavior"] for r in out["results"]] == ["hide"]
