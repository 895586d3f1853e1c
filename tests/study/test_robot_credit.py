"""The credit diagnostic: its journal names the decision COACH really credits, and its shares are sane."""

import json

import numpy as np
import pytest

from server.cli import main
from study.agents.realtime_coach import RealtimeCoach
from study.experiments.robot import RunSettings, train
from study.experiments.robot_credit import JournalTrainer, credit
from study.features import N_FEATURES
from study.trainers.robot import TrainerConfig


class CreditRecordingCoach(RealtimeCoach):
    """Real-time COACH that notes which of its decisions each nonzero feedback was credited to."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.decisions: list = []          # every decision's features, kept alive so ids stay unique
        self.index_of: dict[int, int] = {}
        self.credited: list[int] = []

    def act(self, x, greedy=None):
        a = super().act(x, greedy)
        self.decisions.append(self.history[-1][0])
        self.index_of[id(self.decisions[-1])] = len(self.decisions) - 1
        return a

    def learn(self, feedback=(), now=None):
        if feedback and len(self.history) > self.config.delay:
            self.credited += [self.index_of[id(self.history[0][0])]] * len(feedback)
        super().learn(feedback, now)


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


def test_credit_shares_are_shares_and_reminders_land_on_what_was_judged():
    r = credit("follow", seeds=range(2), seconds=60.0)
    kinds = r["summary"]
    assert {"+1 onset", "-1 onset"} <= set(kinds)
    for s in kinds.values():
        assert s["presses"] > 0
        assert all(0.0 <= s[k] <= 1.0 for k in ("action_matches", "deserved", "trace_deserved"))
    # a reminder judges a motion that has lasted ~2 s, so the credited decision is that motion
    reminders = [s for k, s in kinds.items() if "reminder" in k]
    assert reminders and all(s["action_matches"] >= 0.8 for s in reminders)
    assert 0.0 < r["base_rate"]["+1"] < 1.0 and 0.0 < r["base_rate"]["-1"] < 1.0


def test_journal_needs_the_event_trainer_and_the_command_refuses_bad_input(capsys):
    with pytest.raises(ValueError, match="judge='events'"):
        JournalTrainer(TrainerConfig(judge="now"))
    assert main(["robot", "credit", "--seeds", "0"]) == 2
    assert "--seeds must be 1-1000000, not 0" in capsys.readouterr().err
    assert main(["robot", "credit", "--behavior", "hide", "--seeds", "1", "--seconds", "20", "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["behavior"] for r in out["results"]] == ["hide"]
