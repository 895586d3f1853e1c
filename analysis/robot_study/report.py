"""The robot study's analysis as one object, and its renderings (`coachlab report --study robot`).

Per algorithm: n and the final test score's mean, median and S.D.; COACH against TAMER by
a two-sided Mann-Whitney test (R's `wilcox.test(coach, tamer, exact = FALSE, correct =
FALSE)`, as the dog report); the feedback given per minute; and whether people tapered
their feedback as training went on (the paper's diminishing returns): each participant's
slope of presses per minute over the session, tested against 0 by a two-sided Wilcoxon
signed-rank test. A number that cannot be computed is NA (null in JSON) and says why; a
finding claims a direction only where its test rejects at alpha.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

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
)
from analysis.robot_study.load import RobotSample
from analysis.stats import (
    ALPHA,
    MannWhitneyResult,
    WilcoxonResult,
    mann_whitney,
    wilcoxon_signed_rank,
)

NAMES = {"coach": "COACH", "tamer": "TAMER"}


def _stats(values: list[float]) -> tuple[float, float, float]:
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return math.nan, math.nan, math.nan
    return float(x.mean()), float(np.median(x)), float(x.std(ddof=1)) if x.size > 1 else math.nan


@dataclass(frozen=True)
class AlgorithmSummary:
    name: str
    n: int
    mean: float
    median: float
    sd: float
    per_minute: float
    """Mean presses per minute of training."""
    per_minute_median: float
    double_share: float
    """Mean share of double presses."""
    trend_median: float
    """Median slope of presses per minute over the session (per minute of training)."""
    trend: WilcoxonResult | None
    """Signed-rank test of the slopes against 0; None without participants."""
    curve: tuple[dict, ...]
    """Per curve time t: the probe-set success share's median and quartiles over participants."""


@dataclass(frozen=True)
class RobotReport:
    sample: RobotSample
    algorithms: tuple[AlgorithmSummary, ...]
    mann_whitney: MannWhitneyResult | None
    """COACH against TAMER (None unless both are in the study)."""
    alpha: float = ALPHA


def _curve(sample: RobotSample, algorithm: str) -> tuple[dict, ...]:
    by_t: dict[float, list[float]] = {}
    for p in sample.of(algorithm):
        for t, success in p.curve:
            by_t.setdefault(round(t, 3), []).append(success)
    return tuple({"t": t, "n": len(v), "median": float(np.median(v)), "q1": float(np.percentile(v, 25)),
                  "q3": float(np.percentile(v, 75))} for t, v in sorted(by_t.items()))


def _summary(sample: RobotSample, algorithm: str) -> AlgorithmSummary:
    people = sample.of(algorithm)
    mean, median, sd = _stats([p.score for p in people])
    rates = [p.per_minute for p in people if p.per_minute is not None]
    trends = [p.trend for p in people if p.trend is not None]
    doubles = [p.double_share for p in people if p.double_share is not None]
    return AlgorithmSummary(algorithm, len(people), mean, median, sd, _stats(rates)[0], _stats(rates)[1],
                            _stats(doubles)[0], _stats(trends)[1],
                            wilcoxon_signed_rank(trends) if trends else None, _curve(sample, algorithm))


def build_robot_report(sample: RobotSample, alpha: float = ALPHA) -> RobotReport:
    summaries = tuple(_summary(sample, a) for a in sample.algorithms)
    test = None
    if {"coach", "tamer"} <= set(sample.algorithms):
        test = mann_whitney([p.score for p in sample.of("coach")], [p.score for p in sample.of("tamer")])
    return RobotReport(sample, summaries, test, alpha)


def to_json(report: RobotReport) -> dict[str, Any]:
    """The documented shape (docs/robot-study.md); keys may be added, none removed; null where not computable."""
    s, mw = report.sample, report.mann_whitney
    algorithms = {}
    for a in report.algorithms:
        w = a.trend
        algorithms[a.name] = {
            "n": a.n, "mean": json_number(a.mean), "median": json_number(a.median), "sd": json_number(a.sd),
            "feedback_per_minute": json_number(a.per_minute), "feedback_per_minute_median": json_number(a.per_minute_median),
            "double_share": json_number(a.double_share),
            "feedback_trend": {"median": json_number(a.trend_median),
                               "wilcoxon": None if w is None else {"statistic": json_number(w.statistic), "z": json_number(w.z),
                                                                   "pvalue": json_number(w.pvalue), "n": w.n,
                                                                   "computable": w.computable, "reason": w.reason}},
            "curve": [{k: json_number(v) if k != "n" else v for k, v in point.items()} for point in a.curve],
        }
    return {
        "study": "robot", "behavior": s.behavior, "alpha": report.alpha,
        "participants": {"n": len(s.participants), "status": s.status, "excluded": s.excluded, "cohort": s.cohort,
                         "left_out": dict(s.left_out)},
        "algorithms": algorithms,
        "mann_whitney": {"a": "coach", "b": "tamer",
                         "statistic": None if mw is None else json_number(mw.statistic),
                         "z": None if mw is None else json_number(mw.z), "pvalue": None if mw is None else json_number(mw.pvalue),
                         "computable": mw is not None and mw.computable,
                         "reason": "the study has not both algorithms" if mw is None else mw.reason,
                         "method": None if mw is None else mw.method},
        "feedback_per_minute": {a.name: json_number(a.per_minute) for a in report.algorithms},
    }


