"""analysis.dog.report: the documented JSON shape, the paper-style markdown, a self-contained page."""

import json
import math

import numpy as np
import pytest

from analysis.dog.report import build_report, findings, to_html, to_json, to_markdown
from analysis.load import Measure, Sample
from analysis.stats import kruskal_wallis, wilcoxon_signed_rank
from tests.analysis.conftest import SEED_STUDY


def _sample(values):
    return Sample(measure=Measure(), values={c: np.asarray(v, dtype=float) for c, v in values.items()},
                  participants={c: tuple(f"{c}{i}" for i in range(len(v))) for c, v in values.items()},
                  alternatives=SEED_STUDY["alternatives"])


def test_json_has_the_documented_shape(seed_like):
    data = to_json(build_report(_sample(seed_like)))
    json.dumps(data, allow_nan=False)  # strict JSON
    assert data["measure"] == {"episode": 3, "step": 0, "phase": "training"}
    assert list(data["conditions"]) == ["improving", "steady", "degrading"]
    for name, c in data["conditions"].items():
        assert {"n", "mean", "median", "sd", "zeros", "wilcoxon"} <= set(c)
        assert {"alternative", "statistic", "z", "pvalue"} <= set(c["wilcoxon"])
        assert c["n"] == len(seed_like[name])
        assert c["mean"] == pytest.approx(np.mean(seed_like[name]))
        assert c["sd"] == pytest.approx(np.std(seed_like[name], ddof=1))
        assert c["zeros"] == seed_like[name].count(0)
    assert [c["wilcoxon"]["alternative"] for c in data["conditions"].values()] == ["greater", "two-sided", "less"]
    # R (see test_stats.py): improving V = 79, p = 0.0095015758043837419 (greater)
    assert data["conditions"]["improving"]["wilcoxon"]["statistic"] == 79
    assert data["conditions"]["improving"]["wilcoxon"]["pvalue"] == pytest.approx(0.0095015758043837419, rel=1e-12)
    assert {"statistic", "df", "pvalue"} <= set(data["kruskal_wallis"]) and data["kruskal_wallis"]["df"] == 2
    # R: kruskal.test(...) H = 16.01930731940919
    assert data["kruskal_wallis"]["statistic"] == pytest.approx(16.01930731940919, rel=1e-12)
    pairs = [(p["a"], p["b"]) for p in data["pairwise"]]
    assert pairs == [("improving", "steady"), ("improving", "degrading"), ("steady", "degrading")]
    for p in data["pairwise"]:
        assert {"a", "b", "statistic", "pvalue", "pvalue_bonferroni"} <= set(p)
        assert p["pvalue_bonferroni"] == pytest.approx(min(1.0, 3 * p["pvalue"]))


def test_alternatives_can_be_overridden(seed_like):
    report = build_report(_sample(seed_like), {"steady": "less"})
    steady = report.conditions[1]
    assert steady.wilcoxon.alternative == "less"
    assert steady.wilcoxon.pvalue == wilcoxon_signed_rank(seed_like["steady"], "less").pvalue


def test_markdown_has_tables_and_seed_style_sentences(seed_like):
    text = to_markdown(build_report(_sample(seed_like)))
    assert "| Condition | n | Mean | Median | S.D. | Zeros | Alternative | V | Z | p |" in text
    assert "| improving | 15 | 15.80 | 24.00 |" in text
    sentences = findings(build_report(_sample(seed_like)))
    assert sentences[0].startswith("The feedback under the improving condition is positive (Mean = 15.8, Median = 24, ")
    assert "one-sided Wilcoxon signed-rank: Z = 2.35, p < .01)" in sentences[0]
    assert "two-sided Wilcoxon signed-rank: Z = -2.79, p < .01)" in sentences[1]
    assert sentences[3].startswith("There was a main effect across the three conditions (H(2) = 16.02, p < .001")
    assert "the feedback under improving was higher than under steady (p < .01)" in sentences[4]
    assert "no evidence that steady and degrading differ (p = .92)" in sentences[4]


