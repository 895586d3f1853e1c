"""Exact V^pi and Q^pi on a grid's task rewards, for policies given as (states, actions) tables.

V^pi = (I - gamma P_pi)^-1 r_pi with the goal absorbing at value 0, then
Q^pi(s,a) = R(s,a) + gamma V^pi(s'). In the deterministic grid, (s, a) moves all of
pi(s,a) to the single cell s'(s,a), so P_pi is scattered straight from pi. The system
is solved by Gaussian elimination without pivoting, which is stable here: I - gamma P_pi
is strictly diagonally dominant by rows (each row's off-diagonal sum is gamma times the
probability of leaving, 1 - gamma short of its diagonal), and for such matrices the
growth factor is at most 2 (Wilkinson's result; Higham, Accuracy and Stability of
Numerical Algorithms, ch. 9). A move changes the state index by at most the grid's
width, so the matrix is banded and the elimination stays inside the band.
"""

from __future__ import annotations

import numpy as np

from study.envs.grid import GridLayout
from study.jit import jit


@jit
def policy_system(pi, next_state, reward, goal, gamma):
    """(I - gamma P_pi, r_pi as a (states, 1) column) for one policy pi (states, actions).

    reward (states, actions) is R(s,a) for entering s'(s,a); the goal state is absorbing
    with value 0: its row is the identity and its r_pi 0.
    """
    n_s, n_a = pi.shape
    a = np.zeros((n_s, n_s))
    r_pi = np.zeros((n_s, 1))
    for s in range(n_s):
        a[s, s] = 1.0
        if s == goal:
            continue
        for b in range(n_a):
            a[s, next_state[s, b]] -= gamma * pi[s, b]
            r_pi[s, 0] += pi[s, b] * reward[s, b]
    return a, r_pi


@jit
def gauss_solve(a, x, band):
    """Solve a y = x in place: x (n, k) becomes y; a (n, n), whose nonzeros lie within `band`
    of its diagonal, is overwritten by its elimination (which keeps that band)."""
    n, k = x.shape
    for j in range(n):
        end = min(j + band + 1, n)
        for i in range(j + 1, end):
            if a[i, j] != 0.0:
                factor = a[i, j] / a[j, j]
                for col in range(j, end):
                    a[i, col] -= factor * a[j, col]
                for col in range(k):
                    x[i, col] -= factor * x[j, col]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, min(i + band + 1, n)):
            if a[i, j] != 0.0:
                for col in range(k):
                    x[i, col] -= a[i, j] * x[j, col]
        for col in range(k):
            x[i, col] /= a[i, i]


def bandwidth(layout: GridLayout) -> int:
    """How far from the diagonal I - gamma P_pi can have nonzeros: the longest jump |s - s'(s,a)|."""
    return int(np.abs(layout.next_state - np.arange(layout.n_states)[:, None]).max())


def evaluate_policy(pi: np.ndarray, layout: GridLayout, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """(Q of shape (n, states, actions), V of shape (n, states)) of each policy in pi (n, states, actions)."""
    next_state, goal = layout.next_state, layout.index(layout.goal)
    reward = layout.state_reward[next_state]
    v = np.empty(pi.shape[:2])
    for i, p in enumerate(np.ascontiguousarray(pi, dtype=float)):
        a, r_pi = policy_system(p, next_state, reward, goal, float(gamma))
        gauss_solve(a, r_pi, bandwidth(layout))
        v[i] = r_pi[:, 0]
    q = reward + gamma * v[:, next_state]
    q[:, goal] = 0.0
    return q, v
