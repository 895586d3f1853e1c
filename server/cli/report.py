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
MODELS_STEM = "feedback_models"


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
    p.add_argument("--format", choices=("md", "json", "html"), default="md", help="what to print (default md)")
    p.add_argument("--out", metavar="DIR", help="also write report.md/.json/.html and the figure (PNG, SVG) here")
    p.add_argument("--episode", type=int, default=3, metavar="N",
                   help="measured training episode (default 3, the final one)")
    p.add_argument("--step", type=int, default=0, metavar="K", help="measured step within it (default 0)")
    p.add_argument("--phase", default="training", help="measured phase (default training)")
    p.add_argument("--status", default="completed",
                   help="participant status to keep when status is known (default completed)")
    p.add_argument("--all-participants", action="store_true",
                   help="ignore status: everyone with an answer for the measured trial")
    p.add_argument("--alternative", action="append", default=[], metavar="CONDITION=ALT",
                   help="override a signed-rank alternative, e.g. steady=less "
                        "(defaults: improving=greater, steady=two-sided, degrading=less)")
    p.add_argument("--seed", type=int, default=0, help="seed of the jitter in the figure (default 0)")
    p.add_argument("--models", action="store_true",
                   help="also fit the task, policy-dependent, reward and constant feedback models to every "
                        "answer of each participant (AIC per participant, pooled likelihood-ratio test)")
    p.add_argument("--protocol", metavar="FILE",
                   help="the study's protocol JSON, for --models (default: the paper's)")
    p.set_defaults(handler=run)


def _alternatives(items: list[str]) -> dict[str, str]:
    from analysis.load import CONDITIONS
    from analysis.stats import ALTERNATIVES

    chosen = {}
    for item in items:
        condition, _, alternative = item.partition("=")
        if condition not in CONDITIONS or alternative not in ALTERNATIVES:
            raise UsageError(f"--alternative {item!r}: expected CONDITION=ALT with CONDITION in "
                             f"{'/'.join(CONDITIONS)} and ALT in {'/'.join(ALTERNATIVES)}")
        chosen[condition] = alternative
    return chosen


def _sample_from_database(url: str, measure: Measure, keep_status: str | None) -> Sample:
    from analysis.load import measure_sample, participant_status
    from server.export import UnreadableDatabase, participant_rows, response_rows

    try:
        responses = response_rows(database_url=url)
        participants = participant_rows(database_url=url)
    except UnreadableDatabase as exc:
        raise UsageError(str(exc)) from None
    if not responses:
        raise UsageError(f"the database {url} holds no responses yet")
    statuses = participant_status(participants, "participants table")
    return measure_sample(responses, measure=measure, statuses=statuses, keep_status=keep_status,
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
    return build_models(answers_for(trials, protocol))


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from analysis.load import DataError, Measure, load_csv
    from analysis.models_report import models_html, models_json, models_markdown
    from analysis.plots import evidence_figure, feedback_figure, figure_bytes, save_figure
    from analysis.report import build_report, to_html, to_json, to_markdown

    alternatives = _alternatives(args.alternative)
    measure = Measure(episode=args.episode, step=args.step, phase=args.phase)
    keep_status = None if args.all_participants else args.status
    try:
        if args.csv:
            sample = load_csv(args.csv, args.participants, measure=measure, keep_status=keep_status)
        else:
            if args.participants:
                raise UsageError("--participants goes with --csv; the database knows every status")
            sample = _sample_from_database(args.database_url, measure, keep_status)
    except DataError as exc:
        raise UsageError(str(exc)) from None

    report = build_report(sample, alternatives)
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
    models = _models(args, sample) if args.models else None
    models_png = None
    if models is not None and (args.out or args.format == "html"):
        fig = evidence_figure([r.condition for r in models.participants], [r.evidence for r in models.participants])
        models_png = (save_figure(fig, args.out, MODELS_STEM)[0].read_bytes() if args.out
                      else figure_bytes(fig, "png"))
    rendered = {
        "md": lambda: to_markdown(report) + ("\n" + models_markdown(models) if models else ""),
        "json": lambda: json.dumps({**to_json(report), **({"models": models_json(models)} if models else {})},
                                   indent=2) + "\n",
        "html": lambda: to_html(report, png, models_html(models, models_png) if models else ""),
    }
    if args.out:
        for fmt in ("md", "json", "html"):
            (Path(args.out) / f"report.{fmt}").write_text(rendered[fmt](), encoding="utf-8")
    sys.stdout.write(rendered[args.format]())
    if args.out:
        extra = f", {MODELS_STEM}.png and .svg" if models else ""
        print(f"wrote report.md, report.json, report.html, {FIGURE_STEM}.png and .svg{extra} to {args.out}",
              file=sys.stderr)
    return 0
