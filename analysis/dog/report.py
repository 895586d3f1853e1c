"""The paper's analysis of the dog study as one object, and its three renderings.

`build_report` runs every test on a `Sample`, for any number of conditions (pairwise
tests over every pair); `to_json`, `to_markdown` and `to_html` only format. The
markdown ends with one sentence per finding in the paper's wording ("... positive
(Mean = 9.8, Median = 24, S.D. = 22.2; one-sided Wilcoxon signed-rank: Z = 1.71,
p < .05)"), and a direction is stated only where the test rejects at `alpha`;
otherwise the sentence says there is no evidence of one, with the numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations
from typing import Any, Mapping

import numpy as np

from analysis.load import Sample
from analysis.render import (
    Table,
    alpha_text,
    fixed,
    html_page,
    json_number,
    markdown_page,
    p_table,
    p_text,
    rejects,
    short,
)
from analysis.stats import (
    ALPHA,
    KruskalResult,
    MannWhitneyResult,
    WilcoxonResult,
    bonferroni,
    kruskal_wallis,
    mann_whitney,
    wilcoxon_signed_rank,
)

NUMBERS = {2: "two", 3: "three", 4: "four", 5: "five", 6: "six"}


@dataclass(frozen=True)
class ConditionSummary:
    """Descriptives and the signed-rank test of one condition's measure."""

    name: str
    n: int
    mean: float
    median: float
    sd: float
    """Sample standard deviation (n - 1); NaN for one participant."""
    zeros: int
    wilcoxon: WilcoxonResult


@dataclass(frozen=True)
class PairResult:
    """The Mann-Whitney test of one pair of conditions, with its Bonferroni-adjusted p."""

    a: str
    b: str
    test: MannWhitneyResult
    pvalue_bonferroni: float


@dataclass(frozen=True)
class Report:
    """Every number of the paper's analysis; the renderings only format it."""

    sample: Sample
    conditions: tuple[ConditionSummary, ...]
    kruskal: KruskalResult
    pairwise: tuple[PairResult, ...]
    alpha: float = ALPHA
    """The level at which a test's direction is claimed."""


def build_report(sample: Sample, alternatives: Mapping[str, str] | None = None, alpha: float = ALPHA) -> Report:
    """Descriptives, a signed-rank test per condition (the study's planned alternatives unless
    overridden), Kruskal-Wallis and Mann-Whitney over every pair, in the study's order."""
    alt = {**sample.alternatives, **(alternatives or {})}
    summaries = []
    for name in sample.conditions:
        x = sample.values[name]
        summaries.append(ConditionSummary(
            name=name, n=int(x.size), mean=float(np.mean(x)), median=float(np.median(x)),
            sd=float(np.std(x, ddof=1)) if x.size > 1 else math.nan,
            zeros=int(np.sum(x == 0)), wilcoxon=wilcoxon_signed_rank(x, alt.get(name, "two-sided"))))
    kruskal = kruskal_wallis([sample.values[c] for c in sample.conditions])
    pairs = list(combinations(sample.conditions, 2))
    tests = [mann_whitney(sample.values[a], sample.values[b]) for a, b in pairs]
    adjusted = bonferroni([t.pvalue for t in tests])
    pairwise = tuple(PairResult(a, b, t, p) for (a, b), t, p in zip(pairs, tests, adjusted))
    return Report(sample, tuple(summaries), kruskal, pairwise, alpha)


def to_json(report: Report) -> dict[str, Any]:
    """The documented shape (docs/report.md); extra keys are additive."""
    m = report.sample.measure
    conditions = {}
    for c in report.conditions:
        w = c.wilcoxon
        conditions[c.name] = {
            "n": c.n, "mean": json_number(c.mean), "median": json_number(c.median), "sd": json_number(c.sd),
            "zeros": c.zeros,
            "wilcoxon": {"alternative": w.alternative, "statistic": json_number(w.statistic),
                         "z": json_number(w.z), "pvalue": json_number(w.pvalue), "n": w.n,
                         "computable": w.computable, "method": w.method},
        }
    k = report.kruskal
    return {
        "measure": {"episode": m.episode, "step": m.step, "phase": m.phase},
        "alpha": report.alpha,
        "participants": {"status": report.sample.status, "excluded": report.sample.excluded,
                         "n": sum(c.n for c in report.conditions), "cohort": report.sample.cohort,
                         "left_out": dict(report.sample.left_out)},
        "conditions": conditions,
        "kruskal_wallis": {"statistic": json_number(k.statistic), "df": k.df, "pvalue": json_number(k.pvalue),
                           "computable": k.computable, "method": k.method},
        "pairwise": [{"a": p.a, "b": p.b, "statistic": json_number(p.test.statistic), "z": json_number(p.test.z),
                      "pvalue": json_number(p.test.pvalue), "pvalue_bonferroni": json_number(p.pvalue_bonferroni),
                      "computable": p.test.computable} for p in report.pairwise],
    }


