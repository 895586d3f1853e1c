"""Benchmark of `coachlab cliff`: the full default run, its split by strategy, and the compiled
loop against the plain numpy loop on the same small work.

Run: .venv/bin/python tests/bench/bench_cliff.py [--quick]
The machine's load average is printed first (on a shared machine the figures are
pessimistic). The full run is timed twice in a fresh process each: first with an empty
numba cache (what a fresh clone pays: compiling included), then with the cache that run
left. --quick skips the numpy loop's comparison.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from study.cliff.run import run_cliff, run_pair, train
from study.cliff.settings import CliffSettings

# the child runs the command and reports its own peak memory (threads included) on stderr
CHILD = ("import resource, sys; from server.cli import main; code = main(sys.argv[1:]); "
         "print('peak', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr); sys.exit(code)")


def full_run(label: str, cache: Path, workers: int) -> None:
    """`coachlab cliff` with the defaults in a fresh process: wall time, steps/s, peak memory."""
    with tempfile.TemporaryDirectory() as out:
        began = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", CHILD, "cliff", "--out", out, "--no-progress", "--format", "json",
                               "--workers", str(workers)], capture_output=True, text=True, check=True,
                              env={**os.environ, "NUMBA_CACHE_DIR": str(cache)})
        wall = time.perf_counter() - began
    import json

    summary = json.loads(done.stdout)
    peak_mb = int(done.stderr.split("peak")[-1]) / 1024
    steps = summary["steps_simulated"]
    print(f"full default run, {label}, workers={workers}: {wall:5.1f} s wall ({summary['elapsed_s']:.1f} s training), "
          f"{steps:,} steps, {steps / wall:,.0f} steps/s over the wall time, peak {peak_mb:.0f} MB")


def per_strategy(settings: CliffSettings) -> None:
    """The full run's pairs one after the other in this process (compiled code already loaded)."""
    run_pair(CliffSettings(runs=1, episodes=1), "improvement", "q")  # load the compiled code first
    print(f"{'pair':24s} {'wall s':>7s} {'steps':>11s} {'steps/s':>11s}")
    totals: dict[str, list[float]] = {}
    for st in settings.strategies:
        for ag in settings.agents:
            t = time.perf_counter()
            steps, _ = run_pair(settings, st, ag)
            dt = time.perf_counter() - t
            totals.setdefault(st, [0.0, 0])
            totals[st][0] += dt
            totals[st][1] += int(steps.sum())
            print(f"{st + '/' + ag:24s} {dt:7.2f} {int(steps.sum()):11,d} {steps.sum() / dt:11,.0f}")
    for st, (dt, n) in totals.items():
        print(f"{st + ' (all agents)':24s} {dt:7.2f} {n:11,d} {n / dt:11,.0f}")


def against_numpy_loop(settings: CliffSettings) -> None:
    """The same small work (same seed, same pairs) by the numpy loop and by the compiled one."""
    print(f"small work: {settings.runs} runs x {settings.episodes} episodes per pair, workers=1")
    print(f"{'strategy':12s} {'numpy s':>8s} {'compiled s':>10s} {'steps':>9s} {'numpy steps/s':>14s} "
          f"{'compiled steps/s':>17s} {'speed-up':>9s} same steps")
    for st in settings.strategies:
        one = CliffSettings(**{**settings.__dict__, "strategies": (st,)})
        t = time.perf_counter()
        plain = {ag: run_pair(one, st, ag, loop=train)[0] for ag in one.agents}
        t_plain = time.perf_counter() - t
        t = time.perf_counter()
        fast = run_cliff(one).steps
        t_fast = time.perf_counter() - t
        n = sum(int(s.sum()) for s in plain.values())
        same = [ag for ag in one.agents if np.array_equal(plain[ag], fast[f"{st}/{ag}"])]
        print(f"{st:12s} {t_plain:8.2f} {t_fast:10.3f} {n:9,d} {n / t_plain:14,.0f} "
              f"{sum(int(s.sum()) for s in fast.values()) / t_fast:17,.0f} {t_plain / t_fast:8.0f}x "
              f"{'all' if len(same) == len(one.agents) else ', '.join(same) or 'none'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="skip the numpy loop's comparison")
    args = parser.parse_args()
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    workers = min(2, os.cpu_count() or 1)
    with tempfile.TemporaryDirectory() as cache:
        full_run("empty numba cache (compiles)", Path(cache), workers)
        full_run("numba cache warm", Path(cache), workers)
        full_run("numba cache warm", Path(cache), 1)
    per_strategy(CliffSettings())
    if not args.quick:
        against_numpy_loop(CliffSettings(runs=10, episodes=10))
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} at the end")


if __name__ == "__main__":
    main()
