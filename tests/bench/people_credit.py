"""Issue 28's diagnostics for the person-like profiles: where their presses land, and what the greedy policy does.

`coachlab robot credit` journals the scripted trainer; a `Person` (study.robot.people) says nothing of which
motion a press was for, so this journals one: for every press, the motion it judged (`seen`, which may be
"shaking", DITHER, matching no action) and when it landed. Per press value it prints the share of presses
for shaking and for standing still, and how often the decisions COACH could credit hold the judged motion:
the share over the live reading's window (FIRST to LAST decisions back) and the decision 0.2 s and 0.5 s back.
--situations instead trains one run per seed and prints, over states from the behaviour's evaluation
placements (after up to 2 s of random actions), the greedy action per situation (its set of right actions).

    nice -n 15 .venv/bin/python tests/bench/people_credit.py --behavior follow --trainer punisher --seeds 3
    nice -n 15 .venv/bin/python tests/bench/people_credit.py --behavior follow --trainer balanced --seeds 1 \
        --situations [--with not-this] [--without advantage]
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter, defaultdict
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
import study.robot.experiments.train as training  # noqa: E402
from study.robot import scoring  # noqa: E402
from study.robot.people import PROFILES, Person  # noqa: E402
from study.robot.readings import pieces, settings_of  # noqa: E402
from study.robot.trainers import DITHER, TARGETS  # noqa: E402
from study.robot.turtlebot import ACTIONS, NOTHING, TurtleBotEnv  # noqa: E402


class JournalPerson(Person):
    """A Person that keeps every decision (time, action) and every press (landing time, value, motion judged)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.decisions, self.presses = [], []

    def watch(self, gt, action, t_start, dt, target, motion=None):
        self.decisions.append((t_start, action))
        return super().watch(gt, action, t_start, dt, target, motion)

    def react(self, t_event, value):
        n = len(self.queue)
        super().react(t_event, value)
        if len(self.queue) > n:
            self.presses.append((self.last_press, value, self.seen))


FIRST, LAST = settings_of(pieces("live"))["coach"]["window"]
"""The live reading's window: the decisions FIRST to LAST back."""


def journalled(profile, overrides=None, rng=None):
    return JournalPerson(replace(PROFILES[profile], **(overrides or {})), rng)


def press_shares(settings_of_seed, seeds) -> dict:
    """{value: {"presses": n, share name: share}} over the seeds' runs (see the module docstring)."""
    training.person = journalled  # train() builds its Person through this name
    sums = defaultdict(Counter)
    for seed in seeds:
        p = training.train(settings_of_seed(seed)).trainer
        times = np.array([t for t, _ in p.decisions])
        acts = np.array([a for _, a in p.decisions])
        for landed, value, seen in p.presses:
            i = int(np.searchsorted(times, landed))  # the first decision at or after the press
            if i < max(LAST, 15):
                continue
            s = sums[value]
            s["presses"] += 1
            s["for shaking"] += seen == DITHER
            s["for standing still"] += seen == NOTHING
            s["the live window holds it"] += float(np.mean(acts[i - LAST:i - FIRST + 1] == seen))
            s["0.2 s back is it"] += acts[i - 6] == seen
            s["0.5 s back is it"] += acts[i - 15] == seen
    return {v: {"presses": s["presses"], **{k: c / s["presses"] for k, c in s.items() if k != "presses"}}
            for v, s in sums.items()}


def greedy_by_situation(result, behavior: str, seed: int, scenes: int = 300) -> dict:
    """{right actions: Counter of greedy actions} over states near the evaluation's placements."""
    rng = np.random.default_rng(seed)
    env = TurtleBotEnv(config=result.settings.robot_config())
    out = defaultdict(Counter)
    for k in range(scenes):
        scoring.setup_episode(env, "follow" if behavior == "cylinder" else behavior, k, rng)
        for _ in range(int(rng.integers(0, 60))):
            env.advance(int(rng.integers(5)))
        good, _ = TARGETS[behavior](env.ground_truth())
        if good:
            key = "/".join(sorted(ACTIONS[a] for a in good))
            out[key][ACTIONS[int(np.argmax(result.agent.probs(env.features())))]] += 1
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--behavior", default="follow", choices=list(TARGETS))
    ap.add_argument("--trainer", default="rewarder", choices=list(PROFILES))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--seconds", type=float, default=180.0)
    ap.add_argument("--reading", default="live")
    ap.add_argument("--with", dest="with_", action="append", default=[])
    ap.add_argument("--without", action="append", default=[])
    ap.add_argument("--situations", action="store_true")
    args = ap.parse_args(argv)
    names = pieces(args.reading, args.with_, args.without)
    s = settings_of(names)

    def settings_of_seed(seed):
        return training.RunSettings(behavior=args.behavior, seed=seed, seconds=args.seconds, agent=s["coach"],
                                    robot=s["robot"], reading=args.reading, pieces=names, person=args.trainer)

    seeds = range(args.first_seed, args.first_seed + args.seeds)
    if not args.situations:
        for value, shares in sorted(press_shares(settings_of_seed, seeds).items(), reverse=True):
            print(f"{value:+.0f}: " + ", ".join(f"{k} {v:.2f}" if k != "presses" else f"{v} presses"
                                               for k, v in shares.items()))
        return 0
    for seed in seeds:
        result = training.train(settings_of_seed(seed))
        score = scoring.evaluate(result.agent, args.behavior, 8, seed=seed + 10_000,
                                 robot=result.settings.robot_config())
        print(f"seed {seed}: success {score['success']:.2f}, feedback {result.feedback}")
        for key, c in greedy_by_situation(result, args.behavior, seed).items():
            n = sum(c.values())
            print(f"  right {key} ({n} states): greedy " + ", ".join(f"{a} {m / n:.2f}" for a, m in c.most_common()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
