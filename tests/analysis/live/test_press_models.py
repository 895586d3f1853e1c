"""The press models: exact fits, and the reading that made the presses is the reading found.

The decision streams here are simulated without the robot: a person trains a policy that
improves over the session (the share of its weight on the right actions rises from about
0.2 to 0.9), in scenes with one right action, with two right and one wrong (the ball within
reach, for follow) or with no right answer; the action is drawn from the policy, and the
press from the ordered logit of one reading. The robot itself comes in
tests/server/cli/test_report_press_models.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.special import expit

from analysis.live.press_models import Decisions, DecisionStack, fit_all, pooled_test
from analysis.live.press_models_report import (
    build_press_models,
    press_models_json,
    press_models_markdown,
)

ACTIONS = 5
SCENES = {  # quality of each action: one right; two right, one wrong, two neither; anything goes
    "one": np.array([1.0, -1, -1, -1, -1]),
    "near": np.array([1.0, -1, 0, 0, 1]),
    "free": np.zeros(ACTIONS),
}


def stream(rng: np.random.Generator, decisions: int = 1000):
    """A session's decisions: quality of the action taken and the policy's expected quality."""
    learned = expit(np.linspace(-1.5, 2.5, decisions) * rng.uniform(0.6, 1.4))  # weight on the right actions
    kinds = rng.choice(list(SCENES), size=decisions // 50, p=[0.7, 0.2, 0.1]).repeat(50)
    q_all = np.array([SCENES[k] for k in kinds])
    right = q_all > 0
    others = ~right
    probs = np.where(right, learned[:, None] / np.maximum(right.sum(1, keepdims=True), 1),
                     (1 - learned[:, None]) / np.maximum(others.sum(1, keepdims=True), 1))
    probs[~right.any(1)] = 1.0 / ACTIONS
    probs /= probs.sum(1, keepdims=True)
    action = (rng.random(decisions)[:, None] > np.cumsum(probs, 1)).sum(1).clip(0, ACTIONS - 1)
    q = q_all[np.arange(decisions), action]
    e = np.sum(probs * q_all, 1)
    return q, e


def presses(rng, x, w=2.5, cuts=(-4.0, 4.0)):
    """Ordered-logit presses on the index w x."""
    eta = w * x
    u = rng.random(x.size)
    minus = expit(cuts[0] - eta)
    zero_or_less = expit(cuts[1] - eta)
    return np.where(u < minus, -1.0, np.where(u < zero_or_less, 0.0, 1.0))


def crowd(view: str, n: int, seed: int) -> list[Decisions]:
    rng = np.random.default_rng(seed)
    people = []
    for i in range(n):
        q, e = stream(rng)
        x = {"quality": q, "advantage": q - e, "constant": np.zeros_like(q)}[view]
        people.append(Decisions(f"{view}{i}", "coach", presses(rng, x, w=rng.uniform(1.5, 3.5)), q, e))
    return people


def _naive_nll(theta, q, e, y, slope):
    """The ordered logit written out directly: an independent check of the fitted optimum."""
    c1, c2 = theta[0], theta[0] + np.exp(theta[1])
    eta = theta[2] * q if slope else 0.0
    p_minus, p_le0 = expit(c1 - eta), expit(c2 - eta)
    p = np.where(y < 0, p_minus, np.where(y == 0, p_le0 - p_minus, 1 - p_le0))
    return -np.sum(np.log(np.maximum(p, 1e-300)))


def test_the_fits_are_the_maximum_scipy_finds():
    people = crowd("quality", 4, seed=3)
    fits = fit_all(DecisionStack(people))
    for i, person in enumerate(people):
        for model in ("quality", "constant"):
            slope = model == "quality"
            best = min((minimize(_naive_nll, start, args=(person.quality, person.expected, person.press, slope),
                                 method="L-BFGS-B", bounds=[(-40, 40), (np.log(1e-3), np.log(80))]
                                 + ([(0, 50)] if slope else []))
                        for start in ([-3.0, 1.5, 0.0][:2 + slope], [-5.0, 2.5, 2.0][:2 + slope])),
                       key=lambda r: r.fun)
            assert fits[model][i].loglik == pytest.approx(-best.fun, abs=1e-4)
            assert fits[model][i].loglik >= -best.fun - 1e-6


@pytest.mark.parametrize("view, other", [("quality", "advantage"), ("advantage", "quality")])
def test_the_reading_that_made_the_presses_explains_them(view, other):
    people = crowd(view, 8, seed={"quality": 10, "advantage": 11}[view])
    report = build_press_models(people)
    best = [r.best for r in report.people]
    assert best.count(view) >= 7, best
    p = report.pooled
    rho = {"quality": 0.0, "advantage": 1.0}
    assert p.interval[0] <= rho[view] <= p.interval[1]
    assert not p.interval[0] <= rho[other] <= p.interval[1]
    rejected = p.pvalue_quality if other == "quality" else p.pvalue_advantage
    kept = p.pvalue_advantage if other == "quality" else p.pvalue_quality
    assert rejected < 0.001 and kept > 0.01 and p.pvalue_slope < 0.001
    data = press_models_json(report)
    assert data["share_best"][view] >= 7 / 8 and data["pooled_lrt"]["participants"] == 8
    assert f"presses follow the {'quality' if view == 'quality' else 'advantage'}" in press_models_markdown(report)


def test_presses_that_ignore_the_robot_are_best_explained_by_the_floor():
    report = build_press_models(crowd("constant", 8, seed=12))
    assert [r.best for r in report.people].count("constant") >= 6
    assert report.pooled.pvalue_slope > 0.05
    text = press_models_markdown(report)
    assert "the presses follow neither the action's quality nor its advantage" in text
    assert "The evidence is weak: the presses do not follow the action more than a constant rate would." in text


def test_a_greedy_robot_cannot_tell_the_views_apart():
    """A greedy robot's policy is all on the action it takes, so e = q and the advantage is 0: its
    trainer's presses may follow the quality, but the advantage model is the floor plus a weight,
    and the person stays out of the pooled test."""
    rng = np.random.default_rng(4)
    people = []
    for i in range(3):
        q, _ = stream(rng)
        people.append(Decisions(f"greedy{i}", "tamer", presses(rng, q), q, q.copy()))
    report = build_press_models(people)
    for r in report.people:
        assert r.best == "quality"
        assert r.fits["advantage"].aic == pytest.approx(r.fits["constant"].aic + 2, abs=1e-6)
    assert not report.pooled.included.any()
    assert press_models_json(report)["evidence_weak"] is True
    assert "no participant can tell the two readings apart" in press_models_markdown(report)


def test_a_person_without_a_press_fits_and_says_so():
    rng = np.random.default_rng(5)
    q, e = stream(rng, 300)
    quiet = Decisions("quiet", "coach", np.zeros_like(q), q, e)
    busy = crowd("advantage", 1, seed=6)[0]
    stack = DecisionStack([quiet, busy])
    fits = fit_all(stack)
    assert all(np.isfinite(f[0].loglik) for f in fits.values())
    assert fits["quality"][0].loglik == pytest.approx(fits["constant"][0].loglik, abs=1e-3)
    assert not pooled_test(stack, [quiet, busy], fits).included[0]
