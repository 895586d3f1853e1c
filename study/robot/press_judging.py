"""What a press says about the robot's decision: its quality (TAMER's reading) or its advantage (COACH's).

The behaviour's target (study.robot.trainers.TARGETS) says which actions are right and
which wrong in a scene; the quality of action b there is

    q(s, b) = +1 if b is right, -1 if b is wrong, 0 if it is neither ("anything goes")

and its advantage over the robot's current policy pi is

    A(s, b) = q(s, b) - sum_c pi(c | s) q(s, c).

TAMER learns a model of the trainer's reward, so it reads a press as the quality of the
action credited; COACH reads a press as the policy's advantage, so a press says how much
better the action was than what the robot does anyway. `quality_of` computes q for every
action of a scene; `ModelTrainer` is a simulated person whose presses follow one of the
two, for checking that the analysis (analysis.live.press_models) tells them apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from study.checks import check_choice, check_pair, check_range
from study.robot.trainers import Trainer, TrainerConfig
from study.robot.turtlebot import ACTIONS

__all__ = ["MODELS", "quality_of", "advantage_of", "ModelTrainerConfig", "ModelTrainer"]

MODELS = ("quality", "advantage")


def quality_of(target, scene: dict) -> np.ndarray:
    """q(s, b) for every action b (in ACTIONS order) in the scene's ground truth, by the behaviour's target."""
    good, bad = target(scene)
    return np.array([1.0 if b in good else -1.0 if b in bad else 0.0 for b in range(len(ACTIONS))])


def advantage_of(quality: np.ndarray, probs, action: int) -> float:
    """A(s, a) = q(s, a) - sum_b pi(b|s) q(s, b)."""
    return float(quality[action] - np.dot(np.asarray(probs, dtype=float), quality))


@dataclass(frozen=True)
class ModelTrainerConfig:
    """A simulated person whose presses follow the quality or the advantage of the decision they judge."""

    model: str = "advantage"
    """"quality" (TAMER's reading) or "advantage" (COACH's reading)."""
    looks_per_second: float = 3.0
    """How often the person judges the decision on show (at random moments)."""
    slope: float = 4.0
    """The chance of +1 (rather than -1) for a judged value x is 1 / (1 + exp(-slope x))."""
    delay: tuple[float, float] = (0.2, 0.2)
    """Reaction delay range, s (uniform): when the press lands after the moment judged. The default
    lands where both learners credit it (COACH: d = 6 decisions back; TAMER's window starts 0.2 s
    back), so the decision credited is the decision judged; a person's spread of reaction times
    (the scripted trainer's 0.2-0.8 s) credits another decision, on a robot that draws a new action
    every 33 ms (docs/robot-study.md measures what that does to the press models)."""
    min_gap: float = 0.15
    """Fastest the person presses, s."""

    def __post_init__(self):
        check_choice("model", self.model, MODELS)
        check_range("looks_per_second", self.looks_per_second, 0.0, 30.0, above_low=True)
        check_range("slope", self.slope, 0.0, 100.0)
        check_pair("delay", self.delay)
        check_range("delay[0]", self.delay[0], 0.0, 10.0)
        check_range("delay[1]", self.delay[1], self.delay[0], 10.0)
        check_range("min_gap", self.min_gap, 0.0, 60.0)


class ModelTrainer(Trainer):
    """At random looks, judge the decision on show by its quality or its advantage x (the robot's
    policy as the page's probability bars show it) and press with probability min(1, |x|): nothing
    where the reading says the action is as good as any, most where it says the most. The press is
    +1 with probability 1 / (1 + exp(-slope x)), else -1, and lands a reaction delay later.
    Pausing, the press queue and the lure's +4 are the scripted trainer's (study.robot.trainers)."""

    def __init__(self, config: ModelTrainerConfig = ModelTrainerConfig(), rng: np.random.Generator | None = None):
        super().__init__(TrainerConfig(delay=config.delay, min_gap=config.min_gap), rng)
        self.model_config = config

    def watch(self, gt: dict, action: int, t_start: float, dt: float, target, motion: int | None = None,
              probs=None) -> bool | None:
        """Judge the decision that just started at t_start under `probs` (the policy it was drawn from)."""
        cfg = self.model_config
        q = quality_of(target, gt)
        if self.rng.random() < cfg.looks_per_second * dt:
            x = q[action] if cfg.model == "quality" else advantage_of(q, probs, action)
            if self.rng.random() < min(1.0, abs(x)):
                plus = self.rng.random() < 1.0 / (1.0 + math.exp(-cfg.slope * x))
                self.react(t_start, 1.0 if plus else -1.0)
        return None if not q.any() else bool(q[action] > 0)


@dataclass(frozen=True)
class JudgedPress:
    """One press in a replayed log: where it was applied, its value, the decision credited and the
    learner's policy there as it reported it (Credit.probs)."""

    step: int
    value: float
    credited_step: int | None
    probs: tuple[float, ...] | None


@dataclass(frozen=True)
class JudgedLog:
    """Every decision of a replayed session, judged by a behaviour's target, and its presses."""

    action: np.ndarray
    """Decision k's action at index k - 1."""
    quality: np.ndarray
    """(decisions, actions): q(s_k, b) for every action b."""
    probs: np.ndarray
    """(decisions, actions): the policy decision k's action was drawn from."""
    train: np.ndarray
    """Whether decision k was taken in train mode."""
    last_of_bout: np.ndarray
    """Whether a pause, a change of mode or the end of the log came right after decision k."""
    creditable: np.ndarray
    """Whether a press could still be credited to decision k: at least `credit_lag` decisions of
    its bout follow it (a bout's last few decisions are never credited, whatever the trainer does)."""
    presses: tuple[JudgedPress, ...]
    mismatch: object = None
    """The replay's first disagreement with the log (study.live.Mismatch), or None."""


def credit_lag(agent, dt: float) -> int:
    """How many decisions after decision k a press credited to k is applied, at the least: COACH's
    delay d; for TAMER the nearest decision that any of the delay window reaches (a press applied
    while decision s runs, at the end of its step, reaches decision k when (s - k + 1) dt > delay_low)."""
    if agent.kind == "coach":
        return int(agent.config.delay)
    return int(math.floor(agent.config.delay_low / dt + 1e-9))


def judge_log(session, events, upto: int, target, actions=None) -> JudgedLog:
    """Replay `session` through its stored `events` (study.live.replay; `actions` checked when given)
    and judge every decision by `target` on the scene the robot decided in."""
    from study.live import replay

    action, quality, probs, train = [], [], [], []
    presses: list = []

    def on_decision(frame, scene) -> None:
        action.append(frame.action)
        quality.append(quality_of(target, scene))
        probs.append(frame.probs)
        train.append(frame.mode == "train")
        presses.extend(o for o in frame.outcomes if o.event.kind == "feedback")

    mismatch = replay(session, events, actions, upto, on_decision=on_decision)
    ends = {e.step for e in events if e.event.kind in ("pause", "mode")} | {len(action)}
    last = np.array([k in ends for k in range(1, len(action) + 1)], dtype=bool)
    lag = credit_lag(session.agent, session.env.dt)
    to_end = np.zeros(len(action), dtype=int)  # decisions left in the bout after decision k
    for k in range(len(action) - 2, -1, -1):
        to_end[k] = 0 if last[k] else to_end[k + 1] + 1
    judged = tuple(JudgedPress(o.step, float(o.event.value), o.credited_step,
                               None if o.credit is None or o.credit.probs is None else tuple(o.credit.probs))
                   for o in presses)
    n = len(ACTIONS)
    return JudgedLog(np.array(action, dtype=int), np.array(quality).reshape(-1, n), np.array(probs).reshape(-1, n),
                     np.array(train, dtype=bool), last, to_end >= lag, judged, mismatch)
