"""`coachlab report`: the paper's analysis of the dog study from a CSV export or the database."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from server.cli import UsageError

if TYPE_CHECKING:  # the real import waits for the handler (see below)
    from analysis.load import Measure, Sample

# numpy, scipy and matplotlib load inside the handler: building the parser (every
# `coachlab` command does) stays fast.

FIGURE_STEM = "feedback_first_step"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "report", help="the paper's statistics and Figure 2 from exported responses",
        description="Per condition n/mean/median/SD and a Wilcoxon signed-rank test against 0, "
                    "Kruskal-Wallis across conditions, pairwise Mann-Whitney with Bonferroni; "
                    "numbers as R's wilcox.test(exact = FALSE, correct = FALSE) and kruskal.test.")
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--csv", metavar="FILE", help="responses.csv from `coachlab export`")
    source.add_argument("--database-url", metavar="URL", help="read the study database directly")
    p.add_argument("--participants", metavar="FILE",
                   help="participants.csv: keep only participants with --status (with --csv)")
    p.add_argument("--study", metavar="FILE",
                   help="study.json, the study's facts (with --csv; default: the study.json beside the CSV, if any)")
    p.add_argument("--format", choices=("md", "json", "html"), default="md", help="what to print (default md)")
    p.add_argument("--out", metavar="DIR", help="also write report.md/.json/.html and the figure (PNG, SVG) here")
    p.add_argument("--episode", type=int, metavar="N",
                   help="measured training episode (default: the study's final one)")
    p.add_argument("--step", type=int, metavar="K", help="measured step within it (default 0)")
    p.add_argument("--phase", default="training", help="measured phase (default training)")
    p.add_argument("--status", default="completed",
                   help="participant status to keep when status is known (default completed)")
    p.add_argument("--all-participants", action="store_true",
                   help="ignore status: everyone with an answer for the measured trial")
    p.add_argument("--cohort", default="live",
                   help="the cohort to analyse: live (default), pilot, synthetic, or all; the others are counted and left out")
    p.add_argument("--alternative", action="append", default=[], metavar="CONDITION=ALT",
                   help="override a signed-rank alternative, e.g. steady=less "
                        "(defaults: the protocol's planned tests; the paper's improving=greater, steady=two-sided, degrading=less)")
    p.add_argument("--alpha", type=float, default=0.05,
                   help="a direction is claimed only where a test rejects at this level (default .05)")
    p.add_argument("--seed", type=int, default=0, help="seed of the jitter in the figure (default 0)")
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


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from analysis.load import DataError, Measure, load_csv
    from analysis.plots import feedback_figure, figure_bytes, save_figure
    from analysis.report import build_report, to_html, to_json, to_markdown

    if not 0 < args.alpha < 1:
        raise UsageError(f"--alpha must be between 0 and 1, not {args.alpha:g}")
    measure = None
    if args.episode is not None or args.step is not None or args.phase != "training":
        if args.episode is None:
            raise UsageError("--step and --phase need --episode")
        measure = Measure(episode=args.episode, step=args.step or 0, phase=args.phase)
    keep_status = None if args.all_participants else args.status
    keep_cohort = None if args.cohort == "all" else args.cohort
    try:
        if args.csv:
            sample = load_csv(args.csv, args.participants, study_json=args.study, measure=measure,
                              keep_status=keep_status, keep_cohort=keep_cohort)
        else:
            if args.participants or args.study:
                raise UsageError("--participants and --study go with --csv; the database knows both")
            sample = _sample_from_database(args.database_url, measure, keep_status, keep_cohort)
    except DataError as exc:
        raise UsageError(str(exc)) from None
    measure = sample.measure

    report = build_report(sample, _alternatives(args.alternative, sample.conditions), alpha=args.alpha)
    png = None
    if args.out or args.format == "html":
        fig = feedback_figure(sample.values, rng=np.random.default_rng(args.seed),
                              title=f"Feedback on {measure.phase} episode {measure.episode}, step {measure.step}")
        if args.out:
            try:
                png = save_figure(fig, args.out, FIGURE_STEM)[0].read_bytes()
            except OSError as exc:
                raise UsageError(f"cannot write to {args.out}: {exc.strerror}") from None
        else:
            png = figure_bytes(fig, "png")
    rendered = {
        "md": lambda: to_markdown(report),
        "json": lambda: json.dumps(to_json(report), indent=2) + "\n",
        "html": lambda: to_html(report, png),
    }
    if args.out:
        for fmt in ("md", "json", "html"):
            (Path(args.out) / f"report.{fmt}").write_text(rendered[fmt](), encoding="utf-8")
    sys.stdout.write(rendered[args.format]())
    if args.out:
        print(f"wrote report.md, report.json, report.html, {FIGURE_STEM}.png and .svg to {args.out}",
              file=sys.stderr)
    return 0
