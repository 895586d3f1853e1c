"""The robot study's report: its numbers against R, its JSON shape, what it leaves out, and claims only where a test rejects.

Expected values were printed by R 4.2.2 (Debian r-base-core) with sprintf("%.17g"):

    coach <- c(0.875, 0.5, 0.625, 1, 0.5, 0.75)
    tamer <- c(0.25, 0.5, 0, 0.125, 0.5, 0.375, 0.25)
    wilcox.test(coach, tamer, exact = FALSE, correct = FALSE)   # $statistic (W), $p.value
    trend_coach <- c(-3.2, -1.5, 0.4, -2.8, -0.9, -1.1)
    wilcox.test(trend_coach, mu = 0, exact = FALSE, correct = FALSE)   # $statistic (V), $p.value
    trend_tamer <- c(0.5, -0.2, 1.3, -0.7, 0, 2.1, -1.4)
    wilcox.test(trend_tamer, mu = 0, exact = FALSE, correct = FALSE)
"""

from __future__ import annotations

import json

import pytest

from analysis.robot_study.load import DataError, robot_sample
from analysis.robot_study.report import (
    build_robot_report,
    findings,
    to_html,
    to_json,
    to_markdown,
)

COACH = [0.875, 0.5, 0.625, 1.0, 0.5, 0.75]
TAMER = [0.25, 0.5, 0.0, 0.125, 0.5, 0.375, 0.25]
TREND_COACH = [-3.2, -1.5, 0.4, -2.8, -0.9, -1.1]
TREND_TAMER = [0.5, -0.2, 1.3, -0.7, 0.0, 2.1, -1.4]
R = {"W": 40, "p": 0.0058467956728068043, "V_coach": 1, "p_coach": 0.046399461870904622,
     "V_tamer": 12, "p_tamer": 0.75315236476591452}


def rows(coach=COACH, tamer=TAMER, **extra) -> list[dict]:
    out = []
    for algorithm, scores, trends in (("coach", coach, TREND_COACH), ("tamer", tamer, TREND_TAMER)):
        for i, (score, trend) in enumerate(zip(scores, trends)):
            out.append({"participant_id": f"{algorithm}-{i}", "algorithm": algorithm, "behavior": "follow",
                        "cohort": "live", "status": "completed", "score": score, "feedback_per_minute": 20 + i,
                        "feedback_trend": trend, "double_share": 0.1 * i, "feedback_bins": "[20, 18]", **extra})
    return out


def curves() -> list[dict]:
    return [{"participant_id": f"coach-{i}", "t": t, "success": s}
            for i in range(6) for t, s in ((0.0, 0.0), (15.0, 0.25 * (i % 3)), (30.0, 0.5))]


def test_the_numbers_are_rs():
    report = build_robot_report(robot_sample(rows(), curves()))
    mw = report.mann_whitney
    assert (mw.statistic, mw.pvalue) == (pytest.approx(R["W"], rel=1e-12), pytest.approx(R["p"], rel=1e-12))
    coach, tamer = report.algorithms
    assert coach.trend.statistic == R["V_coach"] and coach.trend.pvalue == pytest.approx(R["p_coach"], rel=1e-12)
    assert tamer.trend.statistic == R["V_tamer"] and tamer.trend.pvalue == pytest.approx(R["p_tamer"], rel=1e-12)
    assert (coach.n, coach.mean, coach.median) == (6, pytest.approx(sum(COACH) / 6), 0.6875)
    # quartiles as R's quantile(c(0, .25, .5, 0, .25, .5), c(.25, .75)) (type 7): 0.0625 0.4375
    assert coach.curve[1] == {"t": 15.0, "n": 6, "median": 0.25, "q1": 0.0625, "q3": 0.4375}
    assert tamer.curve == ()


