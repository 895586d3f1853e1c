"""`coachlab report --models`: the feedback models of every participant as one object, and its renderings.

`build_models` fits the four models of `analysis.dog.feedback_models` to every participant and
the pooled test of policy dependence; `models_json`, `models_markdown` and
`models_html` only format. The verdicts are worded by the rules in
docs/models-and-power.md: a participant's best model is "clear" when it leads the
next by 2 AIC units or more, and the crowd's evidence is "weak" when the pooled test
does not reject or the share of policy-dependent participants is known only to
within more than +-15 points (95 % Wilson interval wider than 0.3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from analysis.dog.feedback_models import (
    MIN_ANSWERS,
    MODELS,
    Answers,
    AnswerStack,
    NullCalibration,
    PooledLRT,
    calibrate_lrt,
    fit_all,
    fit_model,
    pooled_lrt,
)
from analysis.fits import CLEAR_MARGIN, WIDE_INTERVAL, ModelFit, RankedFits, wilson
from analysis.render import Table, json_number, p_text, section_html, section_markdown

BOOTSTRAP_REPS = 19
"""Default replicates of the pooled test's null (`coachlab report --models-bootstrap`)."""

MODELS_TITLE = "Which feedback model explains each participant"


@dataclass(frozen=True)
class ParticipantModels(RankedFits):
    """Every model's fit to one participant."""

    models = MODELS

    participant_id: str
    condition: str
    answers: int
    fits: Mapping[str, ModelFit]

    @property
    def evidence(self) -> float:
        """AIC(task) - AIC(policy-dependent): above 2 the person's feedback is clearly policy-dependent."""
        return self.fits["task"].aic - self.fits["policy-dependent"].aic


@dataclass(frozen=True)
class Population:
    """The crowd in the simulator's terms (from the pooled fit), for `coachlab power --pilot`."""

    participants: int
    task_weight: float
    """Geometric mean of the positive per-person quality weights (slider units per unit of quality)."""
    improvement_weight: float
    """The pooled fit's shared weight of improvement, in the same units."""
    gain_sigma: float
    """SD of the log quality weights: the spread of people's gains."""
    bias_sd: float
    noise_sd: float
    """Median per-person sigma."""
    zero_rate: float
    """Mean share of untouched answers."""
    snapper_share: float
    """Share of people whose answers fit better with snapping to the labels."""
    negative_weights: int
    """People whose quality weight is not positive (left out of task_weight and gain_sigma)."""


@dataclass(frozen=True)
class ModelsReport:
    participants: tuple[ParticipantModels, ...]
    pooled: PooledLRT
    population: Population
    alpha: float
    calibration: NullCalibration | None = None
    """The pooled test's bootstrap null; None when not run (the asymptotic p is then liberal)."""

    @property
    def pvalue(self) -> float:
        """The pooled test's p: calibrated by the bootstrap when it ran."""
        return self.calibration.pvalue if self.calibration is not None else self.pooled.pvalue

    @property
    def share_best(self) -> dict[str, float]:
        n = len(self.participants)
        return {m: sum(p.best == m for p in self.participants) / n for m in MODELS}

    @property
    def clear(self) -> int:
        return sum(p.margin >= CLEAR_MARGIN for p in self.participants)


def _population(crowd: AnswerStack, pooled: PooledLRT) -> Population:
    positive = pooled.weight > 0
    logw = np.log(pooled.weight[positive])
    task_weight = float(np.exp(logw.mean())) if logw.size else math.nan
    return Population(
        participants=len(pooled.weight), task_weight=task_weight,
        improvement_weight=pooled.rho * task_weight,
        gain_sigma=float(np.std(logw, ddof=1)) if logw.size > 1 else math.nan,
        bias_sd=float(np.std(pooled.bias, ddof=1)) if pooled.bias.size > 1 else math.nan,
        noise_sd=float(np.median(pooled.sigma)), zero_rate=float(np.mean(crowd.untouched_share)),
        snapper_share=float(np.mean(pooled.snaps)), negative_weights=int(np.sum(~positive)))


