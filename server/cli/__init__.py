"""The `coachlab` console script: one thin subcommand per module in this folder.

Each module exposes `register(subparsers)`, which adds its parser and sets
`handler(args) -> int`. Handlers call library functions and return the exit code:
0 on success, 2 on bad input (with a one-line reason on stderr, see `fail`).
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys

REPORTS = ("dog", "robot", "live")
"""The reports of `coachlab report` (server/cli/report.py)."""

COMMANDS = ("serve", "study", "token", "backup", "export", "report", "crowd", "power", "cliff", "robot", "replay")


DATABASE_URL_HELP = "SQLAlchemy URL (default $COACHLAB_DATABASE_URL or sqlite:///data/coachlab.db)"


def database_url_after_action() -> argparse.ArgumentParser:
    """A parent parser for the actions of `study` and `token`: `--database-url` after the action too
    (`coachlab study open pilot --database-url URL`), as people type it; given before, it is kept (SUPPRESS)."""
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument("--database-url", default=argparse.SUPPRESS, help=DATABASE_URL_HELP)
    return parent


class UsageError(Exception):
    """Bad input from the command line or a file it names: exit 2, one line."""


def check_range(value, flag: str, low, high=None) -> None:
    """Refuse a numeric flag outside [low, high] (high None: no upper bound) with a UsageError."""
    from study.checks import check_range as check

    try:
        check(flag, value, low, math.inf if high is None else high)
    except ValueError as e:
        raise UsageError(str(e)) from None


def out_folder(text, flag: str = "--out"):
    """The output folder a flag names, made now: a place where nothing can be written is refused before the
    work, not after it."""
    from pathlib import Path

    out = Path(text)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        reason = "it exists and is not a folder" if isinstance(exc, FileExistsError) else exc.strerror
        raise UsageError(f"{flag} {text}: cannot make the folder ({reason})") from None
    return out


class Parser(argparse.ArgumentParser):
    """argparse, but a bad command line is a UsageError (one line, exit 2) naming where to look."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.set_defaults(command_prog=self.prog)  # the deepest subcommand's wins: its --help is the one to read

    def parse_args(self, args=None, namespace=None):
        parsed, extra = self.parse_known_args(args, namespace)
        if extra:
            raise UsageError(f"unrecognized arguments: {' '.join(extra)} (`{parsed.command_prog} --help` lists the options)")
        return parsed

    def error(self, message: str):
        raise UsageError(f"{message} (`{self.prog} --help` lists the options)")


def legacy_argv(argv: list[str]) -> list[str]:
    """`report --study X ...` -> `report X ...`, and `report ...` without a report -> `report dog ...`: the
    spellings of earlier versions, which posted scripts and notes still use."""
    if not argv or argv[0] != "report" or (len(argv) > 1 and argv[1] in REPORTS + ("-h", "--help")):
        return argv
    rest, study = list(argv[1:]), "dog"
    for i, word in enumerate(rest):
        if word == "--study" and i + 1 < len(rest):
            study = rest[i + 1]
            del rest[i:i + 2]
            break
        if word.startswith("--study="):
            study = word.partition("=")[2]
            del rest[i]
            break
    return ["report", study, *rest]


def fail(reason: str) -> int:
    print(f"coachlab: error: {reason}", file=sys.stderr)
    return 2


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="coachlab",
        description="CoachLab: human-feedback RL studies after COACH (ICML 2017).",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"server.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"server.cli.{name}":
                raise
            continue  # a command still being built
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    from server.reports.sources import ReportError

    try:
        args = build_parser().parse_args(legacy_argv(sys.argv[1:] if argv is None else list(argv)))
        return int(args.handler(args) or 0)
    except (UsageError, ReportError) as exc:
        return fail(str(exc))
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
