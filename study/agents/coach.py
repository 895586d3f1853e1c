"""COACH with a tabular softmax actor and one eligibility trace, batched over runs.

The paper's update (its Eq. 4 with Algorithm 1's trace, delay d = 0):
    e     <- lambda e + grad_theta pi(s,a) / pi(s,a)   (= grad log pi(s,a))
    theta <- theta + alpha f e
The trace is cleared at each episode start. Unlike the authors' Java trace (which
never applies its decay), the trace here really decays by lambda each step.
"""

from __future__ import annotations

import numpy as np

from study.agents.softmax import grad_log_softmax, softmax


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
        """e = lambda e + grad log pi(s,a);  theta += alpha f e."""
        grad = grad_log_softmax(self.theta[runs, s], a, self.beta)
        if self.lam == 0.0:  # then e is this step's gradient alone, nonzero in row s only
            self.theta[runs, s] += self.alpha * f[:, None] * grad
            return
        e = self.lam * self.trace[runs]
        e[np.arange(len(runs)), s] += grad
        self.trace[runs] = e
        self.theta[runs] += self.alpha * f[:, None, None] * e
