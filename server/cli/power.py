"""`coachlab power`: how many participants the dog study needs, by simulating it offline.

The orchestration lives here because it needs both sides and only the command line
may touch both: `study.dog.power` simulates whole studies (the protocol's
trials, the simulated participants of `study.dog.trainers`), and `analysis.dog.power`
runs on each simulated study the code `coachlab report` runs. With `--pilot`, the
simulated participants' parameters are first fitted to a pilot export by
`analysis.dog.feedback_models_report.fit_population`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from server.cli import UsageError, check_range, out_folder
from server.cli.crowd import DOG_TRAINERS

FIGURE_STEM = "power"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "power", help="power of the planned tests by sample size (simulated studies, no server)",
        description="Simulate the whole dog study many times per sample size with simulated participants "
                    "and report how often each planned test of `coachlab report` rejects.")
    p.add_argument("--protocol", metavar="FILE", help="study protocol JSON (default: the paper's)")
    p.add_argument("--participants", default="30,60,90,120", metavar="N,N,...",
                   help="total sample sizes, split evenly over the conditions (default 30,60,90,120)")
    p.add_argument("--reps", type=int, default=1000, help="simulated studies per size (default 1000)")
    p.add_argument("--trainer", choices=DOG_TRAINERS, default=DOG_TRAINERS[0],
                   help="feedback model of the simulated crowd (default policy-dependent)")
    p.add_argument("--pilot", metavar="DIR", help="fit the simulated participants to this export "
                                                  "(responses.csv, participants.csv) first, and print the fit")
    p.add_argument("--alpha", type=float, default=0.05, help="significance level (default .05)")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulation (default 0)")
    p.add_argument("--format", choices=("md", "json"), default="md", help="what to print (default md)")
    p.add_argument("--out", metavar="DIR", help="also write power.json and the figure power.png/.svg here")
    p.add_argument("--cluster", metavar="ADDRESS",
                   help="simulate the sizes on the Dask scheduler at ADDRESS (e.g. tcp://10.0.0.5:8786); the same results")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(handler=run)


def power_of_size(job):
    """One sample size: its simulated studies (seeded by its own SeedSequence) and the tests' rejection rates;
    the same wherever it runs (here, or on a --cluster worker)."""
    import numpy as np

    from analysis.dog.power import rejection_rates
    from study.dog.power import simulate_studies

    protocol, model, n, reps, seq, measure, alpha, alternatives = job
    studies = simulate_studies(protocol, model, n, reps, np.random.default_rng(seq),
                               only=(measure.phase, measure.episode, measure.step))
    measured = studies.measured(measure.phase, measure.episode, measure.step)
    return rejection_rates(measured, alpha=alpha, alternatives=alternatives)


def _sizes(text: str) -> list[int]:
    try:
        sizes = sorted({int(part) for part in text.split(",") if part.strip()})
    except ValueError:
        raise UsageError(f"--participants {text!r}: expected whole numbers separated by commas") from None
    if not sizes:
        raise UsageError("--participants: give at least one size")
    return sizes


def pilot_model(folder: str, protocol, trainer: str):
    """The simulator's FeedbackModel fitted to a pilot export, and the fit's numbers to print."""
    from analysis.dog.feedback_models_report import fit_population
    from server.reports.answers import pilot_answers
    from study.dog.trainers import model_for

    population, pooled = fit_population(pilot_answers(folder, protocol))
    fitted = {"task_weight": population.task_weight, "improvement_weight": population.improvement_weight,
              "gain_sigma": population.gain_sigma, "bias_sd": population.bias_sd,
              "noise_sd": population.noise_sd, "zero_rate": population.zero_rate,
              "snapper_share": population.snapper_share}
    bad = [k for k, v in fitted.items() if not (v == v and abs(v) != float("inf"))]
    if bad:
        raise UsageError(f"--pilot {folder}: cannot estimate {', '.join(bad)} from "
                         f"{population.participants} participants")
    if trainer == "policy-independent":
        fitted["improvement_weight"] = 0.0
    facts = {"participants": population.participants, "rho": pooled.rho, "pooled_lrt_pvalue": pooled.pvalue,
             "negative_weights": population.negative_weights, **fitted}
    return model_for(trainer, **fitted), facts


def _pilot_markdown(facts: dict) -> str:
    rows = "\n".join(f"| {k} | {v:.4g} |" for k, v in facts.items())
    return ("# Simulated participants fitted to the pilot\n\n| Parameter | Value |\n|---|---|\n" + rows
            + "\n\nThe spread of per-person estimates includes their estimation error, so gain_sigma and "
              "bias_sd are overestimated from a small pilot and the power below is conservative.\n\n")


def run(args: argparse.Namespace) -> int:
    sizes = _sizes(args.participants)
    check_range(args.reps, "--reps", 1)
    check_range(args.alpha, "--alpha", 1e-9, 0.5)
    check_range(args.seed, "--seed", 0)
    if args.out:
        out_folder(args.out)
    import numpy as np
    from tqdm import tqdm

    from analysis.dog.power import to_json, to_markdown
    from analysis.facts import facts_from
    from analysis.load import Measure
    from server.reports.answers import protocol_from
    from study.dog.trainers import model_for

    protocol = protocol_from(args.protocol)
    facts = facts_from(protocol.facts(), "the protocol's facts")  # what the report reads from study.json
    if sizes[0] < len(facts.conditions):
        raise UsageError(f"--participants: each size needs at least one participant per condition "
                         f"({len(facts.conditions)})")
    fitted = None
    if args.pilot:
        model, fitted = pilot_model(args.pilot, protocol, args.trainer)
    else:
        model = model_for(args.trainer)
    measure = Measure(episode=facts.final_episode, step=facts.first_step)
    bar = tqdm(total=len(sizes), unit="size", file=sys.stderr, disable=args.no_progress or None)
    jobs = [(protocol, model, n, args.reps, seq, measure, args.alpha, facts.alternatives)
            for n, seq in zip(sizes, np.random.SeedSequence(args.seed).spawn(len(sizes)))]
    try:
        if args.cluster:
            from study.cluster import ClusterError, runner

            try:
                with runner(args.cluster) as pool:
                    results = pool.map(power_of_size, jobs)
            except ClusterError as exc:
                raise UsageError(f"--cluster: {exc}") from None
            bar.update(len(jobs))
        else:
            results = []
            for job in jobs:
                results.append(power_of_size(job))
                bar.update()
    finally:
        bar.close()
    data = to_json(results, alpha=args.alpha, trainer=args.trainer, reps=args.reps, seed=args.seed,
                   protocol=args.protocol or "default", **({"pilot": fitted} if fitted else {}))
    if args.out:
        from analysis.plots import power_figure, save_figure

        try:
            out = Path(args.out)
            save_figure(power_figure(results, title=f"Power of the planned tests ({args.trainer} crowd, "
                                                    f"alpha = {args.alpha:g})"), out, FIGURE_STEM)
            (out / "power.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        except OSError as exc:
            raise UsageError(f"cannot write to {args.out}: {exc.strerror}") from None
    if args.format == "json":
        sys.stdout.write(json.dumps(data, indent=2) + "\n")
    else:
        sys.stdout.write((_pilot_markdown(fitted) if fitted else "")
                         + to_markdown(results, alpha=args.alpha, trainer=args.trainer))
    if args.out:
        print(f"wrote power.json, {FIGURE_STEM}.png and .svg to {args.out}", file=sys.stderr)
    return 0
