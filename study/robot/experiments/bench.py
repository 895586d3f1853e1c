"""How fast one robot decision step is, stage by stage (median ms over many steps).

Stages: physics (pymunk substeps for one 33 ms decision), camera (ray-cast label map
and colours), features (the paper's pipeline), agent (Real-time COACH act + learn),
total (the whole loop, timed end to end). realtime_factor = 33 ms / total.
"""

from __future__ import annotations

import time

import numpy as np

from study.robot.learners import make_agent
from study.robot.turtlebot import TurtleBotEnv

__all__ = ["bench"]


def bench(steps: int = 3000, seed: int = 0, algorithm: str = "coach") -> dict:
    """Median milliseconds per stage over `steps` decisions of a sampling agent in a full scene."""
    env = TurtleBotEnv()
    env.reset(seed=seed)
    agent = make_agent(algorithm, np.random.default_rng(seed))
    rng = np.random.default_rng(seed + 1)
    clock = time.perf_counter
    stages = {k: np.empty(steps) for k in ("physics", "camera", "features", "agent", "total")}
    x = env.features()
    for i in range(steps):
        t0 = clock()
        a = agent.act(x)
        fb = [(env.time, 1.0)] if rng.random() < 0.1 else []
        t1 = clock()
        env.simulate(a)
        t2 = clock()
        env.observe()
        t3 = clock()
        x = env.features()
        t4 = clock()
        agent.learn(fb, env.time)
        t5 = clock()
        stages["physics"][i] = t2 - t1
        stages["camera"][i] = t3 - t2
        stages["features"][i] = t4 - t3
        stages["agent"][i] = (t1 - t0) + (t5 - t4)
        stages["total"][i] = t5 - t0
        if i % 300 == 299:  # keep the robot in the arena's middle, as the trainer would
            env.reset(seed=seed + i)
            x = env.features()
    ms = {k: round(float(np.median(v)) * 1000, 4) for k, v in stages.items()}
    return {"ms_per_step": ms, "realtime_factor": round(env.dt * 1000 / ms["total"], 1),
            "steps": steps, "algorithm": algorithm}


def format_bench(r: dict) -> str:
    """Markdown: median milliseconds per decision for each stage, and the realtime factor."""
    rows = [f"| {k} | {v:.4f} |" for k, v in r["ms_per_step"].items()]
    return "\n".join(["| stage | ms per step (median) |", "|---|---|", *rows, "",
                      f"realtime factor: {r['realtime_factor']:g}x (33 ms of simulated time per decision)"])
