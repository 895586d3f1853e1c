"""`coachlab report dog | robot | live`: one report each, with its own flags (server/reports/ does the work).

`coachlab report --study robot ...` and a bare `coachlab report --csv ...` (the dog study's)
are the spellings of earlier versions and keep working (`legacy_argv`)."""

from __future__ import annotations

import argparse
import sys

from server.cli import check_range, out_folder

PHASES = ("training", "tutorial")
"""The phases a dog-study trial belongs to (server.dog.schemas.Phase), the measured one first."""
STATUSES = ("completed", "active")
"""What a participant's status can be in an export: completed, or active (started and not finished: still in
progress, or abandoned)."""
COHORTS = ("live", "pilot", "synthetic", "all")
"""The cohorts (server.participants.schemas.Cohort) and all of them."""


def _source(p: argparse.ArgumentParser, csv_help: str, study: str | None = None) -> None:
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--csv", metavar="FILE", help=csv_help)
    source.add_argument("--database-url", metavar="URL", help="read the study database directly")
    if study is not None:
        p.add_argument("--study", metavar="SLUG", help=f"with --database-url: which {study} study (default {study}, "
                                                       "the default one); an export of one study: `export --study`")


def _output(p: argparse.ArgumentParser) -> None:
    p.add_argument("--format", choices=("md", "json", "html"), default="md", help="what to print (default md)")
    p.add_argument("--out", metavar="DIR", help="also write report.md/.json/.html and the figures (PNG, SVG) here")
    p.add_argument("--alpha", type=float, default=0.05,
                   help="a direction is claimed only where a test rejects at this level (default .05)")


def _who(p: argparse.ArgumentParser) -> None:
    p.add_argument("--status", choices=STATUSES, default="completed",
                   help="participant status to keep when status is known: completed (default) or active (started, "
                        "not finished: in progress or abandoned)")
    p.add_argument("--all-participants", action="store_true", help="ignore status: every participant")
    p.add_argument("--cohort", choices=COHORTS, default="live",
                   help="the cohort to analyse: live (default), pilot, synthetic, or all; the others are counted and left out")
    p.add_argument("--seed", type=int, default=0, help="seed of the jitter in the figure (default 0)")


def register(subparsers) -> None:
    p = subparsers.add_parser("report", help="a study's statistics and figures: dog (the paper's), robot, or live",
                              description="One report each: `report dog` (the paper's analysis of the dog study), "
                                          "`report robot` (the robot study), `report live` (the press models of "
                                          "live sessions). `coachlab report REPORT --help` lists its flags.")
    reports = p.add_subparsers(dest="report", required=True, metavar="REPORT")

    dog = reports.add_parser(
        "dog", help="the paper's statistics and Figure 2 from the dog study's responses",
        description="Per condition n/mean/median/SD and a Wilcoxon signed-rank test against 0, Kruskal-Wallis "
                    "across conditions, pairwise Mann-Whitney with Bonferroni; numbers as R's "
                    "wilcox.test(exact = FALSE, correct = FALSE) and kruskal.test.")
    _source(dog, "responses.csv from `coachlab export`", "dog")
    dog.add_argument("--participants", metavar="FILE",
                     help="participants.csv: keep only participants with --status (with --csv)")
    dog.add_argument("--study-json", metavar="FILE",
                     help="study.json, the study's facts (with --csv; default: the study.json beside the CSV, if any)")
    dog.add_argument("--episode", type=int, metavar="N", help="measured training episode (default: the study's final one)")
    dog.add_argument("--step", type=int, metavar="K", help="measured step within it (default 0)")
    dog.add_argument("--phase", choices=PHASES, default="training", help="measured phase (default training)")
    dog.add_argument("--alternative", action="append", default=[], metavar="CONDITION=ALT",
                     help="override a signed-rank alternative, e.g. steady=less (defaults: the protocol's planned "
                          "tests; the paper's improving=greater, steady=two-sided, degrading=less)")
    dog.add_argument("--models", action="store_true",
                     help="also fit the task, policy-dependent, reward and constant feedback models to every answer "
                          "of each participant (AIC per participant, pooled likelihood-ratio test)")
    dog.add_argument("--models-bootstrap", type=int, default=None, metavar="B",
                     help="with --models: crowds drawn from the fitted null to calibrate the pooled test "
                          "(default 19; 0 for the asymptotic chi2 alone, which rejects too often)")
    dog.add_argument("--protocol", metavar="FILE", help="the study's protocol JSON, for --models (default: the paper's)")
    _who(dog)
    _output(dog)
    dog.set_defaults(handler=run_dog)

    robot = reports.add_parser(
        "robot", help="the robot study: COACH against TAMER",
        description="Per algorithm n and the final score's mean/median/SD, COACH against TAMER by Mann-Whitney, "
                    "feedback per minute and its trend, the training curves beside the final scores; with --models, "
                    "whether each trainer's presses follow the action's quality (TAMER) or its advantage (COACH).")
    _source(robot, "robot_participants.csv from `coachlab export`", "robot")
    robot.add_argument("--curves", metavar="FILE",
                       help="robot_curves.csv (with --csv; default: the one beside the CSV, if any)")
    robot.add_argument("--behavior", help="the behaviour to analyse (default: the only one in the data)")
    robot.add_argument("--models", action="store_true",
                       help="also fit the quality, advantage and constant models of each trainer's presses, from "
                            "live_sessions.csv and live_events.csv beside the CSV")
    _who(robot)
    _output(robot)
    robot.set_defaults(handler=run_robot)

    live = reports.add_parser(
        "live", help="the press models of live sessions",
        description="Replays every live session of an export and asks whether each trainer's presses follow the "
                    "action's quality (TAMER's reading) or its advantage over the robot's policy (COACH's).")
    _source(live, "live_sessions.csv from `coachlab export` (live_events.csv beside it)")
    live.add_argument("--behavior", required=True, help="the behaviour the sessions taught")
    live.add_argument("--session", action="append", default=[], metavar="ID",
                      help="only this session (repeatable; default every session with presses)")
    _output(live)
    live.set_defaults(handler=run_live)


