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

The `live` reading (study.robot.readings) changes six things, each a setting whose
default is Algorithm 1's, so the `paper` and `authors` readings are untouched:
- hold = H > 1: a sampled action is held for H decisions before the next is drawn, so
  the motion a person judges over a few hundred milliseconds is one decision of the
  policy, not a blend of ten;
- credit = "window": a press's +1 / -1 is credited evenly to the decisions window[0] to
  window[1] steps back (the reaction time a person actually has, plus the motion they
  judged), instead of the one decision d back and the 0.95 trace behind it:
      params <- params + alpha f mean_{i in window} g(s_{t-i}, a_{t-i})
  (a +4 still uses the long trace);
- update = "policy_gradient" (grad log pi, already a setting): a press that lands on
  an action the person did not judge, drawn from pi, moves the policy by zero in
  expectation, where the preference update reinforces whatever pi already does;
- step = "normalized": each decision's gradient is divided by 1 + |x|^2, so a press
  moves the credited states' log-probabilities by about alpha whatever the number of
  active features (stable at alpha ~ 1, which the raw step is not);
- bias_step < 1: the state-free biases step at that share of the rate, since every press
  moves them and only presses in like states move the features' weights;
- rehearse = N: the last N presses are kept and, after each press, all step again at the
  present parameters, at rehearse_step of their first step. One small step per press
  fits the presses of a few minutes poorly, and a larger step overshoots on the latest;
  rehearsal moves the policy towards a fit of all of them (as Deep COACH replays its
  feedback). A rehearsed -1 goes along grad log(1 - pi(a)), which fades as pi(a) does:
  along -grad log pi it would push pi(a) towards zero without end and swamp the +1s.

