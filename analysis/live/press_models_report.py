"""`coachlab report --study robot --models` (and `--study live`): the press models as one object, and its renderings.

`build_press_models` fits the three models of `analysis.live.press_models` to every person and
the pooled test; `press_models_json`, `press_models_markdown` and `press_models_html` only
format. A person's best model is "clear" when it leads the next by 2 AIC units or more (as
in the dog study's report); the crowd's evidence is "weak" when the pooled test is not
computable, rejects neither reading at alpha, or the share of people best explained by the
advantage is known only to within more than +-15 points (95 % Wilson interval wider than 0.3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from analysis.fits import CLEAR_MARGIN, WIDE_INTERVAL, ModelFit, RankedFits, wilson
from analysis.live.press_models import (
    MIN_PRESSES,
    MIN_SPREAD,
    MODELS,
    Decisions,
    DecisionStack,
    PooledTest,
    fit_all,
    pooled_test,
)
from analysis.render import (
    Table,
    html_page,
    json_number,
    p_text,
    section_html,
    section_markdown,
)

NAMES = {"quality": "quality (TAMER's reading)", "advantage": "advantage (COACH's reading)", "constant": "constant"}
ALGORITHMS = {"coach": "COACH", "tamer": "TAMER"}


@dataclass(frozen=True)
class PersonModels(RankedFits):
    """Every model's fit to one person's decisions."""

    models = MODELS

    participant_id: str
    algorithm: str
    decisions: int
    counts: Mapping[str, int]
    fits: Mapping[str, ModelFit]

    @property
    def presses(self) -> int:
        return int(self.counts.get("presses", 0))

    @property
    def evidence(self) -> float:
        """AIC(quality) - AIC(advantage): above 2 COACH's reading is clearly better, below -2 TAMER's."""
        return self.fits["quality"].aic - self.fits["advantage"].aic


@dataclass(frozen=True)
class PressModelsReport:
    people: tuple[PersonModels, ...]
    pooled: PooledTest
    alpha: float
    left_out: Mapping[str, str] = field(default_factory=dict)
    """Participants whose session could not be judged, and why."""

    def share_best(self, algorithm: str | None = None) -> dict[str, float]:
        people = [p for p in self.people if algorithm in (None, p.algorithm)]
        n = len(people)
        return {m: (sum(p.best == m for p in people) / n if n else math.nan) for m in MODELS}

    @property
    def algorithms(self) -> list[str]:
        return sorted({p.algorithm for p in self.people}, key=lambda a: (a not in ALGORITHMS, a))

    @property
    def clear(self) -> int:
        return sum(p.margin >= CLEAR_MARGIN for p in self.people)


def build_press_models(people: Sequence[Decisions], alpha: float = 0.05,
                       left_out: Mapping[str, str] | None = None) -> PressModelsReport:
    """Fit the three models to every person and the pooled test of rho."""
    stack = DecisionStack(people)
    fits = fit_all(stack) if people else {m: [] for m in MODELS}
    pooled = pooled_test(stack, people, fits)
    rows = tuple(PersonModels(d.participant_id, d.algorithm, len(d.press), dict(d.counts), {m: fits[m][i] for m in MODELS})
                 for i, d in enumerate(people))
    return PressModelsReport(rows, pooled, alpha, dict(left_out or {}))



def evidence_weak(report: PressModelsReport) -> bool:
    p, n = report.pooled, len(report.people)
    if not n or not p.included.any():
        return True
    low, high = wilson(report.share_best()["advantage"], n)
    rejects = p.pvalue_quality < report.alpha or p.pvalue_advantage < report.alpha
    return bool(not p.pvalue_slope < report.alpha or not rejects or high - low > WIDE_INTERVAL)


def press_models_json(report: PressModelsReport) -> dict[str, Any]:
    """The "models" key of the robot report's JSON (docs/robot-study.md)."""
    p = report.pooled
    return {
        "per_participant": [{
            "participant_id": r.participant_id, "algorithm": r.algorithm, "decisions": r.decisions,
            "presses": r.presses, "counts": dict(r.counts), "best": r.best, "margin": json_number(r.margin),
            "evidence_advantage": json_number(r.evidence),
            "aic": {m: json_number(r.fits[m].aic) for m in MODELS},
            "loglik": {m: json_number(r.fits[m].loglik) for m in MODELS},
            "k": {m: r.fits[m].k for m in MODELS},
            "params": {m: {k: json_number(v) for k, v in r.fits[m].params.items()} for m in MODELS},
        } for r in report.people],
        "share_best": report.share_best() if report.people else {m: None for m in MODELS},
        "share_best_by_algorithm": {a: report.share_best(a) for a in report.algorithms},
        "clear": report.clear,
        "pooled_lrt": {"rho": json_number(p.rho), "interval": [json_number(v) for v in p.interval], "df": 1,
                       "statistic": json_number(p.statistic_quality), "pvalue": json_number(p.pvalue_quality),
                       "statistic_advantage": json_number(p.statistic_advantage), "pvalue_advantage": json_number(p.pvalue_advantage),
                       "statistic_slope": json_number(p.statistic_slope), "pvalue_slope": json_number(p.pvalue_slope),
                       "df_slope": int(p.included.sum()) + 1 if p.included.any() else None,
                       "participants": int(p.included.sum())},
        "left_out": dict(report.left_out),
        "evidence_weak": evidence_weak(report),
    }


