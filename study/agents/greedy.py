"""Greedy and epsilon-greedy acting on a table of values, compiled.

Q-learning and the seed's TAMER act the same way on their (states, actions) table and
differ only in how they update it, so the acting is written here once:
`epsilon_greedy_into` on one state's values (what the compiled cliff loop calls),
`epsilon_greedy_rows` on a table, and `greedy_probs` / `epsilon_greedy_probs` on numpy
arrays of any shape.
"""

from __future__ import annotations

import numpy as np

from study.jit import jit


@jit
def largest(values):
    """max of a non-empty 1-D array."""
    best = values[0]
    for b in range(1, len(values)):
        if values[b] > best:
            best = values[b]
    return best


@jit
def epsilon_greedy_into(values, epsilon, out):
    """out = epsilon/|A| to every action, the remaining 1 - epsilon shared by the tied maxima of values.

    With epsilon 0 it is greedy, ties broken at random (uniform over the maxima).
    """
    n, best = len(values), largest(values)
    ties = 0
    for b in range(n):
        if values[b] == best:
            ties += 1
    low, share = epsilon / n, (1.0 - epsilon) * (1.0 / ties)
    for b in range(n):
        out[b] = low + share if values[b] == best else low


@jit
def epsilon_greedy_rows(values, epsilon, out):
    """`epsilon_greedy_into` for every row of a (rows, actions) table."""
    for i in range(len(values)):
        epsilon_greedy_into(values[i], epsilon, out[i])


def epsilon_greedy_probs(values, epsilon: float) -> np.ndarray:
    """`epsilon_greedy_into` over the last axis of a numpy array of any shape."""
    values = np.ascontiguousarray(values, dtype=float)
    out = np.empty_like(values)
    epsilon_greedy_rows(values.reshape(-1, values.shape[-1]), float(epsilon), out.reshape(-1, values.shape[-1]))
    return out


def greedy_probs(values) -> np.ndarray:
    """Uniform over the maxima of the last axis: argmax with ties broken at random."""
    return epsilon_greedy_probs(values, 0.0)
