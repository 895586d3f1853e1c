"""The robot study's report: final scores of COACH against TAMER, feedback per minute, the training
curves (analysis.robot_study.report; docs/robot-study.md), and with `models` the press models of
each trainer's session (server.reports.presses, analysis.live.press_models_report)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

from server.reports.output import Page, Written, write_report
from server.reports.sources import ReportError, csv_rows, study_rows

FIGURE_STEM = "robot_training"


@dataclass(frozen=True)
class RobotStudyReport:
    """What `coachlab report robot` was asked for (docs/robot-study.md says what each means)."""

    csv: str | None = None
    """robot_participants.csv of an export; None: read `database_url`."""
    database_url: str | None = None
    study: str | None = None
    """The robot study to read from `database_url` (a slug; None: the default study, `robot`)."""
    curves: str | None = None
    """robot_curves.csv (with `csv`; None: the one beside it, if any)."""
    behavior: str | None = None
    """None: the only behaviour in the data."""
    status: str | None = "completed"
    """None: every participant."""
    cohort: str | None = "live"
    """None: every cohort."""
    alpha: float = 0.05
    seed: int = 0
    models: bool = False
    out: str | None = None
    fmt: str = "md"


def _rows(asked: RobotStudyReport) -> tuple[list[dict], list[dict] | None]:
    from server.robot_study.export import curve_rows_from, participant_rows_from

    if asked.csv:
        return csv_rows(asked.csv), None
    if asked.curves:
        raise ReportError("--curves goes with --csv; the database knows the curves")
    slug = asked.study or "robot"
    rows, curves = study_rows(asked.database_url, slug, "robot", lambda s: (participant_rows_from(s, study=slug),
                                                                curve_rows_from(s, study=slug)))
    if not rows:
        raise ReportError(f"the study {slug} in {asked.database_url} holds no participants yet")
    return rows, curves


def write_robot_study_report(asked: RobotStudyReport) -> Written:
    """The robot study's report as `asked`: checked, computed, rendered and (with `out`) written."""
    import numpy as np

    from analysis.facts import DataError
    from analysis.plots import robot_figure
    from analysis.robot_study.load import load_robot_csv, robot_sample
    from analysis.robot_study.report import (
        build_robot_report,
        to_html,
        to_json,
        to_markdown,
    )
    from server.reports.presses import Wanted, press_section

    if not 0 < asked.alpha < 1:
        raise ReportError(f"--alpha must be between 0 and 1, not {asked.alpha:g}")
    rows, curves = _rows(asked)
    keep = {"behavior": asked.behavior, "keep_status": asked.status, "cohort": asked.cohort}
    try:
        sample = (load_robot_csv(asked.csv, asked.curves, **keep) if asked.csv
                  else robot_sample(rows, curves, source="the robot study's participants", **keep))
    except DataError as exc:
        raise ReportError(str(exc)) from None
    report = build_robot_report(sample, alpha=asked.alpha)
    page = Page(partial(to_markdown, report), partial(to_json, report), partial(to_html, report),
                partial(robot_figure, {a.name: a.curve for a in report.algorithms},
                        {a.name: [p.score for p in sample.of(a.name)] for a in report.algorithms},
                        rng=np.random.default_rng(asked.seed), title=f"Robot study: {sample.behavior}"),
                FIGURE_STEM)
    section = None
    if asked.models:
        by_id = {str(r["participant_id"]).strip(): r for r in rows}
        wanted = [Wanted(str(by_id.get(p.participant_id, {}).get("training_session_id") or "").strip(),
                         p.participant_id, sample.behavior) for p in sample.participants]
        section = press_section(wanted, csv=asked.csv, database_url=asked.database_url, alpha=asked.alpha)
    return write_report(page, fmt=asked.fmt, out=asked.out, section=section)