def _blend(rho: float) -> str:
    if rho < -0.25:
        return "the policy's expected quality in the scene as well as the action's own"
    if rho <= 0.25:
        return "the quality of the action"
    if rho <= 1.25:
        return "something between quality and advantage" if rho < 0.75 else "the advantage of the action"
    return "the advantage, and more than it"


def press_models_findings(report: PressModelsReport) -> list[str]:
    """One sentence per finding; the verdict last."""
    n = len(report.people)
    lines = []
    for who, reason in report.left_out.items():
        lines.append(f"Participant {who} is left out: {reason}.")
    if not n:
        lines.append("No participant's presses could be judged.")
        return lines
    shares = report.share_best()
    low, high = wilson(shares["advantage"], n)
    counts = ", ".join(f"{NAMES[m]} {round(s * n)} ({100 * s:.0f} %)" for m, s in shares.items())
    lines.append(f"Best model (lowest AIC) per participant, N = {n}: {counts}; 95 % interval of the advantage share "
                 f"{100 * low:.0f}-{100 * high:.0f} %.")
    for a in report.algorithms:
        people = [r for r in report.people if r.algorithm == a]
        s = report.share_best(a)
        lines.append(f"Trained with {ALGORITHMS.get(a, a)} (n = {len(people)}): "
                     + ", ".join(f"{m} {round(v * len(people))}" for m, v in s.items()) + ".")
    lines.append(f"For {report.clear} of {n} participants the best model leads the next by {CLEAR_MARGIN:g} AIC units "
                 f"or more.")
    p = report.pooled
    left = n - int(p.included.sum())
    if left:
        lines.append(f"{left} participant(s) are left out of the pooled test: fewer than {MIN_PRESSES} presses, or an "
                     f"advantage that hardly varies (standard deviation under {MIN_SPREAD:g}; a greedy robot's advantage "
                     f"of its own action is 0, so the readings cannot differ).")
    if not p.included.any():
        lines.append("The pooled test is not computable: no participant can tell the two readings apart.")
    else:
        test = (f"rho = {p.rho:.2f} (95 % interval {p.interval[0]:.2f} to {p.interval[1]:.2f}); against the quality "
                f"(rho = 0): LR = {p.statistic_quality:.2f}, {p_text(p.pvalue_quality)}; against the advantage (rho = 1): "
                f"LR = {p.statistic_advantage:.2f}, {p_text(p.pvalue_advantage)}")
        q_out, a_out = p.pvalue_quality < report.alpha, p.pvalue_advantage < report.alpha
        floor = (f"against a constant rate of +1 and -1: LR = {p.statistic_slope:.2f}, df = {int(p.included.sum()) + 1}, "
                 f"{p_text(p.pvalue_slope)}")
        if not p.pvalue_slope < report.alpha:
            verdict, test = "the presses follow neither the action's quality nor its advantage", floor
        elif q_out and not a_out:
            verdict = "presses follow the advantage over the robot's policy (COACH's reading), not the quality alone"
        elif a_out and not q_out:
            verdict = "presses follow the quality of the action (TAMER's reading), not its advantage"
        elif q_out and a_out:
            verdict = f"presses follow neither reading alone but {_blend(p.rho)}"
        else:
            verdict = "the data cannot tell the two readings apart"
        lines.append(f"Pooled over the participants, x = q - rho e with one rho: {verdict} ({test}).")
    if evidence_weak(report):
        why = ("the pooled test is not computable" if not p.included.any()
               else "the presses do not follow the action more than a constant rate would"
               if not p.pvalue_slope < report.alpha
               else "the pooled test rejects neither reading" if not (p.pvalue_quality < report.alpha
                                                                   or p.pvalue_advantage < report.alpha)
               else f"with N = {n} the share best explained by the advantage is known only to within "
                    f"{100 * low:.0f}-{100 * high:.0f} %")
        lines.append(f"The evidence is weak: {why}.")
    return lines


