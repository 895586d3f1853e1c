"""Where a press's credit lands: does the decision COACH credits deserve the press?

A diagnostic, not a learner. A training run is replayed with a trainer that keeps a
journal: every decision (the action, the right and wrong actions of its situation) and
every +1 / -1 (the motion judged, whether it was judged because the motion had just
changed, "onset", or as a reminder while it lasted, and the reaction delay). COACH
credits a press landing after decision i to decision i - d (d = 6) and, through the
0.95 trace, to the decisions before it. For each press we check that decision:

- `action_matches`: its action is the motion the trainer judged;
- `deserved`: it was right for a +1, wrong for a -1;
- `trace_deserved`: the share of the 0.95 trace's weight (within the bout) on decisions
  that deserved it.

`base_rate` is the share of all decisions that were right (for +1) or wrong (for -1):
a press whose credit "deserves it" no more often than this carries no information.
Only judge="events" (the default trainer) says which motion it judged.
"""

from __future__ import annotations

import numpy as np

from study.agents.realtime_coach import RealtimeCoachConfig
from study.experiments.robot import RunSettings, train
from study.trainers.robot import BEHAVIORS, Trainer, TrainerConfig

__all__ = ["JournalTrainer", "credit", "format_credit"]

DELAY_BINS = ((0.2, 0.4), (0.4, 0.6), (0.6, 0.8))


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
        self._judged: tuple[int | None, bool] = (None, False)

    def watch(self, gt, action, t_start, dt, target):
        good, bad = target(gt)
        self.steps.append((action, frozenset(good), frozenset(bad)))
        return super().watch(gt, action, t_start, dt, target)

    def _visible_motion(self, action, t, dt):
        before = self.seen_motion
        seen = super()._visible_motion(action, t, dt)
        self._judged = (seen, seen != before)
        return seen

    def react(self, t_event, value):
        queued = len(self.queue)
        super().react(t_event, value)
        if len(self.queue) > queued and abs(value) == 1.0:
            seen, onset = self._judged
            self._in_flight[self.last_press] = {"value": value, "seen": seen, "onset": onset,
                                                "delay": self.last_press - t_event}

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


def _score(steps, press, d: int, lam: float) -> dict | None:
    """The credited decision's checks for one press, or None if no decision d steps back exists in the bout."""
    i = press["landed_after"] - d
    if i < press["bout_start"]:
        return None
    sign_set = 1 if press["value"] > 0 else 2          # index of the right / wrong set in a step
    action, *sets = steps[i]
    deserved = [steps[j][0] in steps[j][sign_set] for j in range(i, press["bout_start"] - 1, -1)]
    w = lam ** np.arange(len(deserved))
    return {"action_matches": action == press["seen"], "deserved": action in sets[sign_set - 1],
            "trace_deserved": float(w @ np.asarray(deserved, float) / w.sum())}


def credit(behavior: str, seeds=range(5), seconds: float = 120.0) -> dict:
    """Replay COACH's training runs with a journal; shares per press value and kind (see the module docstring)."""
    if behavior not in BEHAVIORS:
        raise ValueError(f"unknown behavior {behavior!r}; known: {', '.join(BEHAVIORS)}")
    cfg = RealtimeCoachConfig()
    rows: dict[str, list[dict]] = {}
    right = wrong = judged = 0
    for seed in seeds:
        tr = train(RunSettings(behavior=behavior, algorithm="coach", seed=seed, seconds=seconds),
                   trainer_class=JournalTrainer).trainer
        with_answer = [(a, g, b) for a, g, b in tr.steps if g]
        judged += len(with_answer)
        right += sum(a in g for a, g, _ in with_answer)
        wrong += sum(a in b for a, _, b in with_answer)
        for press in tr.presses:
            s = _score(tr.steps, press, cfg.delay, cfg.lambdas[0])
            if s is None:
                continue
            s["delay"] = press["delay"]
            kind = f"{press['value']:+.0f} {'onset' if press['onset'] else 'reminder'}"
            rows.setdefault(kind, []).append(s)
    summary = {}
    for kind, rs in sorted(rows.items()):
        summary[kind] = {"presses": len(rs)} | {
            k: float(np.mean([r[k] for r in rs])) for k in ("action_matches", "deserved", "trace_deserved")}
        summary[kind]["deserved_by_delay"] = {
            f"{lo:g}-{hi:g}": (float(np.mean([r["deserved"] for r in rs if lo <= r["delay"] < hi + 1e-9]))
                               if any(lo <= r["delay"] < hi + 1e-9 for r in rs) else None)
            for lo, hi in DELAY_BINS}
    return {"behavior": behavior, "seeds": list(seeds), "seconds": seconds, "summary": summary,
            "base_rate": {"+1": right / judged if judged else None, "-1": wrong / judged if judged else None}}


def format_credit(results: list[dict]) -> str:
    """Markdown: one row per behaviour and press kind."""
    lines = ["| behaviour | press | presses | credited action = judged motion | credited decision deserves it "
             "| trace weight on deserving decisions | base rate | deserves it, delay 0.2-0.4 / 0.4-0.6 / 0.6-0.8 s |",
             "|---|---|---|---|---|---|---|---|"]
    for r in results:
        for kind, s in r["summary"].items():
            base = r["base_rate"][kind.split()[0]]
            by_delay = " / ".join("-" if v is None else f"{v:.2f}" for v in s["deserved_by_delay"].values())
            lines.append(f"| {r['behavior']} | {kind} | {s['presses']} | {s['action_matches']:.2f} | "
                         f"{s['deserved']:.2f} | {s['trace_deserved']:.2f} | {base:.2f} | {by_delay} |")
    return "\n".join(lines)
