"""What a participant's presses say: counts, rate, double presses and the tapering trend, on hand-made logs."""

from __future__ import annotations

import pytest

from study.robot_study.measures import summarize

DT = 0.033
MINUTE = 1819  # decisions in 60.027 s
TWO_MINUTES = 3637


def test_counts_rate_and_double_presses():
    presses = [(10, 1), (15, 1),            # a double press: 0.17 s apart, same value
               (100, -1),                   # alone
               (2000, 4), (2005, 4), (2010, 4),  # three in a row count as one double gesture
               (3000, 1), (3030, 1),        # 0.99 s apart: two single presses
               (5000, 1)]                   # after the budget: not counted
    s = summarize(presses, dt=DT, limit_step=TWO_MINUTES)
    assert (s.plus1, s.plus4, s.minus1, s.total) == (4, 3, 1, 8)
    assert s.per_minute == pytest.approx(8 / (TWO_MINUTES * DT) * 60)
    assert s.double_share == pytest.approx(2 / 5)
    assert len(s.bins) == 8 and sum(b * (TWO_MINUTES * DT / 8) / 60 for b in s.bins) == pytest.approx(8)


def test_a_person_who_tapers_has_a_negative_trend_and_a_steady_one_none():
    early = [(k, 1) for k in range(0, 450, 15)]          # 30 presses in the first 15 s, then nothing
    tapering = summarize(early, dt=DT, limit_step=MINUTE)
    assert tapering.bins[0] > 0 and tapering.bins[1:] == (0.0, 0.0, 0.0) and tapering.trend < 0
    steady = summarize([(k, 1) for k in range(0, MINUTE, 30)], dt=DT, limit_step=MINUTE)
    assert abs(steady.trend) < 0.1 * steady.per_minute  # one press of 61 falls on a bin edge
    growing = summarize([(k, -1) for k in range(1400, MINUTE, 10)], dt=DT, limit_step=MINUTE)
    assert growing.trend > 0


def test_no_presses_give_a_zero_rate_and_no_double_share():
    s = summarize([], dt=DT, limit_step=MINUTE)
    assert (s.total, s.per_minute, s.double_share) == (0, 0.0, None) and s.trend == 0.0
    short = summarize([(3, 1)], dt=DT, limit_step=200)  # 6.6 s: one bin, no trend
    assert len(short.bins) == 1 and short.trend is None