def press_models_tables(report: PressModelsReport) -> tuple[Table, ...]:
    rows = []
    for r in sorted(report.people, key=lambda r: -r.evidence):
        rows.append((r.participant_id, ALGORITHMS.get(r.algorithm, r.algorithm), str(r.decisions), str(r.presses),
                     str(r.counts.get("plus4", 0)), r.best, f"{r.margin:.1f}", f"{r.evidence:.1f}",
                     *(f"{r.fits[m].aic:.1f}" for m in MODELS),
                     f"{r.fits['quality'].params['w']:.2f}", f"{r.fits['advantage'].params['w']:.2f}"))
    p = report.pooled
    share = report.share_best() if report.people else {m: math.nan for m in MODELS}
    return (
        Table("Press models per participant (AIC of an ordered logit on each training decision)",
              ("Participant", "Algorithm", "Decisions", "Presses", "+4 left out", "Best", "Margin",
               "AIC(quality) - AIC(advantage)", *(f"AIC {m}" for m in MODELS), "w quality", "w advantage"),
              tuple(rows), words=("Participant", "Algorithm", "Best")),
        Table("Press models over the crowd", ("Model", "Best for", "Share"),
              tuple((NAMES[m], str(round(s * len(report.people))) if math.isfinite(s) else "0",
                     f"{100 * s:.0f} %" if math.isfinite(s) else "NA") for m, s in share.items()), words=("Model",)),
        Table("Pooled test: x = q - rho e, one rho for everyone (0 quality, 1 advantage)",
              ("rho", "95 % interval", "LR vs quality", "p", "LR vs advantage", "p", "LR vs constant", "p",
               "participants"),
              ((fixed(p.rho), f"{fixed(p.interval[0])} to {fixed(p.interval[1])}", fixed(p.statistic_quality),
                _bare_p(p.pvalue_quality), fixed(p.statistic_advantage), _bare_p(p.pvalue_advantage),
                fixed(p.statistic_slope), _bare_p(p.pvalue_slope), str(int(p.included.sum()))),)),
    )


def fixed(v: float, digits: int = 2) -> str:
    return "NA" if v is None or not math.isfinite(v) else f"{v:.{digits}f}"


def _bare_p(p: float) -> str:
    return "NA" if not math.isfinite(p) else p_text(p).removeprefix("p ").removeprefix("= ")


TITLE = "Does a press follow the action's quality (TAMER) or its advantage (COACH)?"


def press_models_markdown(report: PressModelsReport) -> str:
    return section_markdown(TITLE, press_models_tables(report), "Press model findings", press_models_findings(report))


def press_models_html(report: PressModelsReport, figure_png: bytes | None = None) -> str:
    return section_html(TITLE, press_models_tables(report), "Press model findings", press_models_findings(report),
                        figure_png, alt="Per participant, sorted, AIC(quality) minus AIC(advantage)",
                        caption="Per participant: above the upper dashed line the advantage (COACH's reading) "
                                "explains the presses clearly better, below the lower one the quality (TAMER's reading).")


def press_models_figure(report: PressModelsReport):
    from analysis.plots import evidence_figure

    return evidence_figure([r.algorithm for r in report.people], [r.evidence for r in report.people],
                           title="Quality or advantage: which explains each participant's presses",
                           ylabel="AIC(quality) - AIC(advantage)", above="clearly the advantage (COACH) above",
                           below="clearly the quality (TAMER) below")


@dataclass(frozen=True)
class LivePage:
    """`coachlab report --study live`: the head of a page whose body is the press models."""

    behavior: str
    sessions: int
    source: str


def _live_title(page: LivePage) -> tuple[str, str]:
    return (f"Live sessions: {page.behavior}, press models",
            f"{page.sessions} session(s) from {page.source}, judged by the {page.behavior} target.")


def live_markdown(page: LivePage) -> str:
    title, who = _live_title(page)
    return f"# {title}\n\n{who}\n"


def live_json(page: LivePage) -> dict[str, Any]:
    return {"study": "live", "behavior": page.behavior, "sessions": page.sessions}


def live_html(page: LivePage, figure_png: bytes | None = None, extra: str = "") -> str:

    return html_page(*_live_title(page), (), [], figure_png,
                     "Per participant, sorted, AIC(quality) minus AIC(advantage)",
                     "Per session: above the upper dashed line the advantage (COACH's reading) explains the presses "
                     "clearly better, below the lower one the quality (TAMER's reading).", extra)