def _checked(args: argparse.Namespace) -> None:
    """What the command line alone can refuse, before any work: the folder to write, the seed, the trial."""
    if args.out:
        out_folder(args.out)
    if getattr(args, "seed", 0) is not None:
        check_range(getattr(args, "seed", 0), "--seed", 0)
    for flag in ("episode", "step"):
        if getattr(args, flag, None) is not None:
            check_range(getattr(args, flag), f"--{flag}", 0)


def _print(written, out: str | None) -> int:
    sys.stdout.write(written.text)
    if out:
        print(f"wrote {', '.join(written.files)} to {out}", file=sys.stderr)
    return 0


def _study(args: argparse.Namespace) -> str | None:
    from server.reports.sources import ReportError

    if args.study is not None and args.csv:
        raise ReportError("--study goes with --database-url: an export holds one study's rows (`export --study SLUG`)")
    return args.study


def run_dog(args: argparse.Namespace) -> int:
    _checked(args)
    from server.reports.dog import DogReport, write_dog_report

    return _print(write_dog_report(DogReport(
        csv=args.csv, database_url=args.database_url, study=_study(args), participants=args.participants,
        study_json=args.study_json,
        episode=args.episode, step=args.step, phase=args.phase,
        status=None if args.all_participants else args.status, cohort=None if args.cohort == "all" else args.cohort,
        alternatives=tuple(args.alternative), alpha=args.alpha, seed=args.seed, models=args.models,
        models_bootstrap=args.models_bootstrap, protocol=args.protocol, out=args.out, fmt=args.format)), args.out)


def run_robot(args: argparse.Namespace) -> int:
    _checked(args)
    from server.reports.robot_study import RobotStudyReport, write_robot_study_report

    return _print(write_robot_study_report(RobotStudyReport(
        csv=args.csv, database_url=args.database_url, study=_study(args), curves=args.curves, behavior=args.behavior,
        status=None if args.all_participants else args.status, cohort=None if args.cohort == "all" else args.cohort,
        alpha=args.alpha, seed=args.seed, models=args.models, out=args.out, fmt=args.format)), args.out)


def run_live(args: argparse.Namespace) -> int:
    _checked(args)
    from server.reports.live import LiveReport, write_live_report

    return _print(write_live_report(LiveReport(
        behavior=args.behavior, csv=args.csv, database_url=args.database_url, sessions=tuple(args.session),
        alpha=args.alpha, out=args.out, fmt=args.format)), args.out)
