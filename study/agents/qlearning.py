"""Tabular Q-learning, batched over independent runs (the seed's reward-maximising baseline).

All tables carry a leading runs axis; every method takes `runs`, the integer indices of
the runs it acts on, so one call advances all still-running runs at once.
"""

from __future__ import annotations

import numpy as np


def greedy_probs(values: np.ndarray) -> np.ndarray:
    """Uniform over the maxima of the last axis: argmax with ties broken at random."""
    best = values == values.max(axis=-1, keepdims=True)
    return best / best.sum(axis=-1, keepdims=True)


def epsilon_greedy_probs(values: np.ndarray, epsilon: float) -> np.ndarray:
    """epsilon/|A| to every action, the remaining 1 - epsilon shared by the tied maxima."""
    if epsilon == 0.0:
        return greedy_probs(values)
    return epsilon / values.shape[-1] + (1.0 - epsilon) * greedy_probs(values)


class QLearning:
    """Q(s,a) = 0 to start; greedy with random tie-breaking; alpha 0.2, gamma 0.99 (the seed).

    `epsilon` > 0 makes it epsilon-greedy instead; 0.1 is the default learning policy of
    BURLAP's QLearning, which the authors' toolkit would have used unless told otherwise.
    The seed's text says greedy, so 0 is the default here.
    """

    def __init__(self, runs: int, n_states: int, n_actions: int, *, alpha: float = 0.2, gamma: float = 0.99,
                 epsilon: float = 0.0):
        self.alpha, self.gamma, self.epsilon = alpha, gamma, epsilon
        self.q = np.zeros((runs, n_states, n_actions))

    local_update = True
    """An update changes the policy in the visited state only (lets trainers skip the rest)."""

    def start_episode(self, runs: np.ndarray) -> None:
        """Nothing to reset between episodes."""

    def probs(self, runs: np.ndarray, states: np.ndarray) -> np.ndarray:
        """(n, actions) action probabilities of each run in its state."""
        return epsilon_greedy_probs(self.q[runs, states], self.epsilon)

    def policy(self, runs: np.ndarray) -> np.ndarray:
        """(n, states, actions) the whole current policy of each run."""
        return epsilon_greedy_probs(self.q[runs], self.epsilon)

    def update(self, runs, s, a, f, s2, terminal) -> None:
        """Delta Q(s,a) = alpha [f + gamma max_a' Q(s',a') - Q(s,a)]  (seed, Eq. 3).

        No bootstrap from the goal: max_a' Q(s',a') counts as 0 when s' is terminal.
        """
        future = np.where(terminal, 0.0, self.q[runs, s2].max(axis=-1))
        self.q[runs, s, a] += self.alpha * (f + self.gamma * future - self.q[runs, s, a])
