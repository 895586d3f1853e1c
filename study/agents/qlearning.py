"""Tabular Q-learning, batched over independent runs (the paper's reward-maximising baseline)."""

from __future__ import annotations

import numpy as np

from study.agents.greedy import EpsilonGreedyTable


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
        """Delta Q(s,a) = alpha [f + gamma max_a' Q(s',a') - Q(s,a)]  (seed, Eq. 3).

        No bootstrap from the goal: max_a' Q(s',a') counts as 0 when s' is terminal.
        """
        future = np.where(terminal, 0.0, self.q[runs, s2].max(axis=-1))
        self.q[runs, s, a] += self.alpha * (f + self.gamma * future - self.q[runs, s, a])
