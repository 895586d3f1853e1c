"""Time of `coachlab power` with its defaults: 1,000 simulated studies at each of four sizes.

Runs the command in-process (as a user would, table included) and prints the wall
time, the CPU time and the load average beside it (the machine's 2 cores are
shared, so the wall time varies with what else runs). The issue's target is 30 s.

    .venv/bin/python tests/bench/bench_power.py [--reps 1000] [--participants 30,60,90,120] [--runs 3]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", default="1000")
    parser.add_argument("--participants", default="30,60,90,120")
    parser.add_argument("--trainer", default="policy-dependent")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    start = time.perf_counter()
    from server.cli import main as coachlab  # imports count: a user pays for them too

    imported = time.perf_counter() - start
    print(f"coachlab power --reps {args.reps} --participants {args.participants} --trainer {args.trainer}")
    print(f"imports: {imported:.2f} s")
    for run in range(args.runs):
        with open("/proc/loadavg") as handle:
            load = " ".join(handle.read().split()[:3])
        wall, cpu = time.perf_counter(), time.process_time()
        with contextlib.redirect_stdout(io.StringIO()) as table:
            code = coachlab(["power", "--reps", args.reps, "--participants", args.participants,
                             "--trainer", args.trainer, "--no-progress"])
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        assert code == 0
        print(f"run {run + 1}: {wall:.2f} s wall, {cpu:.2f} s CPU (load average before: {load})")
    print(table.getvalue())


if __name__ == "__main__":
    main()
