"""Real-time COACH (the paper's Algorithm 1) on the robot's camera features.

Policy: pi(a|s) = softmax_a(h_a(s)),  h_a(s) = W_a . x(s) + tanh(theta_a).
Every step t, after a_t ~ pi(s_t) runs and the feedback that arrived during it is summed
into f_{t+1} (reward aggregation), for every trace lambda' in {0.95, 0.9999}:

    e_lambda' <- lambda' e_lambda' + g(s_{t-d}, a_{t-d})          (d = 6 steps = 0.198 s)
    params    <- params + alpha f_{t+1} e_lambda                   (lambda picked by f)

with lambda = 0.9999 when the step's feedback contains a +4 and 0.95 otherwise. The
gradient g is, by default, the paper's variant "in which action preference values are
directly modified (along its gradient)": g = grad h_{a}(s) (row a of W gets x, theta_a
gets 1 - tanh^2). update="policy_gradient" uses Algorithm 1's literal
grad pi / pi = grad log pi instead. Gradients are taken at the current parameters.

Trace kind: Algorithm 1 writes an accumulating trace. The authors' robot
code used a replacing trace ("FullReplace": the visited state's entries are set to the
new gradient and the other actions' entries for that state's features are cleared);
trace="replacing" generalises that to features in [0, 1] as e <- lambda e (1 - x) + g
(binary x gives the authors' rule; the always-on bias is replaced outright). With a
policy sampled at 30 Hz and feedback 0.2-0.8 s late, the replacing trace credits only
the decision d steps back, which is rarely the one the trainer saw; the accumulating
trace spreads the credit over the 0.2-0.9 s
window where the trainer's decision lies. But an accumulating 0.9999 trace sums a whole
bout (hundreds of gradients; traces are cleared at each pause), so one +4 swamped
every preference with the last bout's most frequent action. Default trace="mixed":
accumulating for the 0.95 trace (credit over the reaction-delay window), replacing for
the 0.9999 trace (per feature, the actions last taken while it was active, each at
most once: "reinforce a long history of behaviours" without the blow-up).
alpha = 0.1 is the authors' value.

Bias trace: under an accumulating 0.95 trace the always-on bias collects about 20
gradients, so one press moves theta_a by about alpha * 20 = 2 and tanh(theta_a)
saturates within a few presses; its gradient 1 - tanh^2 then vanishes and the
no-stimulus preference (hide's "stay hidden") is frozen. bias_trace="replacing" keeps
only the credited decision's bias gradient (as the authors' replacing trace did); the
default follows Algorithm 1 (how each setting fares: docs/notebook/robot.md).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from study.agents.feedback import Credit, Press, flush_subnormal
from study.agents.linear import LinearModel
from study.agents.softmax import sample, softmax
from study.checks import (
    check_choice,
    check_flag,
    check_pair,
    check_range,
    settings_from,
)

__all__ = ["RealtimeCoachConfig", "RealtimeCoach"]




@dataclass(frozen=True)
class RealtimeCoachConfig:
    """Parameters of Real-time COACH (defaults: the paper's robot settings)."""

    alpha: float = 0.1
    """Learning rate (the authors' robot code's 0.1)."""
    delay: int = 6
    """Feedback credited to the decision this many steps earlier (6 x 33 ms = 0.198 s)."""
    lambdas: tuple[float, float] = (0.95, 0.9999)
    """Trace decays: the first for +1/-1, the second for +4."""
    long_trace_at: float = 4.0
    """A feedback of at least this size in a step selects the second (long) trace."""
    update: str = "preference"
    """"preference" (the paper's robot variant) or "policy_gradient" (grad log pi)."""
    trace: str = "mixed"
    """"accumulating" (Algorithm 1 literally), "replacing" (the authors' robot code) or
    "mixed": accumulating for the short trace, replacing for the long one (see above)."""
    bias_trace: str = "trace"
    """"trace": the biases share the trace kind above; "replacing": the bias entries hold only
    the credited decision's gradient (see the module docstring)."""
    bias_init: float = 0.03
    """theta_a starts uniform in [-bias_init, bias_init]."""
    greedy: bool = False
    """Act greedily instead of sampling from pi while training (the authors' robot did; the paper
    samples). Evaluation is greedy either way."""

    def __post_init__(self):
        check_range("alpha", self.alpha, 0.0, 10.0)
        check_range("delay", self.delay, 0, 300, integer=True)
        check_pair("lambdas", self.lambdas)
        for k, lam in enumerate(self.lambdas):
            check_range(f"lambdas[{k}]", lam, 0.0, 1.0)
        check_range("long_trace_at", self.long_trace_at, 0.0, 100.0, above_low=True)
        check_choice("update", self.update, ("preference", "policy_gradient"))
        check_choice("trace", self.trace, ("replacing", "accumulating", "mixed"))
        check_choice("bias_trace", self.bias_trace, ("trace", "replacing"))
        check_range("bias_init", self.bias_init, 0.0, 10.0)
        check_flag("greedy", self.greedy)


class RealtimeCoach:
    """Real-time COACH; see the module docstring for the update."""

    kind = "coach"

    def __init__(self, n_features: int, n_actions: int = 5, config: RealtimeCoachConfig = RealtimeCoachConfig(),
                 rng: np.random.Generator | None = None):
        self.config = config
        self.rng = rng if rng is not None else np.random.default_rng()
        self.model = LinearModel(n_actions, n_features, self.rng, config.bias_init)
        n_l = len(config.lambdas)
        self.eW = np.zeros((n_l, n_actions, n_features))
        self.etheta = np.zeros((n_l, n_actions))
        self.history: deque = deque(maxlen=config.delay + 1)

    # ------------------------------------------------------------------ acting
    def probs(self, x: np.ndarray) -> np.ndarray:
        return softmax(self.model.values(x))

    def act(self, x: np.ndarray, greedy: bool | None = None, probs: np.ndarray | None = None) -> int:
        """Choose a_t for features x (sampled from pi, or its argmax) and remember (x, a).

        `probs`: `self.probs(x)` when the caller has just computed it (a live session shows them)."""
        greedy = self.config.greedy if greedy is None else greedy
        p = self.probs(x) if probs is None else probs
        a = int(np.argmax(p)) if greedy else int(sample(p, self.rng))
        self.history.append((np.asarray(x, dtype=float), a))
        return a

    # ---------------------------------------------------------------- learning
    def gradient(self, x: np.ndarray, a: int) -> tuple[np.ndarray, np.ndarray]:
        """g(s, a) for W and theta: grad h_a (preference) or grad log pi(a|s) (policy_gradient)."""
        n_actions = self.model.W.shape[0]
        coef = np.zeros(n_actions)
        coef[a] = 1.0
        if self.config.update == "policy_gradient":
            coef -= self.probs(x)
        return coef[:, None] * x[None, :], coef * self.model.bias_grad()

    def _replacing(self, k: int) -> bool:
        return self.config.trace == "replacing" or (self.config.trace == "mixed" and k > 0)

    def select_trace(self, values) -> int:
        """Index of the trace the step's feedback asks for: long if any single value >= long_trace_at."""
        return 1 if any(v >= self.config.long_trace_at for v in values) else 0

    def learn(self, presses: Sequence[Press], now: float) -> Credit | None:
        """One step of Algorithm 1 after a_t ran; `presses` (time, value) arrived during it.

        Returns where the step's feedback went (None when no press arrived)."""
        values = [value for _, value in presses]
        if len(self.history) <= self.config.delay:
            return Credit(float(sum(values)), None, None) if values else None  # no decision d steps back yet
        x, a = self.history[0]
        gW, gth = self.gradient(x, a)
        for k, lam in enumerate(self.config.lambdas):
            if self._replacing(k):
                self.eW[k] *= lam * (1.0 - x)[None, :]
                self.etheta[k] = 0.0
            else:
                self.eW[k] *= lam
                self.etheta[k] *= lam
        self.eW += gW[None]
        if self.config.bias_trace == "replacing":
            self.etheta[:] = 0.0
        self.etheta += gth[None]
        flush_subnormal(self.eW)
        flush_subnormal(self.etheta)
        if not values:
            return None
        f = float(sum(values))
        k = self.select_trace(values)
        probs = tuple(self.probs(x))
        if f != 0.0:
            self.model.W += self.config.alpha * f * self.eW[k]
            self.model.theta += self.config.alpha * f * self.etheta[k]
        return Credit(f, self.config.delay, probs, trace=self.config.lambdas[k])

    def reset_traces(self, now: float | None = None) -> None:
        """Pause / continue: forget the traces and the delay queue (the authors did so per episode).

        `now` (when the next step starts) is TAMER's concern; COACH counts decisions, not seconds."""
        self.eW[:] = 0.0
        self.etheta[:] = 0.0
        self.history.clear()

    # -------------------------------------------------------------- loading
    @classmethod
    def from_arrays(cls, W, theta, config: dict, rng=None) -> "RealtimeCoach":
        agent = cls(W.shape[1], W.shape[0], settings_from(RealtimeCoachConfig, config), rng)
        agent.model.W[:] = W
        agent.model.theta[:] = theta
        return agent
