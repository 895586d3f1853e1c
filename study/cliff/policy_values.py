"""Exact V^pi for the compiled cliff loop: banded elimination and Sherman-Morrison, one run at a time.

The arithmetic of study.cliff.trainers.ImprovementFeedback in scalar code, for
study.cliff.compiled: V^pi = (I - gamma P_pi)^-1 r_pi on the task rewards,
the goal absorbing at value 0. The system is solved by Gaussian elimination without
pivoting, which is stable here: I - gamma P_pi is strictly diagonally dominant by rows
(each row's off-diagonal sum is gamma times the probability of leaving, short of its
diagonal), and for such matrices elimination needs no pivoting (Higham, Accuracy and
Stability of Numerical Algorithms, ch. 9). With the states numbered along the grid's
shorter side (`numbering`) a move changes the number by at most that side's length, so
the matrix is banded and the elimination stays inside the band.
"""

from __future__ import annotations

import numpy as np

from study.envs.grid import GridLayout
from study.jit import jit


def numbering(layout: GridLayout) -> tuple[np.ndarray, int]:
    """(rank, band): the states numbered along the grid's shorter side, so that a move changes
    the number by at most that side's length, the band of I - gamma P_pi."""
    x, y = np.arange(layout.n_states) % layout.width, np.arange(layout.n_states) // layout.width
    rank = y * layout.width + x if layout.width <= layout.height else x * layout.height + y
    band = int(np.abs(rank[layout.next_state] - rank[:, None]).max())
    return rank.astype(np.int64), band


@jit
def _band_solve(matrix, x, band, lower):
    """Solve matrix y = x in place (x (n, k) becomes y), eliminating inside the band without pivoting.

    lower: x is lower triangular (the identity, for an inverse), which forward elimination
    keeps, so the columns right of the row are skipped.
    """
    n, k = x.shape
    for j in range(n):
        end = min(j + band + 1, n)
        pivot = 1.0 / matrix[j, j]
        last = j + 1 if lower else k
        for i in range(j + 1, end):
            if matrix[i, j] != 0.0:
                factor = matrix[i, j] * pivot
                for col in range(j + 1, end):
                    matrix[i, col] -= factor * matrix[j, col]
                for col in range(last):
                    x[i, col] -= factor * x[j, col]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, min(i + band + 1, n)):
            if matrix[i, j] != 0.0:
                for col in range(k):
                    x[i, col] -= matrix[i, j] * x[j, col]
        pivot = 1.0 / matrix[i, i]
        for col in range(k):
            x[i, col] *= pivot


@jit
def evaluate_into(pi, v, inverse, r, next_state, live, reward, gamma, rank, band, local, matrix, work, rhs):
    """Fresh V^pi of run r (and, if `local`, M = (I - gamma P_pi)^-1) from its policy pi[r].

    The system is solved with the states renumbered by `rank`, the numbering that keeps
    the matrix's band narrowest; matrix, work (states, states) and rhs (states, 1) are scratch.
    """
    n, n_a = next_state.shape
    for i in range(n):  # only the band is read
        for j in range(max(0, i - band), min(n, i + band + 1)):
            matrix[i, j] = 0.0
    for s in range(n):
        row = rank[s]
        for b in range(n_a):
            matrix[row, rank[next_state[s, b]]] += pi[r, s, b] * (-gamma * live[s])
        matrix[row, row] += 1.0
        total = 0.0
        for b in range(n_a):
            total += pi[r, s, b] * reward[s, b]
        rhs[row, 0] = total * live[s]
    if not local:
        _band_solve(matrix, rhs, band, local)
        for s in range(n):
            v[r, s] = rhs[rank[s], 0]
        return
    for i in range(n):
        for j in range(n):
            work[i, j] = 1.0 if i == j else 0.0
    _band_solve(matrix, work, band, local)
    for s in range(n):
        total = 0.0
        for t in range(n):
            inverse[r, s, t] = work[rank[s], rank[t]]
            total += work[rank[s], rank[t]] * rhs[rank[t], 0]
        v[r, s] = total


@jit
def sherman_morrison(m, v, pi, r, s, row, next_state, reward, gamma, delta, u, c_m):
    """Only pi(s, .) of run r moved (to row): the rank-one update of M and V^pi of
    ImprovementFeedback._rank_one, in the same order of operations; delta, u, c_m are scratch."""
    n, n_a = m.shape[1], len(row)
    for b in range(n_a):
        delta[b] = row[b] - pi[r, s, b]
        pi[r, s, b] = row[b]
    for i in range(n):
        u[i] = m[r, i, s]
        c_m[i] = 0.0
    c_v, d_r = 0.0, 0.0
    for b in range(n_a):
        c = -gamma * delta[b]
        nxt = next_state[s, b]
        for j in range(n):
            c_m[j] += c * m[r, nxt, j]
        c_v += c * v[r, nxt]
        d_r += delta[b] * reward[s, b]
    d = 1.0 + c_m[s]
    step = (d_r - c_v) / d
    for i in range(n):
        v[r, i] = v[r, i] + u[i] * step
    for j in range(n):
        c_m[j] /= d
    for i in range(n):
        for j in range(n):
            m[r, i, j] = m[r, i, j] - u[i] * c_m[j]
