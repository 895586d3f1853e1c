"""`coachlab crowd`: drive simulated participants through a running study server."""

from __future__ import annotations

import argparse
import sys

from server.cli import UsageError, check_range

TRAINERS = ("policy-dependent", "policy-independent")
"""The feedback models of study.trainers.dog (named here so the parser loads no numpy)."""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "crowd", help="simulated participants through the real HTTP API",
        description="Register N simulated participants (platform 'direct') and answer every trial, "
                    "tutorial included, with a policy-dependent or policy-independent feedback model.")
    p.add_argument("--url", required=True, help="the study server, e.g. http://127.0.0.1:8000")
    p.add_argument("--participants", type=int, required=True, metavar="N", help="how many to run")
    p.add_argument("--trainer", choices=TRAINERS, default="policy-dependent",
                   help="feedback model (default policy-dependent)")
    p.add_argument("--concurrency", type=int, default=10, metavar="C", help="participants at once (default 10)")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulated people (default 0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from study.crowd.dog import CrowdError, run_crowd

    check_range(args.participants, "--participants", 1)
    check_range(args.concurrency, "--concurrency", 1)
    url = args.url.rstrip("/")
    if not url.startswith(("http://", "https://")):
        raise UsageError(f"--url {args.url!r} must start with http:// or https://")
    bar = tqdm(total=args.participants, unit="participant", file=sys.stderr, disable=args.no_progress or None)
    try:
        result = run_crowd(url, args.participants, trainer=args.trainer, concurrency=args.concurrency,
                           seed=args.seed, on_done=lambda _outcome: bar.update())
    except CrowdError as exc:
        raise UsageError(str(exc)) from None
    finally:
        bar.close()
    split = ", ".join(f"{c} {n}" for c, n in result.by_condition.items())
    print(f"completed {result.completed}/{result.participants} participants ({split}) "
          f"[{args.trainer}]")
    print(f"{result.responses} responses in {result.seconds:.1f} s: {result.responses_per_s:.1f} responses/s "
          f"at concurrency {args.concurrency}")
    for error in result.errors[:5]:
        print(f"coachlab crowd: {error}", file=sys.stderr)
    if result.errors:
        print(f"coachlab crowd: {len(result.errors)} participants failed", file=sys.stderr)
        return 1
    return 0