Tried for it and left out (docs/notebook/robot.md, "Issue 28"): punish = "preference", under
window or run credit a -1 moves along grad h_a, lowering only the credited action's
preference ("not this"). Under grad log pi a -1 also raises every other action b by
alpha p_b, which favours whatever pi already prefers (a state-free bias such as "do
nothing" can grow from the other actions' -1s), and it barely moves an action pi is
already sure of (1 - p_a is small); people press -1 far more often than +1.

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
from study.agents.softmax import grad_log_softmax, sample, sample_row, softmax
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
    hold: int = 1
    """Decisions a sampled action is held for before the next draw (1: a new draw every decision, the paper)."""
    held: str = "action"
    """hold > 1: what is held. "action": the action drawn; "noise": the uniform number it was drawn with, so each
    decision takes the action that number picks under its own state's pi (temporally correlated exploration,
    as gSDE holds its noise: the motion is steady where pi is, and answers the state where pi is sure)."""
    credit: str = "trace"
    """"trace" (Algorithm 1: the decision `delay` back and the traces) or "window" (see the module docstring)."""
    window: tuple[int, int] = (6, 15)
    """credit="window": the first and last decision back a +1 / -1 is spread over (6-15: 0.2-0.5 s after the
    shortest reaction; a longer window reaches further back onto the action held before the one a person reacted
    to, since people press at the onset of a motion: docs/notebook/robot.md, fourth round)."""
    step: str = "fixed"
    """"fixed": alpha times the gradient (the paper); "normalized": each gradient over 1 + |x|^2."""
    redraw: bool = False
    """hold > 1: a -1 ends the hold at once, so the next decision draws afresh from the punished policy (the
    person sees the robot answer; False: the held action runs out its time)."""
    punish: str = "gradient"
    """"gradient": a -1 moves along the same gradient as a +1; "preference": under window or run credit a -1
    lowers only the credited action's preference (grad h_a), "not this" (see the module docstring)."""
    punish_step: float = 1.0
    """A -1's step is alpha times this (1: the paper). Below 1, the many -1s people give (a quarter of them for
    the blend between two held actions, which no decision matches) move the policy less than the +1s. Tried
    for the live reading and left out: no better on held-out seeds (docs/notebook/robot.md, third round)."""
    rehearse: int = 0
    """Under window or run credit (not the traces), the last this many presses are kept (the decisions each was spread over, and its
    signed step) and, after each press, all step again at the present parameters, each at `rehearse_step` of its
    first step (0: none, the paper): a press keeps counting at every later one (see the module docstring)."""
    rehearse_step: float = 0.05
    """rehearse > 0: a kept press's step at each rehearsal, as a share of its first."""
    rehearse_punish: str = "bounded"
    """rehearse > 0: "bounded": a kept -1 steps along grad log(1 - pi(a)), which fades as pi(a) does, as a kept
    +1's grad log pi(a) fades as pi(a) nears one; "gradient": along -grad log pi(a), as when it landed (how the
    two compare: docs/notebook/robot.md, fourth round)."""
    bias_step: float = 1.0
    """The biases' gradient is multiplied by this (1: the paper; below 1 the state-free biases, which every press
    moves, cannot outgrow the features' weights, which only presses in like states move)."""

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
        check_range("hold", self.hold, 1, 300, integer=True)
        check_choice("held", self.held, ("action", "noise"))
        check_choice("credit", self.credit, ("trace", "window", "run"))
        check_pair("window", self.window)
        check_range("window[0]", self.window[0], 0, 300, integer=True)
        check_range("window[1]", self.window[1], self.window[0], 300, integer=True)
        check_choice("step", self.step, ("fixed", "normalized"))
        check_range("bias_step", self.bias_step, 0.0, 1.0)
        check_range("punish_step", self.punish_step, 0.0, 1.0)
        check_range("rehearse", self.rehearse, 0, 1000, integer=True)
        check_range("rehearse_step", self.rehearse_step, 0.0, 1.0)
        check_choice("rehearse_punish", self.rehearse_punish, ("bounded", "gradient"))
        check_choice("punish", self.punish, ("gradient", "preference"))
        check_flag("redraw", self.redraw)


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
        span = max(config.delay, config.window[1]) if config.credit in ("window", "run") else config.delay
        self.history: deque = deque(maxlen=span + 1)
        self.held, self.held_left, self.held_u = None, 0, 0.0
        self.kept: deque = deque(maxlen=max(config.rehearse, 1))  # rehearse > 0: (X, A, signed step) of the last presses

    # ------------------------------------------------------------------ acting
    def probs(self, x: np.ndarray) -> np.ndarray:
        return softmax(self.model.values(x))

    def act(self, x: np.ndarray, greedy: bool | None = None, probs: np.ndarray | None = None) -> int:
        """Choose a_t for features x (sampled from pi, or its argmax) and remember (x, a).

        `probs`: `self.probs(x)` when the caller has just computed it (a live session shows them)."""
        greedy = self.config.greedy if greedy is None else greedy
        p = self.probs(x) if probs is None else probs
        if greedy:
            a, self.held_left = int(np.argmax(p)), 0
        elif self.held_left > 0:  # hold > 1: the action drawn last (or the number it was drawn with) is still held
            a = self.held if self.config.held == "action" else int(sample_row(p, self.held_u))
            self.held_left -= 1
        elif self.config.held == "noise":
            self.held_u = float(self.rng.random())
            a, self.held_left = int(sample_row(p, self.held_u)), self.config.hold - 1
        else:
            a = int(sample(p, self.rng))
            self.held, self.held_left = a, self.config.hold - 1
        self.history.append((np.asarray(x, dtype=float), a))
        return a

    # ---------------------------------------------------------------- learning
    def gradient(self, x: np.ndarray, a: int, negative: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """g(s, a) for W and theta: grad h_a (preference) or grad log pi(a|s) (policy_gradient); with
        `negative` (a -1 under window or run credit) and punish="preference", grad h_a whatever `update` says."""
        n_actions = self.model.W.shape[0]
        coef = np.zeros(n_actions)
        coef[a] = 1.0
        if self.config.update == "policy_gradient" and not (negative and self.config.punish == "preference"):
            coef -= self.probs(x)
        if self.config.step == "normalized":
            coef /= 1.0 + float(x @ x)
        gth = coef * self.model.bias_grad()
        return coef[:, None] * x[None, :], gth if self.config.bias_step == 1.0 else gth * self.config.bias_step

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
        x, a = self.history[-1 - self.config.delay]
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
        step = self.config.alpha * (self.config.punish_step if f < 0.0 else 1.0)
        if f < 0.0 and self.config.redraw:
            self.held_left = 0
        k = self.select_trace(values)
        if k == 0 and self.config.credit == "window":
            return self.learn_window(f, step)
        if k == 0 and self.config.credit == "run":
            return self.learn_run(f, step)
        probs = tuple(self.probs(x))
        if f != 0.0:
            self.model.W += step * f * self.eW[k]
            self.model.theta += step * f * self.etheta[k]
        return Credit(f, self.config.delay, probs, trace=self.config.lambdas[k], action=a)

    def learn_window(self, f: float, step: float) -> Credit | None:
        """credit="window": params += step f mean_i g(s_{t-i}, a_{t-i}) over the window's decisions (step: alpha,
        times punish_step for a -1).

        The Credit names the window's most frequent action and the middle of its decisions in it."""
        first, last = self.config.window
        held = list(self.history)[::-1][first:last + 1]  # decisions `first` .. `last` back, nearest first
        if not held:
            return Credit(f, None, None)
        gW, gth = np.zeros_like(self.model.W), np.zeros_like(self.model.theta)
        for x, a in held:
            w, th = self.gradient(x, a, f < 0.0)
            gW += w
            gth += th
        top = max(set(a for _, a in held), key=[a for _, a in held].count)
        backs = [first + i for i, (_, a) in enumerate(held) if a == top]
        middle = backs[len(backs) // 2]
        probs = tuple(self.probs(held[middle - first][0]))
        if f != 0.0:
            self.model.W += step * f * gW / len(held)
            self.model.theta += step * f * gth / len(held)
            if self.config.rehearse:
                self.rehearse_kept(np.array([x for x, _ in held]), np.array([a for _, a in held]), step * f)
        return Credit(f, middle, probs, trace=None, action=top)

    def rehearse_kept(self, X: np.ndarray, A: np.ndarray, step: float) -> None:
        """rehearse > 0: keep this press (its decisions X, A and its signed step), then step every kept press again
        at `rehearse_step` of its own step, along its mean grad log pi taken at the present parameters (whatever
        `update` says: rehearsal is Algorithm 1's gradient); under rehearse_punish="bounded" a -1 along
        grad log(1 - pi(a)) instead, which for h is q - pi, q the softmax of the other actions' preferences (q_a = 0),
        written so, not as pi(a) / (1 - pi(a)) grad log pi(a), so that it stays exact as pi(a) nears one."""
        self.kept.append((X, A, step))
        X = np.concatenate([k[0] for k in self.kept])
        A = np.concatenate([k[1] for k in self.kept])
        weights = np.concatenate([np.full(len(k[1]), k[2] / len(k[1])) for k in self.kept])
        prefs = X @ self.model.W.T + np.tanh(self.model.theta)
        coef = grad_log_softmax(prefs, A)                  # onehot(a) - pi, per decision
        if self.config.rehearse_punish == "bounded" and (weights < 0.0).any():
            minus = weights < 0.0
            others = prefs[minus].copy()
            others[np.arange(len(others)), A[minus]] = -np.inf
            coef[minus] = softmax(prefs[minus]) - softmax(others)   # -(q - pi), times the -1's negative weight
        if self.config.step == "normalized":
            weights = weights / (1.0 + np.einsum("nf,nf->n", X, X))
        coef *= (self.config.rehearse_step * weights)[:, None]
        self.model.W += coef.T @ X
        self.model.theta += coef.sum(axis=0) * self.model.bias_grad() * self.config.bias_step

    def learn_run(self, f: float, step: float) -> Credit | None:
        """credit="run": params += step f mean_i g(s_{t-i}, a_{t-i}) over the run of one action that holds the
        decision window[0] back: the motion a person saw start at least that long before their press (the
        same action on both sides of it, up to window[1] back and up to now).

        The Credit names that action and the run's first decision (its onset, which the person reacted to)."""
        first, last = self.config.window
        back = list(self.history)[::-1][:last + 1]  # decisions 0 .. `last` back, nearest first
        if len(back) <= first:
            return Credit(f, None, None)
        a = back[first][1]
        lo = first
        while lo > 0 and back[lo - 1][1] == a:
            lo -= 1
        hi = first
        while hi + 1 < len(back) and back[hi + 1][1] == a:
            hi += 1
        run = back[lo:hi + 1]
        gW, gth = np.zeros_like(self.model.W), np.zeros_like(self.model.theta)
        for x, _ in run:
            w, th = self.gradient(x, a, f < 0.0)
            gW += w
            gth += th
        probs = tuple(self.probs(back[hi][0]))
        if f != 0.0:
            self.model.W += step * f * gW / len(run)
            self.model.theta += step * f * gth / len(run)
            if self.config.rehearse:
                self.rehearse_kept(np.array([x for x, _ in run]), np.full(len(run), a), step * f)
        return Credit(f, hi, probs, trace=None, action=a)

    def reset_traces(self, now: float | None = None) -> None:
        """Pause / continue: forget the traces and the delay queue (the authors did so per episode).

        `now` (when the next step starts) is TAMER's concern; COACH counts decisions, not seconds."""
        self.eW[:] = 0.0
        self.etheta[:] = 0.0
        self.history.clear()
        self.held, self.held_left = None, 0

    # -------------------------------------------------------------- loading
    @classmethod
    def from_arrays(cls, W, theta, config: dict, rng=None) -> "RealtimeCoach":
        agent = cls(W.shape[1], W.shape[0], settings_from(RealtimeCoachConfig, config), rng)
        agent.model.W[:] = W
        agent.model.theta[:] = theta
        return agent
