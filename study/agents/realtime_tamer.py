"""TAMER for the robot: delay-weighted aggregate reward (Knox's thesis), the paper's baseline.

A linear model of the trainer's reward, R(s, a) = W_a . x(s) + tanh(theta_a) (the same
representation as COACH), and the greedy action argmax_a R(s, a) (ties broken at random).
Credit: a feedback h given at time t credits each past step i, shown over [ts_i, te_i],

    c_i = |[t - te_i, t - ts_i]  intersected with  [0.2, 0.8]| / 0.6

(uniform delay density over 0.2..0.8 s), and step i's label is sum_feedback c_i h.
epsilon_p = 0: step i is final once no future feedback can still credit it, i.e. at
te_i + 0.8 s; then, if it received any credit, one gradient step towards its label:

    err = label_i - R(s_i, a_i);  W_a += alpha err x_i;  theta_a += alpha err (1 - tanh^2 theta_a)

c_min = 1: Knox's early extrapolated updates of steps still inside their window need
more than all of the credit mass to be used up, so they never happen and are not coded.
Steps that received no credit are not training samples (as in Knox's and the authors'
code: a zero label is never fitted). alpha = 0.05 (the model sees ~10-20 active features
in [0, 1], so alpha |x|^2 stays well below 1).

At a pause (the trainer stops the robot to rearrange the scene), the steps of the last
0.8 s never become final: their credit window is cut short, and presses still in flight
are lost. By default (at_pause="discard") they are dropped, so only complete windows are
training samples. at_pause="fit" fits them towards their partial labels instead. That
sounds harmless but is not: after a stream of rapid rewards, the last steps of every bout
carry labels that ramp down to nothing, and being fitted last, they pull the estimate
of the last bout's action down (the unlearning scenario shows it; docs/notebook/robot.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from study.agents.feedback import Credit, Press
from study.agents.linear import LinearModel
from study.checks import check_choice, check_range, settings_from

__all__ = ["RealtimeTamerConfig", "RealtimeTamer", "PendingStep", "credit"]


def credit(t_feedback: float, ts: float, te: float, low: float = 0.2, high: float = 0.8) -> float:
    """Share of the uniform [low, high] delay density that points step [ts, te] out to feedback at t."""
    a, b = t_feedback - te, t_feedback - ts
    return max(0.0, min(b, high) - max(a, low)) / (high - low)


@dataclass(frozen=True)
class RealtimeTamerConfig:
    """Parameters of TAMER (the paper: uniform credit over 0.2..0.8 s, eps_p = 0, c_min = 1)."""

    alpha: float = 0.05
    """Gradient-descent step size of the reward model."""
    delay_low: float = 0.2
    """Shortest assumed feedback delay, s."""
    delay_high: float = 0.8
    """Longest assumed feedback delay, s."""
    bias_init: float = 0.03
    """theta_a starts uniform in [-bias_init, bias_init] (as for COACH)."""
    at_pause: str = "discard"
    """Steps still in their credit window at a pause: "discard" or "fit" (see the module docstring)."""

    def __post_init__(self):
        check_range("alpha", self.alpha, 0.0, 1.0)  # on the robot's 42 features steps above ~0.1 diverge
        check_range("delay_low", self.delay_low, 0.0, 10.0)
        check_range("delay_high", self.delay_high, self.delay_low, 10.0, above_low=True)
        check_range("bias_init", self.bias_init, 0.0, 10.0)
        check_choice("at_pause", self.at_pause, ("discard", "fit"))


@dataclass(slots=True)
class PendingStep:
    """A step shown over [start, end] (simulated seconds), still open to credit from later presses."""

    x: np.ndarray
    action: int
    start: float
    end: float
    label: float = 0.0
    """Sum over presses of credit x value."""
    credited: float = 0.0
    """Sum of the credit shares it received."""


class RealtimeTamer:
    """TAMER with delay-weighted aggregate credit; see the module docstring."""

    kind = "tamer"

    def __init__(self, n_features: int, n_actions: int = 5, config: RealtimeTamerConfig = RealtimeTamerConfig(),
                 rng: np.random.Generator | None = None):
        self.config = config
        self.rng = rng if rng is not None else np.random.default_rng()
        self.model = LinearModel(n_actions, n_features, self.rng, config.bias_init)
        self.pending: list[PendingStep] = []
        self.clock = 0.0               # start time of the step being shown
        self._x = None
        self._a = None
        self.updates = 0

    def values(self, x: np.ndarray) -> np.ndarray:
        return self.model.values(x)

    def probs(self, x: np.ndarray) -> np.ndarray:
        """The greedy policy's action probabilities: 1 on the best action, ties shared."""
        r = self.values(x)
        best = (r >= r.max() - 1e-12).astype(float)
        return best / best.sum()

    def act(self, x: np.ndarray, greedy: bool | None = None, probs: np.ndarray | None = None) -> int:
        """argmax_a R(x, a), ties at random; TAMER is always greedy.

        `probs`: `self.probs(x)` when the caller has just computed it (its nonzero entries are the best actions)."""
        if probs is None:
            r = self.values(x)
            best = np.flatnonzero(r >= r.max() - 1e-12)
        else:
            best = np.flatnonzero(probs > 0.0)
        a = int(best[0]) if len(best) == 1 else int(self.rng.choice(best))
        self._x, self._a = np.asarray(x, dtype=float), a
        return a

    def learn(self, presses: Sequence[Press], now: float) -> Credit | None:
        """Close the step just shown (it ran until `now`), credit the presses (time, value), fit final steps.

        Returns the credit the presses gave (None when no press arrived)."""
        now = float(now)
        if self._x is not None:
            self.pending.append(PendingStep(self._x, self._a, self.clock, now))
            self._x = None
        self.clock = now
        lo, hi = self.config.delay_low, self.config.delay_high
        shares = np.zeros(len(self.pending)) if presses else None
        for t, h in presses:
            for i, step in enumerate(self.pending):
                c = credit(t, step.start, step.end, lo, hi)
                if c > 0.0:
                    step.label += c * h
                    step.credited += c
                    shares[i] += c
        report = self._report(presses, shares) if presses else None
        while self.pending and now - self.pending[0].end >= hi:
            step = self.pending.pop(0)
            if step.credited > 0.0:
                self.fit(step.x, step.action, step.label)
        return report

    def _report(self, presses, shares: np.ndarray) -> Credit:
        """The Credit of this step's presses: every decision credited, the largest share named."""
        n = len(self.pending)
        credited = tuple((n - 1 - i, float(c)) for i, c in enumerate(shares) if c > 0.0)
        if not credited:
            return Credit(float(sum(h for _, h in presses)), None, None)
        i = n - 1 - int(np.argmax(shares[::-1]))  # the largest share, the latest on ties
        return Credit(float(sum(h for _, h in presses)), n - 1 - i, tuple(self.probs(self.pending[i].x)),
                      shares=credited[::-1], action=self.pending[i].action)

    def fit(self, x: np.ndarray, a: int, label: float) -> None:
        """One gradient-descent step of R(x, a) towards label."""
        err = label - self.values(x)[a]
        self.model.W[a] += self.config.alpha * err * x
        self.model.theta[a] += self.config.alpha * err * self.model.bias_grad()[a]
        self.updates += 1

    def reset_traces(self, now: float | None = None) -> None:
        """Pause / continue: steps still inside their credit window are dropped (or fitted, at_pause="fit").

        `now`: when the next step starts, if not where the last one ended (time passed unlearned)."""
        if self.config.at_pause == "fit":
            for step in self.pending:
                if step.credited > 0.0:
                    self.fit(step.x, step.action, step.label)
        self.pending.clear()
        self._x = None
        if now is not None:
            self.clock = float(now)

    @classmethod
    def from_arrays(cls, W, theta, config: dict, rng=None) -> "RealtimeTamer":
        agent = cls(W.shape[1], W.shape[0], settings_from(RealtimeTamerConfig, config), rng)
        agent.model.W[:] = W
        agent.model.theta[:] = theta
        return agent
