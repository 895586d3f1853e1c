"""Offline studies for `coachlab power`: the null case rejects at alpha, power grows with n.

Binomial error: a rejection share estimated from R studies has standard error
sqrt(a (1 - a) / R); the bounds below are 4 standard errors wide.
"""

import math

import numpy as np
import pytest

from analysis.dog.power import rejection_rates
from study.dog.power import intended_along, simulate_studies, split
from study.dog.protocol import Protocol
from study.dog.trainers import model_for

PROTOCOL = Protocol()
MEASURE = ("training", PROTOCOL.final_episode, 0)


def _power(model, participants, reps, seed):
    studies = simulate_studies(PROTOCOL, model, participants, reps, np.random.default_rng(seed), only=MEASURE)
    return rejection_rates(studies.measured(*MEASURE), alpha=0.05)


def _near(share: float, alpha: float, reps: int) -> bool:
    return abs(share - alpha) <= 4 * math.sqrt(alpha * (1 - alpha) / reps)


def test_a_null_crowd_rejects_each_test_at_alpha():
    """Feedback that ignores the move and the past (policy-independent with no task weight) is
    symmetric about 0 and the same in every condition: every planned test is at its null."""
    reps = 2000
    result = _power(model_for("policy-independent", task_weight=0.0), 60, reps, seed=1)
    assert _near(result.kruskal_wallis, 0.05, reps), result
    for condition, share in result.wilcoxon.items():
        assert _near(share, 0.05, reps), (condition, share)
    for pair, share in result.pairwise.items():  # Bonferroni over 3 pairs: alpha / 3 each
        assert _near(share, 0.05 / 3, reps), (pair, share)


def test_the_policy_independent_crowd_shows_no_condition_effect():
    """The measured move is the same in every condition, so without policy dependence the
    between-condition tests reject at alpha even though the feedback is negative."""
    reps = 2000
    result = _power(model_for("policy-independent"), 60, reps, seed=2)
    assert _near(result.kruskal_wallis, 0.05, reps)
    assert all(_near(share, 0.05 / 3, reps) for share in result.pairwise.values()), result.pairwise
    assert result.wilcoxon["steady"] > 0.9  # the move is a bad one: steady's two-sided test sees it


def test_power_grows_with_the_number_of_participants():
    reps = 1000
    sizes = [_power(model_for("policy-dependent"), n, reps, seed=3) for n in (9, 30, 60, 120)]
    se = 4 * math.sqrt(0.25 / reps)
    curves = {"kruskal_wallis": [s.kruskal_wallis for s in sizes]}
    curves |= {c: [s.wilcoxon[c] for s in sizes] for c in sizes[0].wilcoxon}
    curves |= {p: [s.pairwise[p] for s in sizes] for p in sizes[0].pairwise}
    for name, curve in curves.items():
        assert all(b >= a - se for a, b in zip(curve, curve[1:])), (name, curve)
        assert curve[-1] > curve[0] or curve[0] == 1.0, (name, curve)
    assert sizes[0].kruskal_wallis < 0.8 <= sizes[-1].kruskal_wallis


def test_participants_split_evenly_and_only_draws_the_measured_trial():
    assert split(31, ("a", "b", "c")) == {"a": 11, "b": 10, "c": 10}
    model = model_for("policy-dependent")
    whole = simulate_studies(PROTOCOL, model, 6, 3, np.random.default_rng(0))
    assert {c: v.shape for c, v in whole.value.items()} == {
        c: (3, 2, len(PROTOCOL.trials(c))) for c in PROTOCOL.conditions}
    one = simulate_studies(PROTOCOL, model, 6, 3, np.random.default_rng(0), only=MEASURE)
    assert all(v.shape == (3, 2, 1) for v in one.value.values())
    with pytest.raises(ValueError, match="has no trial"):
        one.measured("training", 9, 0)


def test_intended_feedback_follows_the_trial_sequence():
    """The paper's pattern at the measured trial: praise after bad, scolding after good."""
    model = model_for("policy-dependent")
    at = {c: [i for i, t in enumerate(PROTOCOL.trials(c)) if (t.phase, t.episode, t.step) == MEASURE][0]
          for c in PROTOCOL.conditions}
    values = {c: intended_along(PROTOCOL, c, model)[at[c]] for c in PROTOCOL.conditions}
    assert values["improving"] > 0 > values["steady"] > values["degrading"]