def _condition_finding(c: ConditionSummary, alpha: float) -> str:
    w = c.wilcoxon
    numbers = f"Mean = {short(c.mean)}, Median = {short(c.median)}, S.D. = {short(c.sd)}"
    if not w.computable:
        return f"The feedback under the {c.name} condition cannot be tested against 0 ({numbers}; Wilcoxon signed-rank not computable: {w.reason})."
    sided = "two-sided" if w.alternative == "two-sided" else "one-sided"
    test = f"{sided} Wilcoxon signed-rank: Z = {w.z:.2f}, {p_text(w.pvalue)}"
    if rejects(w.pvalue, alpha):
        sign = {"greater": "positive", "less": "negative"}.get(w.alternative, "positive" if w.z > 0 else "negative")
        return f"The feedback under the {c.name} condition is {sign} ({numbers}; {test})."
    claim = {"greater": "is positive", "less": "is negative"}.get(w.alternative, "differs from 0")
    return f"There is no evidence that the feedback under the {c.name} condition {claim} ({numbers}; {test})."


def _pair_finding(p: PairResult, alpha: float) -> str:
    if not p.test.computable:
        return f"{p.a} and {p.b} cannot be compared ({p.test.reason})"
    if rejects(p.pvalue_bonferroni, alpha):
        higher, lower = (p.a, p.b) if p.test.z > 0 else (p.b, p.a)
        return f"the feedback under {higher} was higher than under {lower} ({p_text(p.pvalue_bonferroni)})"
    return f"no evidence that {p.a} and {p.b} differ ({p_text(p.pvalue_bonferroni)})"


def findings(report: Report) -> list[str]:
    """One sentence per finding, in the paper's style; directions only where a test rejects at alpha."""
    alpha = report.alpha
    lines = [_condition_finding(c, alpha) for c in report.conditions]
    k = report.kruskal
    count = NUMBERS.get(len(report.conditions), str(len(report.conditions)))
    if not k.computable:
        lines.append(f"The Kruskal-Wallis test is not computable ({k.reason}).")
    else:
        numbers = f"H({k.df}) = {k.statistic:.2f}, {p_text(k.pvalue)}, Kruskal-Wallis test"
        lines.append(f"There was a main effect across the {count} conditions ({numbers})." if rejects(k.pvalue, alpha)
                     else f"There is no evidence of a difference across the {count} conditions ({numbers}).")
    lines.append(f"Pairwise comparisons (Mann-Whitney, Bonferroni-corrected, alpha = {alpha_text(alpha)}): "
                 + "; ".join(_pair_finding(p, alpha) for p in report.pairwise) + ".")
    return lines


def tables(report: Report) -> tuple[Table, ...]:
    """The three tables both renderings print: per condition, across, pairwise."""
    k = report.kruskal
    return (
        Table("Per condition (Wilcoxon signed-rank against 0)",
              ("Condition", "n", "Mean", "Median", "S.D.", "Zeros", "Alternative", "V", "Z", "p"),
              tuple((c.name, str(c.n), fixed(c.mean), fixed(c.median), fixed(c.sd), str(c.zeros),
                     c.wilcoxon.alternative, short(c.wilcoxon.statistic), fixed(c.wilcoxon.z),
                     p_table(c.wilcoxon.pvalue)) for c in report.conditions),
              words=("Condition", "Alternative")),
        Table("Across conditions (Kruskal-Wallis)", ("H", "df", "p"),
              ((fixed(k.statistic), str(k.df), p_table(k.pvalue)),)),
        Table(f"Pairwise (Mann-Whitney, two-sided, Bonferroni over {len(report.pairwise)} pairs)",
              ("A", "B", "W", "Z", "p", "p (Bonferroni)"),
              tuple((p.a, p.b, short(p.test.statistic), fixed(p.test.z), p_table(p.test.pvalue),
                     p_table(p.pvalue_bonferroni)) for p in report.pairwise),
              words=("A", "B")),
    )


def _title(report: Report) -> tuple[str, str]:
    s = report.sample
    m = s.measure
    title = f"Feedback on {m.phase} episode {m.episode}, step {m.step}"
    kept = " ".join(filter(None, [s.status, s.cohort]))
    who = (f"{kept} participants only" if kept else "every participant with an answer")
    notes = [f"{s.excluded} others excluded" if s.status else "status unknown or ignored"]
    if s.cohort:
        notes.append("left out: " + (", ".join(f"{n} {c}" for c, n in s.left_out.items()) or "no other cohort"))
    else:
        notes.append("every cohort kept")
    n = sum(c.n for c in report.conditions)
    return title, f"N = {n}: {who} ({'; '.join(notes)}). Claims at alpha = {alpha_text(report.alpha)}."


def to_markdown(report: Report) -> str:
    """Tables a researcher can paste into a paper, then the findings."""
    return markdown_page(*_title(report), tables(report), findings(report))


def to_html(report: Report, figure_png: bytes | None = None, extra: str = "") -> str:
    """One self-contained page: the tables, the findings and the figure inline; `extra` is
    more HTML for the end of the page (the feedback models' section)."""
    return html_page(*_title(report), tables(report), findings(report), figure_png,
                     "Box plots of the feedback per condition with every response",
                     "The feedback distribution for the measured trial in each condition; dots are individual responses.",
                     extra)


