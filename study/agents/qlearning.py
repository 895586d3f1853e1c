"""Tabular Q-learning, batched over independent runs (the paper's reward-maximising baseline)."""

from __future__ import annotations

import numpy as np

from study.agents.greedy import EpsilonGreedyTable
from study.jit import jit, jit_inline


@jit_inline
def q_update(q, s, a, f, s2, terminal, alpha, gamma):
    """Delta Q(s,a) = alpha [f + gamma max_a' Q(s',a') - Q(s,a)]  (seed, Eq. 3), on one run's
    table q (states, actions). No bootstrap from the goal: max_a' Q(s',a') counts as 0 when s'
    is terminal."""
    future = 0.0
    if not terminal:
        future = q[s2, 0]
        for b in range(1, q.shape[1]):
            if q[s2, b] > future:
                future = q[s2, b]
    q[s, a] += alpha * (f + gamma * future - q[s, a])


@jit
def _updates(q, runs, s, a, f, s2, terminal, alpha, gamma):
    for i in range(len(runs)):
        q_update(q[runs[i]], s[i], a[i], f[i], s2[i], terminal[i], alpha, gamma)


class QLearning(EpsilonGreedyTable):
    """Q(s,a) = 0 to start; greedy with random tie-breaking; alpha 0.2, gamma 0.99 (the paper).

    `epsilon` > 0 makes it epsilon-greedy instead; 0.1 is the default learning policy of
    BURLAP's QLearning, which the authors' toolkit would have used unless told otherwise.
    The paper's text says greedy, so 0 is the default here.
    """

    def __init__(self, runs: int, n_states: int, n_actions: int, *, alpha: float = 0.2, gamma: float = 0.99,
                 epsilon: float = 0.0):
        super().__init__(runs, n_states, n_actions, epsilon)
        self.alpha, self.gamma = alpha, gamma

    @property
    def q(self) -> np.ndarray:
        """Q(s,a) of every run, shape (runs, states, actions)."""
        return self.table

    def update(self, runs, s, a, f, s2, terminal) -> None:
        """`q_update` for each run in runs (s, a, f, s2 and terminal: one entry per run)."""
        _updates(self.q, runs, s, a, f, s2, terminal, float(self.alpha), float(self.gamma))
