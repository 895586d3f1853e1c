"""`coachlab report`: the paper's analysis of the dog study (or, with --study robot, the robot study's,
and with --study live the press models of live sessions: server/cli/robot_report.py) from a CSV
export or the database."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from server.cli import UsageError, check_range, out_folder

if TYPE_CHECKING:  # the real import waits for the handler (see below)
    from analysis.load import Measure, Sample

# numpy, scipy and matplotlib load inside the handler: building the parser (every
# `coachlab` command does) stays fast.

FIGURE_STEM = "feedback_first_step"
MODELS_STEM = "feedback_models"
PHASES = ("training", "tutorial")
"""The phases a dog-study trial belongs to (server.schemas.Phase), the measured one first."""
STATUSES = ("completed", "active")
"""What a participant's status can be in an export: completed, or active (started and not finished: still in
progress, or abandoned)."""
COHORTS = ("live", "pilot", "synthetic", "all")
"""The cohorts (server.schemas.Cohort) and all of them."""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "report", help="the paper's statistics and Figure 2 from exported responses (or the robot study's)",
        description="The dog study: per condition n/mean/median/SD and a Wilcoxon signed-rank test against 0, "
                    "Kruskal-Wallis across conditions, pairwise Mann-Whitney with Bonferroni; numbers as R's "
                    "wilcox.test(exact = FALSE, correct = FALSE) and kruskal.test. The robot study (--study robot): "
                    "per algorithm n and the final score's mean/median/SD, COACH against TAMER by Mann-Whitney, "
                    "feedback per minute and its trend, the training curves beside the final scores; with --models, "
                    "whether each trainer's presses follow the action's quality (TAMER) or its advantage (COACH). "
                    "Live sessions (--study live): the same press models for every session of a live export.")
    p.add_argument("--study", choices=("dog", "robot", "live"), default="dog",
                   help="which study (default dog); live: the press models of live sessions")
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--csv", metavar="FILE",
                        help="responses.csv from `coachlab export` (robot: robot_participants.csv; live: live_sessions.csv)")
    source.add_argument("--database-url", metavar="URL", help="read the study database directly")
    p.add_argument("--participants", metavar="FILE",
                   help="participants.csv: keep only participants with --status (with --csv)")
    p.add_argument("--study-json", metavar="FILE",
                   help="study.json, the dog study's facts (with --csv; default: the study.json beside the CSV, if any)")
    p.add_argument("--curves", metavar="FILE",
                   help="robot: robot_curves.csv (with --csv; default: the one beside the CSV, if any)")
    p.add_argument("--behavior", help="robot: the behaviour to analyse (default: the only one in the data); "
                                      "live: the behaviour the sessions taught (required)")
    p.add_argument("--session", action="append", default=[], metavar="ID",
                   help="live: only this session (repeatable; default every session with presses)")
    p.add_argument("--format", choices=("md", "json", "html"), default="md", help="what to print (default md)")
    p.add_argument("--out", metavar="DIR", help="also write report.md/.json/.html and the figure (PNG, SVG) here")
    p.add_argument("--episode", type=int, metavar="N",
                   help="measured training episode (default: the study's final one)")
    p.add_argument("--step", type=int, metavar="K", help="measured step within it (default 0)")
    p.add_argument("--phase", choices=PHASES, default="training", help="measured phase (default training)")
    p.add_argument("--status", choices=STATUSES, default="completed",
                   help="participant status to keep when status is known: completed (default) or active (started, "
                        "not finished: in progress or abandoned)")
    p.add_argument("--all-participants", action="store_true",
                   help="ignore status: everyone with an answer for the measured trial")
    p.add_argument("--cohort", choices=COHORTS, default="live",
                   help="the cohort to analyse: live (default), pilot, synthetic, or all; the others are counted and left out")
    p.add_argument("--alternative", action="append", default=[], metavar="CONDITION=ALT",
                   help="override a signed-rank alternative, e.g. steady=less "
                        "(defaults: the protocol's planned tests; the paper's improving=greater, steady=two-sided, degrading=less)")
    p.add_argument("--alpha", type=float, default=0.05,
                   help="a direction is claimed only where a test rejects at this level (default .05)")
    p.add_argument("--seed", type=int, default=0, help="seed of the jitter in the figure (default 0)")
    p.add_argument("--models", action="store_true",
                   help="also fit the task, policy-dependent, reward and constant feedback models to every "
                        "answer of each participant (AIC per participant, pooled likelihood-ratio test); robot: the "
                        "quality, advantage and constant models of each trainer's presses, from live_sessions.csv "
                        "and live_events.csv beside the CSV")
    p.add_argument("--models-bootstrap", type=int, default=None, metavar="B",
                   help="with --models: crowds drawn from the fitted null to calibrate the pooled test "
                        "(default 19; 0 for the asymptotic chi2 alone, which rejects too often)")
    p.add_argument("--protocol", metavar="FILE",
                   help="the study's protocol JSON, for --models (default: the paper's)")
    p.set_defaults(handler=run)


def _alternatives(items: list[str], conditions: tuple[str, ...]) -> dict[str, str]:
    from analysis.stats import ALTERNATIVES

    chosen = {}
    for item in items:
        condition, _, alternative = item.partition("=")
        if condition not in conditions or alternative not in ALTERNATIVES:
            raise UsageError(f"--alternative {item!r}: expected CONDITION=ALT with CONDITION in "
                             f"{'/'.join(conditions)} and ALT in {'/'.join(ALTERNATIVES)}")
        chosen[condition] = alternative
    return chosen


def _sample_from_database(url: str, measure: Measure | None, keep_status: str | None, keep_cohort: str | None) -> Sample:
    from analysis.facts import facts_from
    from analysis.load import measure_sample, participant_status
    from server.export import UnreadableDatabase, participant_rows, response_rows, study_facts

    try:
        responses = response_rows(database_url=url)
        participants = participant_rows(database_url=url)
        facts = study_facts(database_url=url)
    except UnreadableDatabase as exc:
        raise UsageError(str(exc)) from None
    if not responses:
        raise UsageError(f"the database {url} holds no responses yet")
    statuses = participant_status(participants, "participants table")
    return measure_sample(responses, facts=facts_from(facts, "the database's study facts") if facts else None,
                          measure=measure, statuses=statuses, keep_status=keep_status, keep_cohort=keep_cohort,
                          source="responses table", first_line=1)


def _models(args: argparse.Namespace, sample: Sample):
    """Every answer of the participants the report keeps, fitted by `analysis.models_report`."""
    from analysis.load import DataError, read_csv
    from analysis.models_report import build_models
    from analysis.trials import participant_trials
    from server.cli.features import answers_for, load_protocol_or_fail

    protocol = load_protocol_or_fail(args.protocol)
    keep = {pid for ids in sample.participants.values() for pid in ids}
    try:
        if args.csv:
            trials = participant_trials(read_csv(args.csv), keep=keep, source=Path(args.csv).name)
        else:
            from server.export import response_rows

            trials = participant_trials(response_rows(database_url=args.database_url), keep=keep,
                                        source="responses table", first_line=1)
    except DataError as exc:
        raise UsageError(f"--models: {exc}") from None
    return build_models(answers_for(trials, protocol), alpha=args.alpha, bootstrap=args.models_bootstrap)


def run(args: argparse.Namespace) -> int:
    if args.out:
        out_folder(args.out)
    if args.study == "robot":
        from server.cli.robot_report import run_robot

        return run_robot(args)
    if args.study == "live":
        from server.cli.robot_report import run_live

        return run_live(args)
    if args.curves or args.behavior:
        raise UsageError("--curves and --behavior go with --study robot")
    if args.session:
        raise UsageError("--session goes with --study live")
    if not 0 < args.alpha < 1:
        raise UsageError(f"--alpha must be between 0 and 1, not {args.alpha:g}")
    check_range(args.seed, "--seed", 0)
    for flag, given in (("--models-bootstrap", args.models_bootstrap is not None), ("--protocol", args.protocol)):
        if given and not args.models:
            raise UsageError(f"{flag} goes with --models")
    if args.models_bootstrap is not None and not 0 <= args.models_bootstrap <= 999:
        raise UsageError(f"--models-bootstrap must be between 0 and 999, not {args.models_bootstrap}")
    for flag, value in (("--episode", args.episode), ("--step", args.step)):
        if value is not None:
            check_range(value, flag, 0)
    import numpy as np

    from analysis.load import DataError, Measure, load_csv
    from analysis.plots import feedback_figure
    from analysis.report import build_report, to_html, to_json, to_markdown

    if args.models_bootstrap is None:
        from analysis.models_report import BOOTSTRAP_REPS

        args.models_bootstrap = BOOTSTRAP_REPS
    measure = None
    if args.episode is not None or args.step is not None or args.phase != "training":
        if args.episode is None:
            raise UsageError("--step and --phase need --episode")
        measure = Measure(episode=args.episode, step=args.step or 0, phase=args.phase)
    keep_status = None if args.all_participants else args.status
    keep_cohort = None if args.cohort == "all" else args.cohort
    try:
        if args.csv:
            sample = load_csv(args.csv, args.participants, study_json=args.study_json, measure=measure,
                              keep_status=keep_status, keep_cohort=keep_cohort)
        else:
            if args.participants or args.study_json:
                raise UsageError("--participants and --study-json go with --csv; the database knows both")
            sample = _sample_from_database(args.database_url, measure, keep_status, keep_cohort)
    except DataError as exc:
        raise UsageError(str(exc)) from None
    measure = sample.measure

    report = build_report(sample, _alternatives(args.alternative, sample.conditions), alpha=args.alpha)
    make_figure = lambda: feedback_figure(  # noqa: E731
        sample.values, rng=np.random.default_rng(args.seed),
        title=f"Feedback on {measure.phase} episode {measure.episode}, step {measure.step}")
    models = _models(args, sample) if args.models else None
    return write_report(args, report, make_figure, FIGURE_STEM, to_markdown, to_json, to_html, models=models)


@dataclass(frozen=True)
class Section:
    """A section added at the end of a report (the dog study's feedback models, the robot study's
    press models): its renderings, its figure and the JSON key it goes under."""

    key: str
    markdown: Callable[[], str]
    json: Callable[[], dict]
    html: Callable[[bytes | None], str]
    figure: Callable[[], object] | None
    """None: the section has no figure of its own."""
    stem: str


def dog_models_section(models) -> Section:
    from analysis.models_report import models_html, models_json, models_markdown
    from analysis.plots import evidence_figure

    return Section("models", lambda: models_markdown(models), lambda: models_json(models),
                   lambda png: models_html(models, png),
                   lambda: evidence_figure([r.condition for r in models.participants],
                                           [r.evidence for r in models.participants]), MODELS_STEM)


def write_report(args: argparse.Namespace, report, make_figure, stem: str, to_markdown, to_json, to_html,
                 models=None, section: Section | None = None) -> int:
    """Print the report in --format and, with --out, write all three formats and the figure (PNG, SVG);
    `models` (the dog study's per-person feedback models) or `section` adds a section and its figure."""
    from analysis.plots import figure_bytes, save_figure

    if models is not None:
        section = dog_models_section(models)
    png = None
    if args.out or args.format == "html":
        fig = make_figure()
        if args.out:
            try:
                png = save_figure(fig, args.out, stem)[0].read_bytes()
            except OSError as exc:
                raise UsageError(f"cannot write to {args.out}: {exc.strerror}") from None
        else:
            png = figure_bytes(fig, "png")
    section_png = None
    if section is not None and section.figure is not None and (args.out or args.format == "html"):
        fig = section.figure()
        section_png = (save_figure(fig, args.out, section.stem)[0].read_bytes() if args.out
                       else figure_bytes(fig, "png"))
    rendered = {
        "md": lambda: to_markdown(report) + ("\n" + section.markdown() if section else ""),
        "json": lambda: json.dumps({**to_json(report), **({section.key: section.json()} if section else {})},
                                   indent=2) + "\n",
        "html": lambda: to_html(report, png, section.html(section_png)) if section else to_html(report, png),
    }
    if args.out:
        for fmt in ("md", "json", "html"):
            (Path(args.out) / f"report.{fmt}").write_text(rendered[fmt](), encoding="utf-8")
    sys.stdout.write(rendered[args.format]())
    if args.out:
        extra = f", {section.stem}.png and .svg" if section and section.figure else ""
        print(f"wrote report.md, report.json, report.html, {stem}.png and .svg{extra} to {args.out}", file=sys.stderr)
    return 0