OUTCOMES = {  # made so that each kind of finding occurs at alpha = .05
    "up": [20, 25, 30, 35, 40, 45, 15, 22, 28, 33],        # clearly positive
    "down": [-20, -25, -30, -35, -40, -45, -15, -22, -28, -33],
    "unclear": [10, -5, 12, -8, 3, 15, -12, 6, -2, 9],       # mean 2.8, no evidence either way
}


def test_a_direction_is_claimed_only_where_the_test_rejects():
    sample = Sample(measure=Measure(), values={c: np.asarray(v, dtype=float) for c, v in OUTCOMES.items()},
                    participants={c: tuple(map(str, range(10))) for c in OUTCOMES},
                    alternatives={"up": "greater", "down": "two-sided", "unclear": "greater"})
    up, down, unclear, across, pairs = findings(build_report(sample))
    assert up.startswith("The feedback under the up condition is positive (") and "one-sided" in up
    assert down.startswith("The feedback under the down condition is negative (") and "two-sided" in down
    assert unclear.startswith("There is no evidence that the feedback under the unclear condition is positive "
                              "(Mean = 2.8, Median = 4.5, S.D. = 9.2; one-sided Wilcoxon signed-rank: Z = 1.02, p = .15).")
    assert across.startswith("There was a main effect across the three conditions (H(2) = ")
    assert "the feedback under up was higher than under down (p < .001)" in pairs
    assert "the feedback under unclear was higher than under down (p < .001)" in pairs
    # a two-sided test that does not reject, a stricter alpha, a Kruskal-Wallis without an effect
    calm = Sample(measure=Measure(), values={"a": np.asarray(OUTCOMES["unclear"], dtype=float),
                                              "b": np.asarray(OUTCOMES["unclear"][::-1], dtype=float) + 1},
                  participants={"a": ("1",), "b": ("2",)})
    a, b, across, pairs = findings(build_report(calm, alpha=0.01))
    assert a.startswith("There is no evidence that the feedback under the a condition differs from 0 (")
    assert across.startswith("There is no evidence of a difference across the two conditions (H(1) = ")
    assert pairs == ("Pairwise comparisons (Mann-Whitney, Bonferroni-corrected, alpha = .01): "
                     f"no evidence that a and b differ (p = {pairs.split('p = ')[1]}")
    strict = findings(build_report(sample, alpha=1e-9))
    assert strict[0].startswith("There is no evidence that the feedback under the up condition is positive")


def test_not_computable_tests_are_reported_not_raised():
    values = {"improving": [0, 0, 0], "steady": [0, 0], "degrading": [0]}
    report = build_report(_sample(values))
    data = to_json(report)
    json.dumps(data, allow_nan=False)
    assert data["conditions"]["improving"]["wilcoxon"]["pvalue"] is None
    assert data["conditions"]["improving"]["wilcoxon"]["computable"] is False
    assert data["conditions"]["degrading"]["sd"] is None
    assert data["kruskal_wallis"]["pvalue"] is None
    text = to_markdown(report)
    assert "Wilcoxon signed-rank not computable: no non-zero values" in text
    assert "The Kruskal-Wallis test is not computable (all values are tied)." in text


def test_html_is_self_contained_with_the_figure(seed_like):
    page = to_html(build_report(_sample(seed_like)), figure_png=b"\x89PNG fake")
    assert page.startswith("<!doctype html>")
    assert 'src="data:image/png;base64,iVBORyBmYWtl"' in page
    assert '<td class="t">improving</td><td>15</td>' in page
    assert "http" not in page.replace("http-equiv", "")  # nothing fetched from elsewhere


def test_kruskal_in_report_equals_the_stats_function(seed_like):
    report = build_report(_sample(seed_like))
    direct = kruskal_wallis(list(seed_like.values()))
    assert report.kruskal == direct
    assert not math.isnan(report.pairwise[0].pvalue_bonferroni)