def _num_text(v: float, digits: int = 2) -> str:
    return fixed(v, digits)


def findings(report: RobotReport) -> list[str]:
    """One sentence per finding; a direction only where the test rejects at alpha."""
    lines, mw, alpha = [], report.mann_whitney, report.alpha
    by = {a.name: a for a in report.algorithms}
    if mw is None:
        lines.append("COACH and TAMER cannot be compared: the study does not have both.")
    elif not mw.computable:
        lines.append(f"COACH and TAMER cannot be compared ({mw.reason}).")
    else:
        c, t = by["coach"], by["tamer"]
        numbers = (f"COACH: Mean = {_num_text(c.mean)}, Median = {_num_text(c.median)}, n = {c.n}; "
                   f"TAMER: Mean = {_num_text(t.mean)}, Median = {_num_text(t.median)}, n = {t.n}; "
                   f"two-sided Mann-Whitney: W = {mw.statistic:g}, Z = {mw.z:.2f}, {p_text(mw.pvalue)}")
        if rejects(mw.pvalue, alpha):
            better, worse = ("COACH", "TAMER") if mw.z > 0 else ("TAMER", "COACH")
            lines.append(f"Robots trained with {better} scored higher on the test than those trained with {worse} "
                         f"({numbers}).")
        else:
            lines.append(f"There is no evidence that the test scores of COACH's and TAMER's robots differ ({numbers}).")
    for a in report.algorithms:
        w = a.trend
        name = NAMES.get(a.name, a.name)
        if w is None or not w.computable:
            why = "no participants" if w is None else w.reason
            lines.append(f"Whether people taper their feedback under {name} cannot be tested ({why}).")
            continue
        numbers = (f"{_num_text(a.per_minute, 1)} presses per minute on average; median change "
                   f"{_num_text(a.trend_median, 1)} per minute of training; two-sided Wilcoxon signed-rank: "
                   f"V = {w.statistic:g}, Z = {w.z:.2f}, {p_text(w.pvalue)}")
        if rejects(w.pvalue, alpha):
            way = "less and less" if w.z < 0 else "more and more"
            lines.append(f"Under {name}, people gave {way} feedback as training went on ({numbers}).")
        else:
            lines.append(f"Under {name}, there is no evidence that people's feedback rate changed over the session "
                         f"({numbers}).")
    missing = {a.name: a.n - max((point["n"] for point in a.curve), default=0) for a in report.algorithms}
    if any(missing.values()):
        counts = ", ".join(f"{NAMES.get(name, name)} {k} of {by[name].n}" for name, k in missing.items() if k)
        lines.append(f"Training curves are missing for {counts} participants: the server computes them after "
                     f"each test, in the background; export again later for the full figure.")
    return lines


def tables(report: RobotReport) -> tuple[Table, ...]:
    mw = report.mann_whitney
    rows = tuple((NAMES.get(a.name, a.name), str(a.n), fixed(a.mean), fixed(a.median), fixed(a.sd),
                  fixed(a.per_minute, 1), fixed(a.double_share), fixed(a.trend_median, 1),
                  p_table(a.trend.pvalue) if a.trend is not None else "NA") for a in report.algorithms)
    out = [Table("Per algorithm: final test score (share of test episodes done) and feedback",
                 ("Algorithm", "n", "Mean", "Median", "S.D.", "Presses/min", "Double share", "Rate change/min",
                  "p (change)"), rows, words=("Algorithm",))]
    if mw is not None:
        out.append(Table("COACH against TAMER (Mann-Whitney, two-sided)", ("W", "Z", "p"),
                         ((fixed(mw.statistic, 1), fixed(mw.z), p_table(mw.pvalue)),)))
    return tuple(out)


def _title(report: RobotReport) -> tuple[str, str]:
    s = report.sample
    kept = " ".join(filter(None, [s.status, s.cohort]))
    notes = [f"{s.excluded} others excluded" if s.status else "any status"]
    notes.append("left out: " + (", ".join(f"{n} {c}" for c, n in s.left_out.items()) or "no other cohort")
                 if s.cohort else "every cohort kept")
    who = f"N = {len(s.participants)}: {kept or 'every'} participants with a score ({'; '.join(notes)})."
    return f"Robot study: {s.behavior}, COACH against TAMER", f"{who} Claims at alpha = {alpha_text(report.alpha)}."


def to_markdown(report: RobotReport) -> str:
    return markdown_page(*_title(report), tables(report), findings(report))


def to_html(report: RobotReport, figure_png: bytes | None = None, extra: str = "") -> str:
    """One page; `extra` ends it (the press models' section)."""
    return html_page(*_title(report), tables(report), findings(report), figure_png,
                     "Training curves by algorithm beside box plots of the final scores",
                     "Left: the probe-set success share during training, median and quartile band per algorithm. "
                     "Right: the final test scores, one point per participant, over box plots.", extra)
