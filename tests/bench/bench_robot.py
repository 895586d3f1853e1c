"""Benchmark: milliseconds per robot decision step, stage by stage, and the realtime factor.

Run: .venv/bin/python tests/bench/bench_robot.py   (the machine's 2 cores are shared, so
figures taken while other work runs are pessimistic).
"""

import json
import time

from study.robot.experiments.bench import bench
from study.robot.experiments.train import RunSettings, run

if __name__ == "__main__":
    for algorithm in ("coach", "tamer"):
        r = bench(steps=5000, algorithm=algorithm)
        ms = r["ms_per_step"]
        parts = ms["physics"] + ms["camera"] + ms["features"] + ms["agent"]
        print(algorithm, json.dumps(r), f"(stages add up to {parts / ms['total']:.2f} of the total)")
    t0 = time.perf_counter()
    r = run(RunSettings(behavior="follow", algorithm="coach", seconds=120.0, seed=0))
    print(f"train 120 simulated s + score 8 episodes (follow, coach): {time.perf_counter() - t0:.2f} s wall")
