"""The `coachlab` console script: one thin subcommand per module in this folder.

Each module exposes `register(subparsers)`, which adds its parser and sets
`handler(args) -> int`. Handlers call library functions and return the exit code:
0 on success, 2 on bad input (with a one-line reason on stderr, see `fail`).
"""

from __future__ import annotations

import argparse
import math
import importlib
import sys

COMMANDS = ("serve", "backup", "export", "report", "crowd", "power", "cliff", "robot", "replay")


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


def fail(reason: str) -> int:
    print(f"coachlab: error: {reason}", file=sys.stderr)
    return 2


class Parser(argparse.ArgumentParser):
    """argparse, but a refused command line is one line on stderr (exit 2) instead of the usage and the error:
    the house rule for bad input. Every subcommand's parser is one of these (add_subparsers makes its kind)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}; see {self.prog} --help\n")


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
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except UsageError as exc:
        return fail(str(exc))
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
