"""The case-study table: every behaviour x algorithm x seed, plus the unlearning scenario.

Runs are independent, so they are spread over worker processes, or over a Dask cluster's
workers (`cluster`: its scheduler's address; study.cluster), with the same results. The markdown output
is what docs/results.md quotes. `ablation` runs the table's training runs once per
single change of a reading (study.robot.readings: one piece added to or taken from it).
"""

from __future__ import annotations

import time

import numpy as np

from study.checks import settings_from
from study.cluster import runner
from study.robot.experiments.ceiling import ceiling
from study.robot.experiments.train import (
    THRESHOLD,
    RunSettings,
    run,
    settings_changed,
    settings_label,
)
from study.robot.experiments.unlearning import unlearning
from study.robot.learners import ALGORITHMS
from study.robot.readings import ABLATED, READINGS, pieces, settings_of
from study.robot.trainers import BEHAVIORS
from study.robot.turtlebot import RobotConfig

__all__ = ["table", "format_table", "ablation", "format_ablation"]


def _train_one(settings: RunSettings) -> dict:
    r = run(settings)
    return {k: r[k] for k in ("behavior", "algorithm", "seed", "success", "learned", "feedback", "wall_seconds")}


def _unlearn_one(args) -> dict:
    algorithm, seed, agent_config, robot = args
    return unlearning(algorithm, seed, agent_config=agent_config, robot=robot)


def _ceiling_one(args) -> float:
    behavior, robot = args
    return ceiling(behavior, robot=robot)


def _jobs(behaviors, algorithms, seeds, first_seed, seconds, configs, trainer_config, reading, names,
          person="scripted") -> list[RunSettings]:
    return [RunSettings(behavior=b, algorithm=a, seed=s, seconds=seconds, agent=configs[a], trainer=trainer_config,
                        robot=configs["robot"], reading=reading, pieces=tuple(names), person=person)
            for b in behaviors for a in algorithms for s in range(first_seed, first_seed + seeds)]


def _summary(runs, behaviors, algorithms) -> dict:
    summary = {}
    for b in behaviors:
        for a in algorithms:
            rs = [r for r in runs if r["behavior"] == b and r["algorithm"] == a]
            summary[f"{b}/{a}"] = {"mean_success": float(np.mean([r["success"] for r in rs])),
                                   "learned": sum(r["learned"] for r in rs), "runs": len(rs)}
    return summary


def table(seeds: int = 10, seconds: float = 120.0, workers: int = 2, behaviors=BEHAVIORS,
          algorithms=ALGORITHMS, agent_configs: dict | None = None, trainer_config: dict | None = None,
          first_seed: int = 0, reading: str = "paper", with_=(), without=(), robot_config: dict | None = None,
          person: str = "scripted", unlearning_runs: bool = True, cluster: str | None = None,
          ceiling_fit: bool = True) -> dict:
    """All runs; returns {"runs": [...], "unlearning": [...], "summary": {...}, "wall_seconds"}.

    reading, with_, without: the reading's pieces (study.robot.readings); agent_configs ({"coach": {...},
    "tamer": {...}}) and robot_config override fields of the learners' and the robot's settings on
    top of them (also in the unlearning scenario); trainer_config: overrides of the training runs'
    TrainerConfig (or, with `person`, a study.robot.people profile's PersonConfig); unlearning_runs=False leaves
    out the unlearning scenario (its own trainer: the same whoever trains). The ceiling depends on the robot's
    settings only (ceiling_fit=False leaves it out: "-" in the table). `cluster`: a Dask scheduler's address to run on instead of `workers` local processes."""
    t0 = time.perf_counter()
    names = pieces(reading, with_, without)
    configs = settings_of(names, {**(agent_configs or {}), "robot": robot_config or {}})
    trainer_config = dict(trainer_config or {})
    robot = settings_from(RobotConfig, configs["robot"])
    jobs = _jobs(behaviors, algorithms, seeds, first_seed, seconds, configs, trainer_config, reading, names, person)
    ujobs = [(a, s, configs[a], robot) for a in algorithms for s in range(first_seed, first_seed + seeds)
             if unlearning_runs]
    with runner(cluster, workers, len(jobs)) as pool:
        runs = pool.map(_train_one, jobs)
        unl = pool.map(_unlearn_one, ujobs)
        ceilings = dict(zip(behaviors, pool.map(_ceiling_one, [(b, robot) for b in behaviors]))) if ceiling_fit else {}
    summary = _summary(runs, behaviors, algorithms)
    for a in algorithms if unl else ():
        us = [u for u in unl if u["algorithm"] == a]
        given = [u for u in us if u["single_reward_given"]]
        summary[f"unlearning/{a}"] = {"stayed_before": sum(u["before"] == "nothing" for u in us),
                                      "unlearned": sum(u["unlearned"] for u in given), "runs": len(us),
                                      "rewarded": len(given),
                                      "margin_fell": sum(u["stay_margin"]["after"] < u["stay_margin"]["before"]
                                                         for u in given)}
    return {"runs": runs, "unlearning": unl, "summary": summary, "ceiling": ceilings, "seeds": seeds, "seconds": seconds,
            "first_seed": first_seed, "threshold": THRESHOLD, "reading": reading, "pieces": list(names),
            "agent_configs": {a: configs[a] for a in algorithms}, "robot_config": configs["robot"],
            "trainer_config": trainer_config, "person": person, "wall_seconds": round(time.perf_counter() - t0, 1)}


