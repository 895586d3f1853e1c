"""`coachlab report --study robot`: the robot study's analysis from robot_participants.csv (and
robot_curves.csv) or from the database (analysis/robot_report.py; docs/robot-study.md)."""

from __future__ import annotations

import argparse

from server.cli import UsageError

FIGURE_STEM = "robot_training"
DOG_ONLY = ("participants", "study_json", "episode", "step", "alternative")


def run_robot(args: argparse.Namespace) -> int:
    import numpy as np

    from analysis.facts import DataError
    from analysis.plots import robot_figure
    from analysis.robot_load import load_robot_csv, robot_sample
    from analysis.robot_report import build_robot_report, to_html, to_json, to_markdown
    from server.cli.report import write_report

    for name in DOG_ONLY:
        if getattr(args, name):
            raise UsageError(f"--{name.replace('_', '-')} is for the dog study's report, not --study robot")
    if args.phase != "training":
        raise UsageError("--phase is for the dog study's report, not --study robot")
    if not 0 < args.alpha < 1:
        raise UsageError(f"--alpha must be between 0 and 1, not {args.alpha:g}")
    keep = {"behavior": args.behavior, "keep_status": None if args.all_participants else args.status,
            "cohort": None if args.cohort == "all" else args.cohort}
    try:
        if args.csv:
            sample = load_robot_csv(args.csv, args.curves, **keep)
        else:
            if args.curves:
                raise UsageError("--curves goes with --csv; the database knows the curves")
            rows, curves = _from_database(args.database_url)
            sample = robot_sample(rows, curves, source="the robot study's participants", **keep)
    except DataError as exc:
        raise UsageError(str(exc)) from None
    report = build_robot_report(sample, alpha=args.alpha)
    make_figure = lambda: robot_figure(  # noqa: E731
        {a.name: a.curve for a in report.algorithms}, {a.name: [p.score for p in sample.of(a.name)]
                                                        for a in report.algorithms},
        rng=np.random.default_rng(args.seed), title=f"Robot study: {sample.behavior}")
    return write_report(args, report, make_figure, FIGURE_STEM, to_markdown, to_json, to_html)


def _from_database(url: str) -> tuple[list[dict], list[dict]]:
    from server.export import UnreadableDatabase, read_database
    from server.robot.export import curve_rows_from, participant_rows_from

    try:
        rows, curves = read_database(url, lambda s: (participant_rows_from(s), curve_rows_from(s)))
    except UnreadableDatabase as exc:
        raise UsageError(str(exc)) from None
    if not rows:
        raise UsageError(f"the database {url} holds no robot-study participants yet")
    return rows, curves
