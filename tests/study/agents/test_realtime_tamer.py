"""TAMER's delay-weighted aggregate credit and final updates, by hand."""

import numpy as np
import pytest

from study.agents.realtime_tamer import RealtimeTamer, RealtimeTamerConfig, credit


def test_credit_is_the_overlap_with_the_delay_window_over_its_width():
    # feedback at t = 1.0 for a step shown over [0.0, 0.5]: delays 0.5..1.0, overlap [0.5, 0.8]
    assert credit(1.0, 0.0, 0.5) == pytest.approx(0.5)
    assert credit(0.5, 0.4, 0.433) == 0.0            # too soon (< 0.2 s)
    assert credit(2.0, 0.0, 0.033) == 0.0            # too late (> 0.8 s)
    # a 33 ms step fully inside the window gets 0.033 / 0.6
    assert credit(1.0, 0.5, 0.533) == pytest.approx(0.033 / 0.6)
    # the steps of a stream share one feedback's credit: it sums to 1
    steps = np.arange(0, 2.0, 0.033)
    assert sum(credit(1.5, s, s + 0.033) for s in steps) == pytest.approx(1.0)


def agent():
    return RealtimeTamer(2, 3, RealtimeTamerConfig(alpha=0.5, bias_init=0.0), np.random.default_rng(0))


X = np.array([1.0, 0.5])


def test_a_step_is_fitted_once_final_towards_its_credited_label():
    a = agent()
    a._x, a._a = X, 1
    a.learn([], now=0.1)                 # step shown over [0, 0.1]
    a.learn([(0.5, 1.0)], now=0.2)       # delay 0.4..0.5 -> credit 0.1 / 0.6
    assert a.pending[0].label == pytest.approx(1 / 6) and not a.model.W.any()
    a.learn([], now=0.85)                # not final before 0.1 + 0.8
    assert not a.model.W.any()
    a.learn([], now=0.95)
    err = 1 / 6
    np.testing.assert_allclose(a.model.W[1], 0.5 * err * X)
    assert a.model.theta[1] == pytest.approx(0.5 * err)
    assert a.updates == 1 and not a.pending


def test_steps_without_credit_are_not_training_samples():
    a = agent()
    a.model.W[0] = [1.0, 1.0]
    a._x, a._a = X, 0
    a.learn([], now=0.1)
    a.learn([], now=1.0)
    assert a.updates == 0
    np.testing.assert_allclose(a.model.W[0], [1.0, 1.0])


def test_rapid_presses_aggregate_into_a_larger_label():
    a = agent()
    a._x, a._a = X, 2
    a.learn([], now=0.1)
    a.learn([(0.4, 1.0), (0.55, 1.0), (0.7, 1.0)], now=0.2)
    assert a.pending[0].label == pytest.approx((0.1 + 0.1 + 0.1) / 0.6)


@pytest.mark.parametrize("at_pause, fitted", [("discard", 0), ("fit", 1)])
def test_a_pause_drops_steps_whose_credit_window_is_still_open(at_pause, fitted):
    a = RealtimeTamer(2, 3, RealtimeTamerConfig(alpha=0.5, bias_init=0.0, at_pause=at_pause), np.random.default_rng(0))
    a._x, a._a = X, 1
    a.learn([], now=0.1)
    a.learn([(0.5, 1.0)], now=0.2)       # credited 1/6 so far, window open until 0.9
    a.reset_traces()
    assert a.updates == fitted and not a.pending
    assert a.model.W.any() == bool(fitted)
    with pytest.raises(ValueError, match="at_pause"):
        RealtimeTamer(2, 3, RealtimeTamerConfig(at_pause="later"))


def test_greedy_on_the_reward_model():
    a = agent()
    a.model.W[2] = [0.0, 1.0]
    assert a.act(X) == 2


def test_learn_reports_every_decision_credited_and_the_largest_share():
    a = agent()
    for now in (0.1, 0.2, 0.35):
        a.act(X)
        assert a.learn([], now=now) is None
    a.act(X)
    c = a.learn([(0.95, 1.0)], now=0.4)  # delays 0.2..0.8 back from 0.95: steps overlapping [0.15, 0.75]
    assert c.trace is None and c.feedback == 1.0
    # [0.35, 0.4] is the step just closed (0 back); [0.2, 0.35], 1 back, has the largest overlap
    assert c.back == 1
    assert [b for b, _ in c.shares] == [0, 1, 2]
    np.testing.assert_allclose([s for _, s in c.shares], [0.05 / 0.6, 0.15 / 0.6, 0.05 / 0.6])
    np.testing.assert_allclose(c.probs, a.probs(X))
