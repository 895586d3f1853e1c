"""`coachlab crowd`: drive simulated participants through a running study server."""

from __future__ import annotations

import argparse
import sys

from server.cli import UsageError, check_range

DOG_TRAINERS = ("policy-dependent", "policy-independent")
"""The dog study's simulated participants' feedback models (study.dog.trainers.TRAINERS), the first the
default; named here so that building the parser loads no numpy. `coachlab power --trainer` takes them too."""
ROBOT_TRAINERS = ("scripted", "quality", "advantage")
"""The robot study's simulated trainers, the first the default: the scripted trainer (study.robot.trainers)
or one whose presses follow the quality or the advantage of the decision judged (study.robot.press_judging)."""
TRAINERS_BY_KIND = {"dog": DOG_TRAINERS, "robot": ROBOT_TRAINERS}
"""Each study kind and the trainers `--trainer` may name for a study of that kind."""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "crowd", help="simulated participants through the real HTTP API",
        description="Register N simulated participants (platform 'direct', cohort synthetic) and take them through "
                    "the whole path. The dog study: every trial, tutorial included, with a policy-dependent or "
                    "policy-independent feedback model. The robot study (--study robot): practice, training over "
                    "the live socket with the scripted trainer (a person-like variation each; or one whose presses "
                    "follow the quality or the advantage of the decision judged), the test and the questionnaire.")
    p.add_argument("--url", required=True, help="the study server, e.g. http://127.0.0.1:8000")
    p.add_argument("--study", default="dog", metavar="SLUG",
                   help="which study: dog or robot (the default studies, default dog) or any study's slug")
    p.add_argument("--participants", type=int, required=True, metavar="N", help="how many to run")
    p.add_argument("--trainer", choices=DOG_TRAINERS + ROBOT_TRAINERS, default=None,
                   help="feedback model: dog policy-dependent (default) or policy-independent; robot scripted "
                        "(default), quality or advantage")
    p.add_argument("--concurrency", type=int, metavar="C", help="participants at once (default: dog 10, robot 4)")
    p.add_argument("--budget-seconds", type=float, metavar="S",
                   help="robot: each participant's training time, simulated s (default: the server's protocol)")
    p.add_argument("--practice-seconds", type=float, default=3.0, metavar="S",
                   help="robot: each participant's practice time (default 3)")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulated people (default 0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from study.crowd import CrowdError, study_kind

    check_range(args.participants, "--participants", 1)
    check_range(args.seed, "--seed", 0)
    url = args.url.rstrip("/")
    if not url.startswith(("http://", "https://")):
        raise UsageError(f"--url {args.url!r} must start with http:// or https://")
    try:
        args.kind = study_kind(url, args.study)
    except CrowdError as exc:
        raise UsageError(str(exc)) from None
    if args.concurrency is None:
        args.concurrency = 10 if args.kind == "dog" else 4
    check_range(args.concurrency, "--concurrency", 1)
    if args.trainer is None:
        args.trainer = TRAINERS_BY_KIND[args.kind][0]
    if args.trainer not in TRAINERS_BY_KIND[args.kind]:
        raise UsageError(f"--trainer {args.trainer} is not one of the {args.kind} study's: "
                         f"{', '.join(TRAINERS_BY_KIND[args.kind])}")
    if args.kind == "robot":
        return _robot(args, url, tqdm)
    from study.dog.crowd import run_crowd

    result = _with_bar(args, tqdm, CrowdError, lambda done: run_crowd(
        url, args.participants, trainer=args.trainer, concurrency=args.concurrency, seed=args.seed, on_done=done,
        study=args.study))
    split = ", ".join(f"{c} {n}" for c, n in result.by_condition.items())
    print(f"completed {result.completed}/{result.participants} participants ({split}) "
          f"[{args.trainer}]")
    print(f"{result.responses} responses in {result.seconds:.1f} s: {result.responses_per_s:.1f} responses/s "
          f"at concurrency {args.concurrency}")
    return _failures(result.errors)


def _with_bar(args: argparse.Namespace, tqdm, crowd_error, run):
    """run(on_done) with a progress bar on stderr; a server that cannot be used is a UsageError."""
    bar = tqdm(total=args.participants, unit="participant", file=sys.stderr, disable=args.no_progress or None)
    try:
        return run(lambda _outcome: bar.update())
    except crowd_error as exc:
        raise UsageError(str(exc)) from None
    finally:
        bar.close()


def _failures(errors) -> int:
    """The first few errors on stderr; exit 1 if any participant failed."""
    for error in errors[:5]:
        print(f"coachlab crowd: {error}", file=sys.stderr)
    if errors:
        print(f"coachlab crowd: {len(errors)} participants failed", file=sys.stderr)
        return 1
    return 0


def _robot(args: argparse.Namespace, url: str, tqdm) -> int:
    from study.crowd import CrowdError
    from study.robot_study.crowd import run_crowd

    if args.budget_seconds is not None:
        check_range(args.budget_seconds, "--budget-seconds", 5, 3600)
    check_range(args.practice_seconds, "--practice-seconds", 1, 600)
    result = _with_bar(args, tqdm, CrowdError, lambda done: run_crowd(
        url, args.participants, concurrency=args.concurrency, seed=args.seed, budget_seconds=args.budget_seconds,
        practice_seconds=args.practice_seconds, trainer=args.trainer, on_done=done, study=args.study))
    split = ", ".join(f"{a} {n}" for a, n in result.by_algorithm.items())
    print(f"completed {result.completed}/{result.participants} robot-study participants ({split}) "
          f"in {result.seconds:.1f} s at concurrency {args.concurrency} [{args.trainer}]")
    for algorithm, scores in sorted(result.scores.items()):
        print(f"{algorithm}: mean test score {sum(scores) / len(scores):.3f} over {len(scores)}")
    return _failures(result.errors)