def _label(result: dict) -> str:
    return settings_label(result.get("reading", "paper"), result.get("pieces", []),
                          {**result.get("agent_configs", {}), "robot": result.get("robot_config", {}),
                           "trainer": result.get("trainer_config", {})}) + (
        f"; trainer {result['person']}" if result.get("person", "scripted") != "scripted" else "")


def format_table(result: dict) -> str:
    """Markdown: mean success and runs learned per behaviour and algorithm, then unlearning."""
    s = result["summary"]
    algs = sorted({k.split("/")[1] for k in s})
    first = result.get("first_seed", 0)
    lines = [f"{result['seeds']} seeds ({first}-{first + result['seeds'] - 1}), {result['seconds']:g} simulated s of training each; "
             f"learned = success >= {result['threshold']:g}; "
             f"settings: {_label(result)}.", "",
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


def _toggles(reading: str) -> list[tuple[str, tuple, tuple]]:
    """(label, with_, without) for the reading itself and each single piece of ABLATED[reading] added to or
    taken from it."""
    own = READINGS[reading]
    return [(reading, (), ())] + [(f"-{n}", (), (n,)) if n in own else (f"+{n}", (n,), ()) for n in ABLATED[reading]]


def ablation(reading: str = "paper", seeds: int = 10, seconds: float = 120.0, workers: int = 2, behaviors=BEHAVIORS,
             algorithms=("coach",), agent_configs: dict | None = None, trainer_config: dict | None = None,
             first_seed: int = 0, robot_config: dict | None = None, person: str = "scripted",
             cluster: str | None = None) -> dict:
    """The training runs of `table` for the reading and for each single change of it (no unlearning, no ceiling).

    Returns {"variants": [{"label", "with", "without", "summary"}], ...}; the other arguments as for `table`."""
    t0 = time.perf_counter()
    trainer_config = dict(trainer_config or {})
    variants, jobs = [], []
    for label, with_, without in _toggles(reading):
        names = pieces(reading, with_, without)
        configs = settings_of(names, {**(agent_configs or {}), "robot": robot_config or {}})
        batch = _jobs(behaviors, algorithms, seeds, first_seed, seconds, configs, trainer_config, reading, names, person)
        variants.append({"label": label, "with": list(with_), "without": list(without), "n": len(batch)})
        jobs += batch
    with runner(cluster, workers, len(jobs)) as pool:
        runs = pool.map(_train_one, jobs)
    start = 0
    for v in variants:
        n = v.pop("n")
        v["summary"] = _summary(runs[start:start + n], behaviors, algorithms)
        start += n
    return {"reading": reading, "variants": variants, "seeds": seeds, "first_seed": first_seed, "seconds": seconds,
            "threshold": THRESHOLD, "behaviors": list(behaviors), "algorithms": list(algorithms),
            "agent_configs": dict(agent_configs or {}), "robot_config": dict(robot_config or {}),
            "trainer_config": trainer_config, "person": person, "wall_seconds": round(time.perf_counter() - t0, 1)}


def format_ablation(result: dict) -> str:
    """Markdown: one row per variant (with the command that reruns it alone), one column per behaviour."""
    behaviors, first, n = result["behaviors"], result["first_seed"], result["seeds"]
    extra = settings_changed({**result["agent_configs"], "robot": result["robot_config"],
                              "trainer": result["trainer_config"]})
    if result.get("person", "scripted") != "scripted":
        extra += f"; trainer {result['person']}"
    lines = [f"{n} seeds ({first}-{first + n - 1}), {result['seconds']:g} simulated s each; mean success (runs "
             f"learned) per behaviour; single changes of the {result['reading']} reading; other settings changed: "
             f"{extra}.", ""]
    for a in result["algorithms"]:
        lines += [f"| {a}: change | command (add the table's other flags) | " + " | ".join(behaviors) + " |",
                  "|---|---|" + "---|" * len(behaviors)]
        base = result["variants"][0]["summary"]
        best = {b: (0.0, "-") for b in behaviors}
        for v in result["variants"]:
            flags = [f"--with {x}" for x in v["with"]] + [f"--without {x}" for x in v["without"]]
            cells = []
            for b in behaviors:
                c = v["summary"][f"{b}/{a}"]
                cells.append(f"{c['mean_success']:.2f} ({c['learned']}/{c['runs']})")
                delta = c["mean_success"] - base[f"{b}/{a}"]["mean_success"]
                if abs(delta) > abs(best[b][0]):
                    best[b] = (delta, v["label"])
            command = " ".join(["coachlab robot table --reading", result["reading"], *flags])
            lines.append(f"| {v['label']} | `{command}` | " + " | ".join(cells) + " |")
        lines += ["", f"{a}: the single change that moves each behaviour most: "
                  + "; ".join(f"{b} {lab} ({d:+.2f})" for b, (d, lab) in best.items()) + "."]
    lines += ["", f"wall time {result['wall_seconds']} s"]
    return "\n".join(lines)
