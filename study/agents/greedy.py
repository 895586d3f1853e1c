"""Greedy and epsilon-greedy acting on a table of values, batched over runs.

Q-learning and the paper's TAMER act the same way on a (runs, states, actions) table
and differ only in how they update it, so the acting is written here once and each
agent's file keeps just its update rule. `epsilon_greedy_row` is the rule for one
state's row, compiled so that the cliff world's compiled loop calls it step by step;
`epsilon_greedy_probs` applies it to every row of an array.
"""

from __future__ import annotations

import numpy as np

from study.jit import jit, jit_inline


@jit_inline
def epsilon_greedy_row(values, epsilon, out):
    """out = epsilon/|A| to every action plus 1 - epsilon shared by the tied maxima of values
    (epsilon 0: uniform over the maxima, i.e. argmax with ties broken at random)."""
    n = len(values)
    top = values[0]
    for b in range(1, n):
        if values[b] > top:
            top = values[b]
    ties = 0
    for b in range(n):
        if values[b] == top:
            ties += 1
    for b in range(n):
        g = (1.0 if values[b] == top else 0.0) / ties
        out[b] = g if epsilon == 0.0 else epsilon / n + (1.0 - epsilon) * g


@jit
def _rows(values, epsilon, out):
    for i in range(values.shape[0]):
        epsilon_greedy_row(values[i], epsilon, out[i])


def epsilon_greedy_probs(values: np.ndarray, epsilon: float) -> np.ndarray:
    """`epsilon_greedy_row` over the last axis of values (..., actions)."""
    rows = np.ascontiguousarray(values, dtype=float)
    rows = rows.reshape(-1, rows.shape[-1])
    out = np.empty_like(rows)
    _rows(rows, float(epsilon), out)
    return out.reshape(np.shape(values))


def greedy_probs(values: np.ndarray) -> np.ndarray:
    """Uniform over the maxima of the last axis: argmax with ties broken at random."""
    return epsilon_greedy_probs(values, 0.0)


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