def fit_population(people: Sequence[Answers]) -> tuple[Population, PooledLRT]:
    """The pooled fit alone (no model comparison): what `coachlab power --pilot` needs."""
    crowd = AnswerStack(people)
    pooled = pooled_lrt(crowd, fit_model(crowd, "task"))
    return _population(crowd, pooled), pooled


def build_models(people: Sequence[Answers], alpha: float = 0.05, bootstrap: int = BOOTSTRAP_REPS) -> ModelsReport:
    """Fit every model to every participant and test policy dependence over the pooled data,
    its null calibrated by `bootstrap` replicates (0: the asymptotic chi2 alone)."""
    crowd = AnswerStack(people)
    fits = fit_all(crowd)
    pooled = pooled_lrt(crowd, fits["task"])
    calibration = (calibrate_lrt(people, fits["task"], pooled, bootstrap)
                   if bootstrap > 0 and pooled.included.any() else None)
    rows = tuple(ParticipantModels(a.participant_id, a.condition, int(np.sum(np.isfinite(a.value))),
                                   {m: fits[m][i] for m in MODELS}) for i, a in enumerate(people))
    return ModelsReport(rows, pooled, _population(crowd, pooled), alpha, calibration)


def models_json(report: ModelsReport) -> dict[str, Any]:
    """The "models" key of `coachlab report --format json` (docs/models-and-power.md)."""
    p, c = report.pooled, report.calibration
    return {
        "per_participant": [{
            "participant_id": r.participant_id, "condition": r.condition, "answers": r.answers, "best": r.best,
            "margin": json_number(r.margin), "evidence_policy_dependent": json_number(r.evidence),
            "aic": {m: json_number(r.fits[m].aic) for m in MODELS},
            "loglik": {m: json_number(r.fits[m].loglik) for m in MODELS},
            "k": {m: r.fits[m].k for m in MODELS},
            "params": {m: {k: json_number(v) for k, v in r.fits[m].params.items()} for m in MODELS},
        } for r in report.participants],
        "share_best": report.share_best,
        "clear": report.clear,
        "pooled_lrt": {"statistic": json_number(p.statistic), "df": p.df, "pvalue": json_number(report.pvalue), "rho": json_number(p.rho),
                       "participants": int(p.included.sum()), "pvalue_asymptotic": json_number(p.pvalue),
                       "bootstrap": None if c is None else {
                           "reps": c.reps, "null_mean": json_number(c.null_mean), "corrected_statistic": json_number(c.statistic),
                           "monte_carlo_pvalue": json_number(c.monte_carlo_pvalue)}},
        "evidence_weak": evidence_weak(report),
    }


def evidence_weak(report: ModelsReport) -> bool:
    """Weak: the pooled test does not reject, or the policy-dependent share is too uncertain."""
    n = len(report.participants)
    low, high = wilson(report.share_best["policy-dependent"], n)
    return bool(not report.pvalue < report.alpha or high - low > WIDE_INTERVAL)


