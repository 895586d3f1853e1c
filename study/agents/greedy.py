"""Greedy and epsilon-greedy acting on a table of values, batched over runs.

Q-learning and the paper's TAMER act the same way on a (runs, states, actions) table
and differ only in how they update it, so the acting is written here once and each
agent's file keeps just its update rule.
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


class EpsilonGreedyTable:
    """A zero-initialised (runs, states, actions) table and epsilon-greedy action choice on it.

    Every method takes `runs`, the integer indices of the runs it acts on, so one call
    serves all still-running runs at once.
    """

    local_update = True
    """An update changes the policy in the visited state only (lets trainers skip the rest)."""

    def __init__(self, runs: int, n_states: int, n_actions: int, epsilon: float):
        self.epsilon = epsilon
        self.table = np.zeros((runs, n_states, n_actions))

    def start_episode(self, runs: np.ndarray) -> None:
        """Nothing to reset between episodes."""

    def probs(self, runs: np.ndarray, states: np.ndarray) -> np.ndarray:
        """(n, actions) action probabilities of each run in its state."""
        return epsilon_greedy_probs(self.table[runs, states], self.epsilon)

    def policy(self, runs: np.ndarray) -> np.ndarray:
        """(n, states, actions) the whole current policy of each run."""
        return epsilon_greedy_probs(self.table[runs], self.epsilon)
