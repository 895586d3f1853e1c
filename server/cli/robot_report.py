"""`coachlab report --study robot`: the robot study's analysis from robot_participants.csv (and
robot_curves.csv) or from the database (analysis/robot_report.py; docs/robot-study.md); with
--models, and for `--study live`, the press models of each trainer's live session
(analysis/press_models_report.py, the sessions replayed by server/cli/press_features.py)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from server.cli import UsageError, check_range

FIGURE_STEM = "robot_training"
PRESS_STEM = "press_models"
DOG_ONLY = ("participants", "study_json", "episode", "step", "alternative")
DOG_MODELS_ONLY = ("models_bootstrap", "protocol")


def _refuse_dog_flags(args: argparse.Namespace, study: str) -> None:
    for name in DOG_ONLY + DOG_MODELS_ONLY:
        if getattr(args, name) not in (None, [], False):
            raise UsageError(f"--{name.replace('_', '-')} is for the dog study's report, not --study {study}")
    if args.phase != "training":
        raise UsageError(f"--phase is for the dog study's report, not --study {study}")
    if not 0 < args.alpha < 1:
        raise UsageError(f"--alpha must be between 0 and 1, not {args.alpha:g}")
    check_range(args.seed, "--seed", 0)


def run_robot(args: argparse.Namespace) -> int:
    import numpy as np

    from analysis.facts import DataError
    from analysis.load import read_csv
    from analysis.plots import robot_figure
    from analysis.robot_load import load_robot_csv, robot_sample
    from analysis.robot_report import build_robot_report, to_html, to_json, to_markdown
    from server.cli.report import write_report

    _refuse_dog_flags(args, "robot")
    if args.session:
        raise UsageError("--session goes with --study live")
    keep = {"behavior": args.behavior, "keep_status": None if args.all_participants else args.status,
            "cohort": None if args.cohort == "all" else args.cohort}
    try:
        if args.csv:
            sample = load_robot_csv(args.csv, args.curves, **keep)
            rows = read_csv(args.csv) if args.models else []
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
    section = None
    if args.models:
        from server.cli.press_features import Wanted

        by_id = {str(r["participant_id"]).strip(): r for r in rows}
        wanted = []
        for p in sample.participants:
            session = str(by_id.get(p.participant_id, {}).get("training_session_id") or "").strip()
            wanted.append(Wanted(session, p.participant_id, sample.behavior))
        section = _press_section(args, wanted)
    return write_report(args, report, make_figure, FIGURE_STEM, to_markdown, to_json, to_html, section=section)


def run_live(args: argparse.Namespace) -> int:
    """The press models alone, one row per live session of the export."""
    from dataclasses import replace

    from analysis.load import DataError, read_csv
    from analysis.press_models_report import LivePage, live_html, live_json, live_markdown
    from server.cli.press_features import Wanted
    from server.cli.report import write_report

    _refuse_dog_flags(args, "live")
    from study.trainers.robot import TARGETS

    for flag, value in (("--curves", args.curves), ("--all-participants", args.all_participants)):
        if value:
            raise UsageError(f"{flag} is not for --study live")
    if args.behavior is None:
        raise UsageError(f"--study live needs --behavior: what the sessions taught ({', '.join(TARGETS)})")
    if args.behavior not in TARGETS:
        raise UsageError(f"--behavior {args.behavior!r}: not a behaviour; known: {', '.join(TARGETS)}")
    if args.csv:
        try:
            sessions = read_csv(args.csv)
        except DataError as exc:
            raise UsageError(str(exc)) from None
    else:
        sessions, _ = _live_rows(args)
    ids = [str(r.get("session_id", "")).strip() for r in sessions]
    for sid in args.session:
        if sid not in ids:
            raise UsageError(f"--session {sid}: no such session in the export")
    picked = args.session or ids
    wanted = [Wanted(sid, sid, args.behavior) for sid in picked]
    section = _press_section(args, wanted)
    page = LivePage(args.behavior, len(picked), Path(args.csv).name if args.csv else args.database_url)
    # the page is the section: its figure is the page's, drawn once
    return write_report(args, page, section.figure, PRESS_STEM, live_markdown, live_json, live_html,
                        section=replace(section, figure=None))


def _live_rows(args: argparse.Namespace) -> tuple[list[dict], list[dict]]:
    """live_sessions.csv and live_events.csv (beside --csv), or the same rows from the database."""
    from analysis.load import DataError, read_csv

    if args.csv:
        base = Path(args.csv)
        names = ("live_sessions.csv", "live_events.csv")
        found = [base.with_name(n) for n in names] if base.name != "live_sessions.csv" else [base, base.with_name(names[1])]
        missing = [p.name for p in found if not p.exists()]
        if missing:
            raise UsageError(f"--models needs {' and '.join(missing)} beside {base.name} (`coachlab export` writes them)")
        try:
            return read_csv(found[0]), read_csv(found[1])
        except DataError as exc:
            raise UsageError(str(exc)) from None
    from server.export import UnreadableDatabase, read_database
    from server.live.export import event_rows_from, session_rows_from

    try:
        return read_database(args.database_url, lambda s: (session_rows_from(s), event_rows_from(s)))
    except UnreadableDatabase as exc:
        raise UsageError(str(exc)) from None


def _press_section(args: argparse.Namespace, wanted):
    """Replay and judge the wanted sessions, fit the press models: the report's section."""
    from tqdm import tqdm

    from analysis.press_models_report import (build_press_models, press_models_figure, press_models_html,
                                              press_models_json, press_models_markdown)
    from server.cli.press_features import decisions_for
    from server.cli.report import Section

    sessions, events = _live_rows(args)
    with tqdm(total=len(wanted), unit="session", desc="replaying", file=sys.stderr, disable=None) as bar:
        people, left_out = decisions_for(sessions, events, wanted, on_session=lambda: bar.update(1),
                                         source="live_sessions.csv")
    report = build_press_models(people, alpha=args.alpha, left_out=left_out)
    return Section("models", lambda: press_models_markdown(report), lambda: press_models_json(report),
                   lambda png: press_models_html(report, png), lambda: press_models_figure(report), PRESS_STEM)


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
