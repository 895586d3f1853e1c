"""COACH with a tabular softmax actor and one eligibility trace, batched over runs.

The paper's update (its Eq. 4 with Algorithm 1's trace, delay d = 0):
    e     <- lambda e + grad_theta pi(s,a) / pi(s,a)   (= grad log pi(s,a))
    theta <- theta + alpha f e
The trace is cleared at each episode start. Unlike the authors' Java trace (which
never applies its decay), the trace here really decays by lambda each step.
"""

from __future__ import annotations

import numpy as np

from study.agents.softmax import add_grad_log_softmax, softmax
from study.jit import jit, jit_inline


@jit_inline
def coach_update(theta, trace, s, a, f, pi, alpha, lam, beta):
    """e <- lambda e + grad log pi(s,a);  theta <- theta + alpha f e, on one run's theta and
    trace (states, actions); pi = pi(s, .) when a was chosen, so grad log pi(s,a) is
    beta (onehot(a) - pi) in row s and 0 elsewhere. With lambda 0, e is this step's gradient
    alone and the trace is not kept."""
    if lam == 0.0:
        add_grad_log_softmax(pi, a, beta, alpha * f, theta[s])
        return
    n_s, n_a = theta.shape
    for x in range(n_s):
        for b in range(n_a):
            trace[x, b] = lam * trace[x, b]
    add_grad_log_softmax(pi, a, beta, 1.0, trace[s])
    step = alpha * f
    for x in range(n_s):
        for b in range(n_a):
            theta[x, b] += step * trace[x, b]


@jit
def _updates(theta, trace, runs, s, a, f, pi, alpha, lam, beta):
    for i in range(len(runs)):
        coach_update(theta[runs[i]], trace[runs[i]], s[i], a[i], f[i], pi[i], alpha, lam, beta)


class Coach:
    """theta(s,a) = 0 to start, pi = softmax(beta theta), beta 1, alpha 0.05, lambda 0 (the paper)."""

    def __init__(self, runs: int, n_states: int, n_actions: int, *, alpha: float = 0.05,
                 lam: float = 0.0, beta: float = 1.0):
        self.alpha, self.lam, self.beta = alpha, lam, beta
        self.theta = np.zeros((runs, n_states, n_actions))
        self.trace = np.zeros_like(self.theta)
        self.local_update = lam == 0.0
        """With lambda 0 an update changes the policy in the visited state only."""

    def start_episode(self, runs: np.ndarray) -> None:
        """Clear the trace (with lambda 0 it is never stored: it is the step's gradient)."""
        self.trace[runs] = 0.0

    def probs(self, runs: np.ndarray, states: np.ndarray) -> np.ndarray:
        return softmax(self.theta[runs, states], self.beta)

    def policy(self, runs: np.ndarray) -> np.ndarray:
        return softmax(self.theta[runs], self.beta)

    def update(self, runs, s, a, f, s2=None, terminal=None) -> None:
        """`coach_update` for each run in runs (s, a and f: one entry per run), at the policy before it."""
        _updates(self.theta, self.trace, runs, s, a, f, self.probs(runs, s), float(self.alpha), float(self.lam),
                 float(self.beta))
