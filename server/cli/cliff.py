"""`coachlab cliff`: the paper's update-rule comparison (Figure 3) in the cliff world.

Writes steps.csv, summary.json, settings.json and figure.png/.svg into --out and prints
the summary table (markdown or JSON) on stdout; a progress bar runs on stderr.
"""

from __future__ import annotations

import json
import os
import sys

from server.cli import UsageError, check_range, out_folder

# numpy, gymnasium and the experiment load inside the handler, so that building the
# parser (every `coachlab` command does) stays fast. Options left out take the
# defaults of study.cliff.settings.CliffSettings, which also validates the names;
# the defaults quoted in the help are checked against it in the tests.

COLUMNS = ("median_first", "median_last", "median_last10", "mean_last10", "never_improved_frac", "fail_last_frac")


def register(subparsers) -> None:
    p = subparsers.add_parser("cliff", help="Q-learning, TAMER and COACH under three simulated trainers (the paper's Figure 3)",
                              description=__doc__)
    p.add_argument("--runs", type=int, help="independent runs per pair (default 99)")
    p.add_argument("--episodes", type=int, help="episodes per run (default 100)")
    p.add_argument("--cap", type=int, help="steps after which an episode ends (default 1000)")
    p.add_argument("--agents", help="comma list of q, tamer, tamer-text, tamer-regression, coach, coach-<lambda> "
                                    "(default q,tamer,coach,coach-0.9)")
    p.add_argument("--strategies", help="comma list of task, action, improvement (default all three)")
    p.add_argument("--seed", type=int, help="root seed (default 0)")
    p.add_argument("--out", default="results/cliff", help="output folder (default results/cliff)")
    p.add_argument("--format", choices=("md", "json"), default="md", help="summary on stdout (default md)")
    p.add_argument("--tamer-reading", metavar="READING",
                   help="update of agent 'tamer': regression R_H += a (f - R_H) (the authors' code, default), "
                        "text R_H += a f (the paper's words)")
    p.add_argument("--action-reading", metavar="READING",
                   help="optimal moves for action feedback: text (shortest safe path, default) "
                        "or code (authors' rule)")
    p.add_argument("--q-epsilon", type=float,
                   help="Q-learning epsilon-greedy exploration; 0 = the paper's greedy rule (default 0)")
    p.add_argument("--plus-reward", action="store_true", default=None,
                   help="Q-learning and COACH also receive the task reward with action/improvement feedback, "
                        "as in the authors' HumanFeedbackEnvironment")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                   help="threads to spread the pairs over (default: up to 2); results do not depend on it")
    p.add_argument("--cluster", metavar="ADDRESS",
                   help="run the pairs on the Dask scheduler at ADDRESS (e.g. tcp://10.0.0.5:8786); the same results")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)


def _names(text: str, flag: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise UsageError(f"{flag} {text!r}: give at least one name")
    return names


def settings_from_args(args):
    """The CliffSettings the options ask for; an option not given keeps the settings' default."""
    from study.cliff.settings import CliffSettings

    given = {"runs": args.runs, "episodes": args.episodes, "cap": args.cap, "seed": args.seed,
             "agents": None if args.agents is None else _names(args.agents, "--agents"),
             "strategies": None if args.strategies is None else _names(args.strategies, "--strategies"),
             "tamer_reading": args.tamer_reading, "action_reading": args.action_reading,
             "q_epsilon": args.q_epsilon, "plus_reward": args.plus_reward}
    try:
        return CliffSettings(**{k: v for k, v in given.items() if v is not None})
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def markdown_table(summary: dict) -> str:
    lines = ["| strategy/agent | " + " | ".join(COLUMNS) + " |", "|---" * (len(COLUMNS) + 1) + "|"]
    for key, row in summary.items():
        if isinstance(row, dict):
            cells = [f"{row[c]:.2f}" if c.endswith("frac") else f"{row[c]:.4g}" for c in COLUMNS]
            lines.append(f"| {key} | " + " | ".join(cells) + " |")
    lines.append(f"\n{summary['steps_simulated']:,} steps simulated in {summary['elapsed_s']:.1f} s")
    return "\n".join(lines)


def run(args) -> int:
    from tqdm import tqdm

    from study.cliff.output import summarize, write_results
    from study.cliff.run import run_cliff

    check_range(args.workers, "--workers", 1)
    settings = settings_from_args(args)
    out = out_folder(args.out)
    total = settings.runs * settings.episodes * len(settings.agents) * len(settings.strategies)
    from study.cluster import ClusterError

    with tqdm(total=total, unit="ep", file=sys.stderr, disable=args.no_progress, desc="cliff") as bar:
        try:
            result = run_cliff(settings, progress=bar.update, workers=args.workers, cluster=args.cluster)
        except ClusterError as exc:
            raise UsageError(f"--cluster: {exc}") from None
    try:
        write_results(result, out)
    except OSError as exc:
        raise UsageError(f"cannot write to {out}: {exc.strerror}") from None
    summary = summarize(result)
    print(json.dumps(summary, indent=2) if args.format == "json" else markdown_table(summary))
    return 0