def models_findings(report: ModelsReport) -> list[str]:
    """One sentence per finding; the verdict last."""
    n = len(report.participants)
    shares = report.share_best
    low, high = wilson(shares["policy-dependent"], n)
    counts = ", ".join(f"{m} {round(s * n)} ({100 * s:.0f} %)" for m, s in shares.items())
    lines = [f"Best model (lowest AIC) per participant, N = {n}: {counts}; 95 % interval of the "
             f"policy-dependent share {100 * low:.0f}-{100 * high:.0f} %.",
             f"For {report.clear} of {n} participants the best model leads the next by {CLEAR_MARGIN:g} AIC units "
             f"or more; for the other {n - report.clear} the models fit about equally well (weak evidence).",]
    p = report.pooled
    left = n - int(p.included.sum())
    if left:
        lines.append(f"{left} participant(s) with fewer than {MIN_ANSWERS} touched answers are left out of "
                     f"the pooled test.")
    c = report.calibration
    test = (f"LR = {p.statistic:.2f}, df = {p.df}, {p_text(p.pvalue)} asymptotic" if c is None else
            f"LR = {p.statistic:.2f}, df = {p.df}; against its null by {c.reps} bootstrap crowds (mean "
            f"{c.null_mean:.2f}), corrected LR = {c.statistic:.2f}, {p_text(c.pvalue)}")
    if not p.included.any():
        lines.append("The pooled test is not computable: no participant has enough touched answers.")
    elif report.pvalue < report.alpha:
        caveat = ("" if c is not None else " Without the bootstrap this p rejects too often in simulated crowds "
                  "without policy dependence (docs/models-and-power.md): read it beside the per-participant evidence.")
        lines.append(f"Pooled over the participants, policy dependence improves the fit ({test}): improvement "
                     f"over the believed policy weighs {p.rho:.2f} times task quality.{caveat}")
    else:
        lines.append(f"Pooled over the participants, there is no evidence of policy dependence ({test}).")
    if evidence_weak(report):
        why = ("the pooled test does not reject" if not report.pvalue < report.alpha
               else f"with N = {n} the share of policy-dependent participants is known only to within "
                    f"{100 * low:.0f}-{100 * high:.0f} %")
        lines.append(f"The evidence is weak: {why}.")
    return lines


def models_tables(report: ModelsReport) -> tuple[Table, ...]:
    """Per participant (sorted by the evidence for policy dependence), then the crowd."""
    rows = []
    for r in sorted(report.participants, key=lambda r: -r.evidence):
        pd = r.fits["policy-dependent"].params
        rows.append((r.participant_id, r.condition, str(r.answers), r.best, f"{r.margin:.1f}", f"{r.evidence:.1f}",
                     *(f"{r.fits[m].aic:.1f}" for m in MODELS),
                     f"{pd['w_quality']:.2f}", f"{pd['w_improvement']:.2f}", f"{pd['sigma']:.1f}",
                     "yes" if pd["snaps"] else "no"))
    p, c = report.pooled, report.calibration
    return (
        Table("Feedback models per participant (AIC; policy-dependent fit's parameters)",
              ("Participant", "Condition", "Answers", "Best", "Margin", "AIC(task) - AIC(pd)",
               *(f"AIC {m}" for m in MODELS), "w quality", "w improvement", "sigma", "snaps"),
              tuple(rows), words=("Participant", "Condition", "Best", "snaps")),
        Table("Feedback models over the crowd", ("Model", "Best for", "Share"),
              tuple((m, str(round(s * len(report.participants))), f"{100 * s:.0f} %")
                    for m, s in report.share_best.items()), words=("Model",)),
        Table("Pooled likelihood-ratio test of policy dependence (shared rho)",
              ("LR", "df", "p (bootstrap-corrected)", "p (asymptotic)", "null mean (bootstrap crowds)", "rho"),
              ((f"{p.statistic:.2f}", str(p.df), "-" if c is None else _bare_p(c.pvalue), _bare_p(p.pvalue),
                "-" if c is None else f"{c.null_mean:.2f} ({c.reps})", f"{p.rho:.3f}"),)),
    )


def _bare_p(p: float) -> str:
    return p_text(p).removeprefix("p ").removeprefix("= ")


def models_markdown(report: ModelsReport) -> str:
    return section_markdown(MODELS_TITLE, models_tables(report), "Model findings", models_findings(report))


def models_html(report: ModelsReport, figure_png: bytes | None = None) -> str:
    """A section for the report page: the figure, the tables and the findings."""
    return section_html(MODELS_TITLE, models_tables(report), "Model findings", models_findings(report), figure_png,
                        alt="Per participant, sorted, AIC(task) minus AIC(policy-dependent)",
                        caption="Evidence for policy-dependent feedback per participant: above the dashed line "
                                "the policy-dependent model is clearly better.")
