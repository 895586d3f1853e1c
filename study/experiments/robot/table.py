"""The case-study table: every behaviour x algorithm x seed, plus the unlearning scenario.

Runs are independent, so they are spread over worker processes. The markdown output
is what docs/results.md quotes.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from study.agents.realtime import ALGORITHMS
from study.experiments.robot.train import THRESHOLD, RunSettings, run, settings_changed
from study.experiments.robot.ceiling import ceiling
from study.experiments.robot.unlearning import unlearning
from study.trainers.robot import BEHAVIORS

__all__ = ["table", "format_table"]


def _train_one(settings: RunSettings) -> dict:
    r = run(settings)
    return {k: r[k] for k in ("behavior", "algorithm", "seed", "success", "learned", "feedback", "wall_seconds")}


def _unlearn_one(args) -> dict:
    algorithm, seed, agent_config = args
    return unlearning(algorithm, seed, agent_config=agent_config)


def table(seeds: int = 10, seconds: float = 120.0, workers: int = 2, behaviors=BEHAVIORS,
          algorithms=ALGORITHMS, agent_configs: dict | None = None, trainer_config: dict | None = None,
          first_seed: int = 0) -> dict:
    """All runs; returns {"runs": [...], "unlearning": [...], "summary": {...}, "wall_seconds"}.

    agent_configs: {"coach": {...}, "tamer": {...}} overrides of each learner's settings (also in the
    unlearning scenario); trainer_config: overrides of the training runs' TrainerConfig. The
    ceiling does not depend on either."""
    t0 = time.perf_counter()
    agent_configs = {a: dict((agent_configs or {}).get(a, {})) for a in algorithms}
    trainer_config = dict(trainer_config or {})
    jobs = [RunSettings(behavior=b, algorithm=a, seed=s, seconds=seconds, agent=agent_configs[a], trainer=trainer_config)
            for b in behaviors for a in algorithms for s in range(first_seed, first_seed + seeds)]
    ujobs = [(a, s, agent_configs[a]) for a in algorithms for s in range(first_seed, first_seed + seeds)]
    workers = max(1, min(workers, len(jobs), os.cpu_count() or 1))  # a pool forks all its workers up front
    with ProcessPoolExecutor(max_workers=workers) as pool:
        runs = list(pool.map(_train_one, jobs))
        unl = list(pool.map(_unlearn_one, ujobs))
        ceilings = dict(zip(behaviors, pool.map(ceiling, behaviors)))
    summary = {}
    for b in behaviors:
        for a in algorithms:
            rs = [r for r in runs if r["behavior"] == b and r["algorithm"] == a]
            summary[f"{b}/{a}"] = {"mean_success": float(np.mean([r["success"] for r in rs])),
                                   "learned": sum(r["learned"] for r in rs), "runs": len(rs)}
    for a in algorithms:
        us = [u for u in unl if u["algorithm"] == a]
        given = [u for u in us if u["single_reward_given"]]
        summary[f"unlearning/{a}"] = {"stayed_before": sum(u["before"] == "nothing" for u in us),
                                      "unlearned": sum(u["unlearned"] for u in given), "runs": len(us),
                                      "rewarded": len(given),
                                      "margin_fell": sum(u["stay_margin"]["after"] < u["stay_margin"]["before"]
                                                         for u in given)}
    return {"runs": runs, "unlearning": unl, "summary": summary, "ceiling": ceilings, "seeds": seeds, "seconds": seconds,
            "first_seed": first_seed, "threshold": THRESHOLD, "agent_configs": agent_configs, "trainer_config": trainer_config,
            "wall_seconds": round(time.perf_counter() - t0, 1)}


def format_table(result: dict) -> str:
    """Markdown: mean success and runs learned per behaviour and algorithm, then unlearning."""
    s = result["summary"]
    algs = sorted({k.split("/")[1] for k in s})
    changed = settings_changed({**result.get("agent_configs", {}), "trainer": result.get("trainer_config", {})})
    first = result.get("first_seed", 0)
    lines = [f"{result['seeds']} seeds ({first}-{first + result['seeds'] - 1}), {result['seconds']:g} simulated s of training each; "
             f"learned = success >= {result['threshold']:g}; "
             f"settings changed: {changed}.", "",
             "| behaviour | " + " | ".join(f"{a}: mean success | {a}: runs learned" for a in algs)
             + " | ceiling (fitted to the trainer's answers) |",
             "|---|" + "---|---|" * len(algs) + "---|"]
    for b in BEHAVIORS:
        if f"{b}/{algs[0]}" not in s:
            continue
        cells = []
        for a in algs:
            c = s[f"{b}/{a}"]
            cells += [f"{c['mean_success']:.2f}", f"{c['learned']}/{c['runs']}"]
        ceil = result.get("ceiling", {}).get(b)
        lines.append(f"| {b} | " + " | ".join(cells) + f" | {'-' if ceil is None else f'{ceil:.2f}'} |")
    lines += ["", "| unlearning | stayed with both objects before the single +1 | the +1 made staying less "
              "preferred | moved after it (unlearned) |", "|---|---|---|---|"]
    for a in algs:
        c = s.get(f"unlearning/{a}")
        if c:
            lines.append(f"| {a} | {c['stayed_before']}/{c['runs']} | {c['margin_fell']}/{c['rewarded']} "
                         f"| {c['unlearned']}/{c['rewarded']} |")
    lines += ["", f"wall time {result['wall_seconds']} s"]
    return "\n".join(lines)
