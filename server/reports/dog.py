"""The dog study's report: the paper's tests on one measured trial, its Figure 2, and with `models`
the per-person feedback models (analysis.dog.report, analysis.dog.feedback_models_report)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from pathlib import Path

from server.reports.output import Page, Section, Written, write_report
from server.reports.sources import ReportError, csv_rows, database_rows, study_rows

FIGURE_STEM = "feedback_first_step"
MODELS_STEM = "feedback_models"


@dataclass(frozen=True)
class DogReport:
    """What `coachlab report dog` was asked for (docs/report.md says what each means)."""

    csv: str | None = None
    """responses.csv of an export; None: read `database_url`."""
    database_url: str | None = None
    study: str | None = None
    """The dog study to read from `database_url` (a slug; None: the default study, `dog`)."""
    participants: str | None = None
    """participants.csv, to keep only `status` (with `csv`)."""
    study_json: str | None = None
    episode: int | None = None
    step: int | None = None
    phase: str = "training"
    status: str | None = "completed"
    """None: everyone with an answer for the measured trial."""
    cohort: str | None = "live"
    """None: every cohort."""
    alternatives: tuple[str, ...] = ()
    """CONDITION=ALT overrides of the planned signed-rank alternatives."""
    alpha: float = 0.05
    seed: int = 0
    """Seed of the figure's jitter."""
    models: bool = False
    models_bootstrap: int | None = None
    """None: the default number of crowds drawn from the fitted null."""
    protocol: str | None = None
    """The protocol JSON for `models` (None: the paper's)."""
    out: str | None = None
    fmt: str = "md"


def _alternatives(items, conditions: tuple[str, ...]) -> dict[str, str]:
    from analysis.stats import ALTERNATIVES

    chosen = {}
    for item in items:
        condition, _, alternative = item.partition("=")
        if condition not in conditions or alternative not in ALTERNATIVES:
            raise ReportError(f"--alternative {item!r}: expected CONDITION=ALT with CONDITION in "
                              f"{'/'.join(conditions)} and ALT in {'/'.join(ALTERNATIVES)}")
        chosen[condition] = alternative
    return chosen


def _measure(asked: DogReport):
    from analysis.load import Measure

    if asked.episode is None and asked.step is None and asked.phase == "training":
        return None
    if asked.episode is None:
        raise ReportError("--step and --phase need --episode")
    return Measure(episode=asked.episode, step=asked.step or 0, phase=asked.phase)


def _sample(asked: DogReport, measure):
    from analysis.facts import facts_from
    from analysis.load import DataError, load_csv, measure_sample, participant_status
    from server.dog.export import (
        participant_rows_from,
        response_rows_from,
        study_facts_from,
    )

    try:
        if asked.csv:
            return load_csv(asked.csv, asked.participants, study_json=asked.study_json, measure=measure,
                            keep_status=asked.status, keep_cohort=asked.cohort)
        if asked.participants or asked.study_json:
            raise ReportError("--participants and --study-json go with --csv; the database knows both")
        slug = asked.study or "dog"
        responses, participants, facts = study_rows(asked.database_url, slug, "dog", lambda s: (
            response_rows_from(s, study=slug), participant_rows_from(s, study=slug), study_facts_from(s, study=slug)))
        if not responses:
            raise ReportError(f"the study {slug} in {asked.database_url} holds no responses yet")
        return measure_sample(responses, facts=facts_from(facts, "the database's study facts") if facts else None,
                              measure=measure, statuses=participant_status(participants, "participants table"),
                              keep_status=asked.status, keep_cohort=asked.cohort, source="responses table",
                              first_line=1)
    except DataError as exc:
        raise ReportError(str(exc)) from None


def _models_section(asked: DogReport, sample) -> Section:
    """Every answer of the participants the report keeps, fitted by analysis.dog.feedback_models_report."""
    from analysis.dog.feedback_models_report import (
        BOOTSTRAP_REPS,
        build_models,
        models_html,
        models_json,
        models_markdown,
    )
    from analysis.dog.trials import participant_trials
    from analysis.load import DataError
    from analysis.plots import evidence_figure
    from server.dog.export import response_rows_from
    from server.reports.answers import answers_for, protocol_from

    bootstrap = BOOTSTRAP_REPS if asked.models_bootstrap is None else asked.models_bootstrap
    if not 0 <= bootstrap <= 999:
        raise ReportError(f"--models-bootstrap must be between 0 and 999, not {bootstrap}")
    protocol = protocol_from(asked.protocol)
    keep = {pid for ids in sample.participants.values() for pid in ids}
    try:
        if asked.csv:
            trials = participant_trials(csv_rows(asked.csv), keep=keep, source=Path(asked.csv).name)
        else:
            trials = participant_trials(database_rows(asked.database_url, lambda s: response_rows_from(
                s, study=asked.study or "dog")), keep=keep,
                                        source="responses table", first_line=1)
    except DataError as exc:
        raise ReportError(f"--models: {exc}") from None
    models = build_models(answers_for(trials, protocol), alpha=asked.alpha, bootstrap=bootstrap)
    return Section("models", partial(models_markdown, models), partial(models_json, models),
                   partial(models_html, models),
                   partial(evidence_figure, [r.condition for r in models.participants],
                           [r.evidence for r in models.participants]), MODELS_STEM)


def write_dog_report(asked: DogReport) -> Written:
    """The dog study's report as `asked`: checked, computed, rendered and (with `out`) written."""
    import numpy as np

    from analysis.dog.report import build_report, to_html, to_json, to_markdown
    from analysis.plots import feedback_figure

    if not 0 < asked.alpha < 1:
        raise ReportError(f"--alpha must be between 0 and 1, not {asked.alpha:g}")
    for flag, given in (("--models-bootstrap", asked.models_bootstrap is not None), ("--protocol", asked.protocol)):
        if given and not asked.models:
            raise ReportError(f"{flag} goes with --models")
    sample = _sample(asked, _measure(asked))
    report = build_report(sample, _alternatives(asked.alternatives, sample.conditions), alpha=asked.alpha)
    m = sample.measure
    page = Page(partial(to_markdown, report), partial(to_json, report), partial(to_html, report),
                partial(feedback_figure, sample.values, rng=np.random.default_rng(asked.seed),
                        title=f"Feedback on {m.phase} episode {m.episode}, step {m.step}"), FIGURE_STEM)
    section = _models_section(asked, sample) if asked.models else None
    return write_report(page, fmt=asked.fmt, out=asked.out, section=section)
