"""Each update rule of the cliff-world learners against a step worked out by hand."""

import math

import numpy as np
import pytest

from study.agents import coach, qlearning, tabular, tamer
from study.agents.greedy import epsilon_greedy_probs, greedy_probs
from study.agents.softmax import grad_log_softmax, grad_log_softmax_linear, sample, softmax


def test_softmax_is_stable_and_sums_to_one():
    p = softmax(np.array([[1000.0, 1000.0, 0.0], [0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(p, [[0.5, 0.5, 0.0], [1 / 3, 1 / 3, 1 / 3]], atol=1e-12)
    e = math.exp(1.0)
    np.testing.assert_allclose(softmax(np.array([1.0, 0.0]), beta=1.0), [e / (e + 1), 1 / (e + 1)])
    np.testing.assert_allclose(softmax(np.array([1.0, 0.0]), beta=-2.0), [1 / (1 + e**2), e**2 / (1 + e**2)])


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
    assert sample(np.array([0.0, 1.0]), rng).shape == ()


def test_greedy_and_epsilon_greedy_share_the_ties():
    np.testing.assert_allclose(greedy_probs(np.array([1.0, 3.0, 3.0, 0.0])), [0, 0.5, 0.5, 0])
    # epsilon 0.2: 0.05 to each action, the remaining 0.8 split by the two maxima
    np.testing.assert_allclose(epsilon_greedy_probs(np.array([1.0, 3.0, 3.0, 0.0]), 0.2), [0.05, 0.45, 0.45, 0.05])
    assert epsilon_greedy_probs(np.zeros((2, 3, 4)), 0.0).shape == (2, 3, 4)


def test_q_learning_step_by_hand():
    q = np.zeros((3, 4))
    q[1] = [0.0, 2.0, 1.0, 0.0]
    q[0, 3] = 0.5
    # Q(0,right) += 0.2 * (1 + 0.99 * max Q(1,.) - 0.5)
    qlearning.update(q, 0, 3, 1.0, 1, False, 0.2, 0.99)
    assert q[0, 3] == pytest.approx(0.5 + 0.2 * (1 + 0.99 * 2.0 - 0.5))
    # no bootstrap from the goal: Q(0,up) += 0.2 * (5 - 0)
    qlearning.update(q, 0, 0, 5.0, 1, True, 0.2, 0.99)
    assert q[0, 0] == pytest.approx(1.0)


def test_q_learning_acts_greedily_or_with_the_epsilon_option():
    q = tabular.q_learning(1, 2, 4)
    q.table[0, 0] = [1.0, 0.996, 0.0, 0.0]
    np.testing.assert_allclose(q.probs(0, 0), [1.0, 0.0, 0.0, 0.0])
    q.learn(0, 0, 0, 5.0, 1, True)  # the learner routes to the same rule: 1 + 0.2 * (5 - 1)
    assert q.table[0, 0, 0] == pytest.approx(1.8)
    explorer = tabular.q_learning(1, 2, 4, epsilon=0.1)
    explorer.table[0, 0, 1] = 1.0
    np.testing.assert_allclose(explorer.probs(0, 0), [0.025, 0.925, 0.025, 0.025])


def test_tamer_text_reading_accumulates_feedback():
    t = tabular.tamer(1, 2, 4, reading="text")
    for f in (1.0, 1.0, 0.0, -0.5):
        t.learn(0, 1, 2, f)
    assert t.table[0, 1, 2] == pytest.approx(0.2 * 1.5)  # Delta R_H = alpha f, summed


def test_tamer_regression_reading_tracks_the_last_feedback():
    r_h = np.zeros((2, 4))
    tamer.update(r_h, 1, 2, 1.0, 0.2, True)
    assert r_h[1, 2] == pytest.approx(0.2)
    tamer.update(r_h, 1, 2, 0.0, 0.2, True)  # f = 0 pulls it back
    assert r_h[1, 2] == pytest.approx(0.2 - 0.2 * 0.2)
    with pytest.raises(ValueError, match="unknown TAMER reading 'both'"):
        tabular.tamer(1, 2, 4, reading="both")


def test_tamer_acts_epsilon_greedily():
    t = tabular.tamer(1, 1, 4)
    t.table[0, 0] = [0.0, 0.3, 0.1, 0.0]
    np.testing.assert_allclose(t.policy([0])[0, 0], [0.05, 0.85, 0.05, 0.05])


def test_coach_lambda0_step_by_hand():
    c = tabular.coach(1, 2, 4)
    # theta = 0: pi uniform, grad log pi(right) = onehot - 1/4; theta += 0.05 * 2 * grad
    c.learn(0, 1, 3, 2.0)
    np.testing.assert_allclose(c.table[0, 1], 0.05 * 2.0 * np.array([-0.25, -0.25, -0.25, 0.75]))
    assert not c.table[0, 0].any() and not c.trace.any()
    p = np.exp(c.table[0, 1]) / np.exp(c.table[0, 1]).sum()
    np.testing.assert_allclose(c.probs(0, 1), p)


def test_coach_trace_decays():
    theta, trace = np.zeros((2, 4)), np.zeros((2, 4))
    g0 = np.array([0.75, -0.25, -0.25, -0.25])  # grad log pi(up | s0) at theta = 0
    coach.update(theta, trace, 0, 0, 0.0, 0.05, 0.9, 1.0)  # f = 0: trace only
    assert not theta.any()
    np.testing.assert_allclose(trace[0], g0)
    coach.update(theta, trace, 1, 1, 1.0, 0.05, 0.9, 1.0)  # e = 0.9 e + grad(s1, down)
    g1 = np.array([-0.25, 0.75, -0.25, -0.25])
    np.testing.assert_allclose(trace[0], 0.9 * g0)
    np.testing.assert_allclose(trace[1], g1)
    np.testing.assert_allclose(theta, 0.05 * np.stack([0.9 * g0, g1]))


def test_updates_touch_only_the_run_given():
    c, q = tabular.coach(3, 2, 4, lam=0.9), tabular.q_learning(3, 2, 4)
    for r, s, a, f in ((0, 1, 2, 1.0), (2, 0, 3, -1.0)):
        c.learn(r, s, a, f)
        q.learn(r, s, a, f, s2=1 - s)
    assert not c.table[1].any() and not c.trace[1].any() and not q.table[1].any()
    assert c.table[0, 1, 2] > 0 > c.table[2, 0, 3]
    assert q.table[0, 1, 2] == pytest.approx(0.2) and q.table[2, 0, 3] == pytest.approx(-0.2)
    assert not c.local_update and q.local_update and tabular.coach(1, 2, 4).local_update
