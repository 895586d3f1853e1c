"""Each update rule of the cliff-world learners against a step worked out by hand."""

import math

import numpy as np
import pytest

from study.agents.coach import Coach
from study.agents.greedy import epsilon_greedy_probs, greedy_probs
from study.agents.qlearning import QLearning
from study.agents.softmax import (
    grad_log_softmax,
    grad_log_softmax_linear,
    sample,
    softmax,
)
from study.agents.tamer import Tamer

R = np.array([0])  # one run


def test_softmax_is_stable_and_sums_to_one():
    p = softmax(np.array([[1000.0, 1000.0, 0.0], [0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(p, [[0.5, 0.5, 0.0], [1 / 3, 1 / 3, 1 / 3]], atol=1e-12)
    e = math.exp(1.0)
    np.testing.assert_allclose(softmax(np.array([1.0, 0.0]), beta=1.0), [e / (e + 1), 1 / (e + 1)])


def test_grad_log_softmax_matches_finite_differences():
    rng = np.random.default_rng(0)
    theta, a, h = rng.normal(size=4), 2, 1e-6
    numeric = [(np.log(softmax(theta + h * np.eye(4)[i])[a]) - np.log(softmax(theta - h * np.eye(4)[i])[a])) / (2 * h)
               for i in range(4)]
    np.testing.assert_allclose(grad_log_softmax(theta, a), numeric, atol=1e-8)
    w, phi = rng.normal(size=(3, 5)), rng.normal(size=5)
    g = grad_log_softmax_linear(w, phi, 1)
    np.testing.assert_allclose(g, np.outer(np.eye(3)[1] - softmax(w @ phi), phi))


def test_sample_follows_the_probabilities():
    rng = np.random.default_rng(1)
    probs = np.tile([0.1, 0.0, 0.6, 0.3], (20000, 1))
    counts = np.bincount(sample(probs, rng), minlength=4) / 20000
    np.testing.assert_allclose(counts, [0.1, 0.0, 0.6, 0.3], atol=0.015)
    assert (sample(np.array([[0.0, 0.0, 1.0, 0.0]] * 50), rng) == 2).all()


def test_greedy_and_epsilon_greedy_share_the_ties():
    np.testing.assert_allclose(greedy_probs(np.array([1.0, 3.0, 3.0, 0.0])), [0, 0.5, 0.5, 0])
    # epsilon 0.2: 0.05 to each action, the remaining 0.8 split by the two maxima
    np.testing.assert_allclose(epsilon_greedy_probs(np.array([1.0, 3.0, 3.0, 0.0]), 0.2), [0.05, 0.45, 0.45, 0.05])


def test_q_learning_step_by_hand():
    q = QLearning(1, 3, 4)
    q.q[0, 1] = [0.0, 2.0, 1.0, 0.0]
    q.q[0, 0, 3] = 0.5
    # Q(0,right) += 0.2 * (1 + 0.99 * max Q(1,.) - 0.5) = 0.5 + 0.2 * (1 + 1.98 - 0.5)
    q.update(R, np.array([0]), np.array([3]), np.array([1.0]), np.array([1]), np.array([False]))
    assert q.q[0, 0, 3] == pytest.approx(0.5 + 0.2 * (1 + 0.99 * 2.0 - 0.5))
    # no bootstrap from the goal: Q(0,up) += 0.2 * (5 - 0)
    q.update(R, np.array([0]), np.array([0]), np.array([5.0]), np.array([1]), np.array([True]))
    assert q.q[0, 0, 0] == pytest.approx(1.0)
    np.testing.assert_allclose(q.probs(R, np.array([0]))[0], [1.0, 0.0, 0.0, 0.0])  # 1.0 > 0.996


def test_q_learning_epsilon_option_explores():
    q = QLearning(1, 2, 4, epsilon=0.1)
    q.q[0, 0, 1] = 1.0
    np.testing.assert_allclose(q.probs(R, np.array([0]))[0], [0.025, 0.925, 0.025, 0.025])


def test_tamer_text_reading_accumulates_feedback():
    t = Tamer(1, 2, 4, reading="text")
    for f in (1.0, 1.0, 0.0, -0.5):
        t.update(R, np.array([1]), np.array([2]), np.array([f]))
    assert t.r_h[0, 1, 2] == pytest.approx(0.2 * 1.5)  # Delta R_H = alpha f, summed


def test_tamer_regression_reading_tracks_the_last_feedback():
    t = Tamer(1, 2, 4, reading="regression")
    t.update(R, np.array([1]), np.array([2]), np.array([1.0]))
    assert t.r_h[0, 1, 2] == pytest.approx(0.2)
    t.update(R, np.array([1]), np.array([2]), np.array([0.0]))  # f = 0 pulls it back
    assert t.r_h[0, 1, 2] == pytest.approx(0.2 - 0.2 * 0.2)
    with pytest.raises(ValueError):
        Tamer(1, 2, 4, reading="both")


def test_tamer_acts_epsilon_greedily():
    t = Tamer(1, 1, 4)
    t.r_h[0, 0] = [0.0, 0.3, 0.1, 0.0]
    np.testing.assert_allclose(t.policy(R)[0, 0], [0.05, 0.85, 0.05, 0.05])


def test_coach_lambda0_step_by_hand():
    c = Coach(1, 2, 4)
    # theta = 0: pi uniform, grad log pi(right) = onehot - 1/4; theta += 0.05 * 2 * grad
    c.update(R, np.array([1]), np.array([3]), np.array([2.0]))
    np.testing.assert_allclose(c.theta[0, 1], 0.05 * 2.0 * np.array([-0.25, -0.25, -0.25, 0.75]))
    assert not c.theta[0, 0].any()
    p = np.exp(c.theta[0, 1]) / np.exp(c.theta[0, 1]).sum()
    np.testing.assert_allclose(c.probs(R, np.array([1]))[0], p)


def test_coach_trace_decays_and_is_cleared_each_episode():
    c = Coach(1, 2, 4, lam=0.9)
    g0 = np.array([0.75, -0.25, -0.25, -0.25])  # grad log pi(up | s0) at theta = 0
    c.update(R, np.array([0]), np.array([0]), np.array([0.0]))  # f = 0: trace only
    assert not c.theta.any()
    np.testing.assert_allclose(c.trace[0, 0], g0)
    c.update(R, np.array([1]), np.array([1]), np.array([1.0]))  # e = 0.9 e + grad(s1, down)
    g1 = np.array([-0.25, 0.75, -0.25, -0.25])
    np.testing.assert_allclose(c.trace[0, 0], 0.9 * g0)
    np.testing.assert_allclose(c.trace[0, 1], g1)
    np.testing.assert_allclose(c.theta[0], 0.05 * np.stack([0.9 * g0, g1]))
    c.start_episode(R)
    assert not c.trace.any()


def test_batched_updates_touch_only_the_runs_given():
    c, q = Coach(3, 2, 4, lam=0.9), QLearning(3, 2, 4)
    runs, s, a, f = np.array([0, 2]), np.array([1, 0]), np.array([2, 3]), np.array([1.0, -1.0])
    c.update(runs, s, a, f)
    q.update(runs, s, a, f, np.array([0, 1]), np.array([False, False]))
    assert not c.theta[1].any() and not q.q[1].any()
    assert c.theta[0, 1, 2] > 0 > c.theta[2, 0, 3]
    assert q.q[0, 1, 2] == pytest.approx(0.2) and q.q[2, 0, 3] == pytest.approx(-0.2)