def test_the_json_has_the_documented_keys_and_null_where_not_computable():
    out = to_json(build_robot_report(robot_sample(rows(), curves())))
    assert out["study"] == "robot" and out["behavior"] == "follow"
    assert set(out["algorithms"]) == {"coach", "tamer"}
    assert {"n", "mean", "median", "sd"} <= set(out["algorithms"]["coach"])
    assert {"a", "b", "statistic", "pvalue"} <= set(out["mann_whitney"]) and out["mann_whitney"]["a"] == "coach"
    assert out["feedback_per_minute"] == {"coach": 22.5, "tamer": 23.0}
    alone = to_json(build_robot_report(robot_sample(rows(tamer=[]), [])))
    assert alone["algorithms"]["tamer"] == {**alone["algorithms"]["tamer"], "n": 0, "mean": None, "median": None, "sd": None}
    assert alone["mann_whitney"]["statistic"] is None and alone["mann_whitney"]["pvalue"] is None
    assert alone["feedback_per_minute"]["tamer"] is None
    json.dumps(alone, allow_nan=False)  # no NaN in the JSON


def test_a_direction_is_claimed_only_where_the_test_rejects():
    said = findings(build_robot_report(robot_sample(rows(), curves())))
    assert said[0].startswith("Robots trained with COACH scored higher on the test than those trained with TAMER")
    assert said[1].startswith("Under COACH, people gave less and less feedback as training went on")
    assert said[2].startswith("Under TAMER, there is no evidence that people's feedback rate changed")
    same = findings(build_robot_report(robot_sample(rows(coach=TAMER[:6]), [])))
    assert same[0].startswith("There is no evidence that the test scores of COACH's and TAMER's robots differ")
    tied = findings(build_robot_report(robot_sample(rows(coach=[0.5] * 6, tamer=[0.5] * 7), [])))
    assert tied[0] == "COACH and TAMER cannot be compared (all values are tied)."
    md, page = to_markdown(build_robot_report(robot_sample(rows(), []))), to_html(build_robot_report(robot_sample(rows(), [])))
    assert "| COACH | 6 |" in md and "## Findings" in md and "<h2>Findings</h2>" in page


def test_only_one_cohort_and_the_completed_are_kept_and_the_rest_counted():
    data = rows() + [{**rows()[0], "participant_id": "pilot-1", "cohort": "pilot"},
                     {**rows()[0], "participant_id": "synth-1", "cohort": "synthetic"},
                     {**rows()[0], "participant_id": "left-1", "status": "active"},
                     {**rows()[0], "participant_id": "unscored", "score": ""}]
    sample = robot_sample(data, [])
    assert len(sample.participants) == 13 and sample.excluded == 1
    assert sample.left_out == {"pilot": 1, "synthetic": 1}
    assert len(robot_sample(data, [], cohort=None, keep_status=None).participants) == 16


@pytest.mark.parametrize("data, reason", [
    ([{"participant_id": "x"}], "robot_participants.csv: missing column 'algorithm'"),
    (rows(score=1.5), "score 1.5 is not a share between 0 and 1"),
    (rows(score="most"), "score 'most' is not a number"),
    (rows() + [{**rows()[0], "participant_id": "p", "behavior": "push-pull"}], "several behaviours (follow, push-pull)"),
])
def test_unreadable_rows_are_one_line_errors(data, reason):
    with pytest.raises(DataError) as refused:
        robot_sample(data, [])
    assert reason in str(refused.value)


def test_missing_training_curves_are_counted_not_hidden():
    """curves() has every COACH participant's curve and no TAMER participant's."""
    lines = findings(build_robot_report(robot_sample(rows(), curves())))
    assert lines[-1].startswith(f"Training curves are missing for TAMER {len(TAMER)} of {len(TAMER)} participants")
    assert not any("COACH 0" in line for line in lines)
    everyone = curves() + [{"participant_id": f"tamer-{i}", "t": 0.0, "success": 0.0} for i in range(len(TAMER))]
    assert not any("missing" in line for line in findings(build_robot_report(robot_sample(rows(), everyone))))
