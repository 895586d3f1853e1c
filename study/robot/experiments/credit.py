"""Where a press's credit lands: does the decision COACH credits deserve the press?

A diagnostic, not a learner. A training run is replayed with a trainer that keeps a
journal: every decision (the action, the right and wrong actions of its situation) and
every +1 / -1 (the motion judged, whether it was judged because the motion had just
changed, "onset", or as a reminder while it lasted, or for dithering, and the reaction
delay). COACH credits a press landing after decision i to decision i - d (the agent's
delay) and, through its first trace, to the decisions before it. For each press we
check that decision:

- `action_matches`: its action is the motion the trainer judged;
- `deserved`: it was right for a +1, wrong for a -1;
- `trace_deserved`: the share of the 0.95 trace's decay weights (within the bout) on
  decisions that deserved it (a proxy: it ignores how large each decision's gradient is);
- `base_rate`: how often a decision in the credited decision's situation deserved it,
  over the whole run. A press that does not beat this tells the learner little.

Presses whose credited decision had no right answer (the trainer's "anything goes") are
left out. Only judge="events" (the default trainer) says which motion it judged.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from study.agents.realtime_coach import RealtimeCoachConfig
from study.checks import settings_from
from study.robot.experiments.train import RunSettings, train
from study.robot.trainers import DITHER, Trainer, TrainerConfig

__all__ = ["JournalTrainer", "score_press", "credit", "format_credit"]

DELAY_BINS = ((0.2, 0.4), (0.4, 0.6), (0.6, 0.8), (0.8, float("inf")))  # beyond 0.8: pushed back by min_gap


class JournalTrainer(Trainer):
    """The default trainer, keeping a journal of its decisions and of where each press landed."""

    def __init__(self, config: TrainerConfig = TrainerConfig(), rng=None):
        if config.judge != "events":
            raise ValueError("the credit journal needs judge='events' (the trainer must say what it judged)")
        super().__init__(config, rng)
        self.steps: list[tuple[int, frozenset, frozenset]] = []   # (action, right, wrong) per decision
        self.presses: list[dict] = []     # landed +1 / -1 presses
        self.bout_start = 0
        self._in_flight: dict[float, dict] = {}
        self._last_seen: tuple[int | None, bool] = (None, False)  # (motion judged, just changed)
        self._watching = 0.0  # start of the decision being judged: the moment a press reacts to

    def watch(self, gt, action, t_start, dt, target, motion=None):
        self._watching = t_start

        def noted(gt):
            good, bad = target(gt)
            self.steps.append((action, frozenset(good), frozenset(bad)))
            return good, bad
        return super().watch(gt, action, t_start, dt, noted, motion)

    def _visible_motion(self, action, t, dt, good, bad):
        before = self.seen_motion
        seen = super()._visible_motion(action, t, dt, good, bad)
        self._last_seen = (seen, seen != before)
        return seen

    def press(self, t, value):
        super().press(t, value)
        if abs(value) == 1.0:  # the +4 on arrival is the lure's, not a judgement of a motion
            seen, onset = self._last_seen
            self._in_flight[self.last_press] = {"value": value, "seen": seen, "onset": onset,
                                                "delay": self.last_press - self._watching}

    def due(self, now):
        landed = super().due(now)
        for t, _ in landed:
            press = self._in_flight.pop(t, None)
            if press is not None:
                self.presses.append(press | {"landed_after": len(self.steps) - 1, "bout_start": self.bout_start})
        return landed

    def pause(self):
        super().pause()
        self._in_flight.clear()
        self.bout_start = len(self.steps)


def score_press(steps, press: dict, d: int, lam: float) -> dict | None:
    """The credited decision's checks for one press; None if it has none (no decision d back in the bout,
    or no right answer in its situation)."""
    i = press["landed_after"] - d
    if i < press["bout_start"]:
        return None
    action, good, bad = steps[i]
    if not good:
        return None
    wanted = good if press["value"] > 0 else bad
    deserving = np.array([steps[j][0] in (steps[j][1] if press["value"] > 0 else steps[j][2])
                          for j in range(i, press["bout_start"] - 1, -1)], dtype=float)
    w = lam ** np.arange(len(deserving))
    return {"action_matches": action == press["seen"], "deserved": action in wanted,
            "trace_deserved": float(w @ deserving / w.sum()), "situation": good}


def situation_rates(steps) -> dict:
    """Per situation (its set of right actions): the share of its decisions that were right, and wrong."""
    n, right, wrong = Counter(), Counter(), Counter()
    for a, good, bad in steps:
        if good:
            n[good] += 1
            right[good] += a in good
            wrong[good] += a in bad
    return {g: (right[g] / n[g], wrong[g] / n[g]) for g in n}


def credit(behavior: str, seeds=range(5), seconds: float = 120.0, agent_config: dict | None = None,
           trainer_config: dict | None = None, robot_config: dict | None = None) -> dict:
    """Replay COACH's training runs with a journal; shares per press value and kind (see the module docstring).

    The configs override COACH's, the trainer's and the robot's settings, as in `coachlab robot table`."""
    agent_config, trainer_config = dict(agent_config or {}), dict(trainer_config or {})
    robot_config = dict(robot_config or {})
    cfg = settings_from(RealtimeCoachConfig, agent_config)
    rows: dict[str, list[dict]] = {}
    for seed in seeds:
        settings = RunSettings(behavior=behavior, algorithm="coach", seed=seed, seconds=seconds,
                               agent=agent_config, trainer=trainer_config, robot=robot_config)
        journal = train(settings, trainer_class=JournalTrainer).trainer
        rates = situation_rates(journal.steps)
        for press in journal.presses:
            s = score_press(journal.steps, press, cfg.delay, cfg.lambdas[0])
            if s is None:
                continue
            s["base_rate"] = rates[s.pop("situation")][0 if press["value"] > 0 else 1]
            s["delay"] = press["delay"]
            kind = "dithering" if press["seen"] == DITHER else "onset" if press["onset"] else "reminder"
            rows.setdefault(f"{press['value']:+.0f} {kind}", []).append(s)
    summary = {}
    for kind, rs in sorted(rows.items()):
        s = summary[kind] = {"presses": len(rs)}
        for k in ("action_matches", "deserved", "trace_deserved", "base_rate"):
            s[k] = float(np.mean([r[k] for r in rs]))
        s["deserved_by_delay"] = {}
        for lo, hi in DELAY_BINS:
            inside = [r["deserved"] for r in rs if lo <= r["delay"] < hi]
            s["deserved_by_delay"][f"{lo:g}-{hi:g}"] = float(np.mean(inside)) if inside else None
    return {"behavior": behavior, "seeds": list(seeds), "seconds": seconds, "agent_config": agent_config,
            "trainer_config": trainer_config, "robot_config": robot_config, "summary": summary}


def format_credit(results: list[dict]) -> str:
    """Markdown: one row per behaviour and press kind."""
    lines = ["| behaviour | press | presses | credited action = judged motion | credited decision deserves it "
             "| 0.95 trace's share deserving it | base rate (same situations) "
             "| deserves it, delay 0.2-0.4 / 0.4-0.6 / 0.6-0.8 / over 0.8 s |",
             "|---|---|---|---|---|---|---|---|"]
    for r in results:
        for kind, s in r["summary"].items():
            by_delay = " / ".join("-" if v is None else f"{v:.2f}" for v in s["deserved_by_delay"].values())
            lines.append(f"| {r['behavior']} | {kind} | {s['presses']} | {s['action_matches']:.2f} | "
                         f"{s['deserved']:.2f} | {s['trace_deserved']:.2f} | {s['base_rate']:.2f} | {by_delay} |")
    return "\n".join(lines)
