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

COMMANDS = ("serve", "study", "backup", "export", "report", "crowd", "power", "cliff", "robot", "replay")


class UsageError(Exception):
    """Bad input from the command line or a file it names: exit 2, one line."""


def check_range(value, flag: str, low, high=None) -> None:
    """Refuse a numeric flag outside [low, high] (high None: no upper bound) with a UsageError."""
    from study.checks import check_range as check

    try:
        check(flag, value, low, math.inf if high is None else high)
    except ValueError as e:
        raise UsageError(str(e)) from None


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
    from server.cli.report import legacy_argv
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
