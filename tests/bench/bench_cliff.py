"""Benchmark of `coachlab cliff`: the full default run, per pair, and what the caching buys.

Run: .venv/bin/python tests/bench/bench_cliff.py [--quick]
Prints wall-clock seconds and simulated steps per second. The machine's load average is
printed first: on a shared 2-core machine the figures are pessimistic.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from study.envs.grid import LAYOUTS
from study.experiments.cliff.run import CliffSettings, make_agent, run_cliff, run_pair, train
from study.trainers.cliff import ImprovementFeedback


def full_run(workers: int) -> None:
    began = time.process_time()
    result = run_cliff(CliffSettings(), workers=workers)
    cpu = time.process_time() - began
    steps = result.steps_simulated
    print(f"full default run, workers={workers}: {result.elapsed_s:6.1f} s wall, "
          f"{steps:,} steps, {steps / result.elapsed_s:,.0f} steps/s, "
          f"{result.solves:,} exact evaluations rebuilt" + ("" if workers > 1 else f", {cpu:.1f} s CPU"))


def per_pair(settings: CliffSettings) -> None:
    print(f"{'pair':24s} {'wall s':>7s} {'steps':>10s} {'steps/s':>10s}")
    for st in settings.strategies:
        for ag in settings.agents:
            t = time.perf_counter()
            steps, _ = run_pair(settings, st, ag)
            dt = time.perf_counter() - t
            print(f"{st + '/' + ag:24s} {dt:7.2f} {int(steps.sum()):10,d} {steps.sum() / dt:10,.0f}")


def caching(runs: int, episodes: int) -> None:
    """improvement/coach (lambda 0): Sherman-Morrison updates vs a fresh solve every step."""
    layout, settings = LAYOUTS["cliff"], CliffSettings(runs=runs)
    for label, local in (("Sherman-Morrison (default)", True), ("fresh solve every step", False)):
        agent = make_agent("coach", settings, layout.n_states)
        agent.local_update = local
        strategy = ImprovementFeedback(layout, agent, runs)
        t = time.perf_counter()
        steps = train(layout, agent, strategy, runs=runs, episodes=episodes, cap=1000,
                      rng=np.random.default_rng(0))
        dt = time.perf_counter() - t
        print(f"improvement/coach {runs} runs x {episodes} episodes, {label:28s}: {dt:6.2f} s, "
              f"{steps.sum() / dt:,.0f} steps/s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="skip the per-pair table")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    full_run(workers=min(2, os.cpu_count() or 1))
    full_run(workers=1)
    if not args.quick:
        per_pair(CliffSettings())
    caching(runs=99, episodes=30)


if __name__ == "__main__":
    main()
