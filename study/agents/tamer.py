"""The paper's simplified TAMER, batched over runs: each feedback is credited to the last action.

Two readings of its update, switchable with `reading`:
- "text": the paper's words, Delta R_H(s,a) = alpha f (feedback accumulates);
- "regression": R_H(s,a) += alpha (f - R_H(s,a)) on every step, f = 0 included, which is
  what the authors' published code does (GDHumanRewardModel fed by TamerInfrequent).
"regression" is the default: in the cliff world its share of runs that never improve under
improvement feedback matches the paper's figure, and "text" falls short of it (docs/cliff.md
has both, per seed).
"""

from __future__ import annotations

import numpy as np

from study.agents.greedy import EpsilonGreedyTable
from study.jit import jit, jit_inline

READINGS = ("text", "regression")


@jit_inline
def tamer_update(r_h, s, a, f, alpha, regression):
    """The feedback f credited to the last action, on one run's table r_h (states, actions):
    text (regression False): Delta R_H(s,a) = alpha f;  regression: Delta R_H(s,a) = alpha (f - R_H(s,a))."""
    if regression:
        r_h[s, a] += alpha * (f - r_h[s, a])
    else:
        r_h[s, a] += alpha * f


@jit
def _updates(r_h, runs, s, a, f, alpha, regression):
    for i in range(len(runs)):
        tamer_update(r_h[runs[i]], s[i], a[i], f[i], alpha, regression)


class Tamer(EpsilonGreedyTable):
    """R_H(s,a) = 0 to start; epsilon-greedy on R_H with epsilon 0.2; alpha 0.2 (the paper).

    Epsilon-greedy as in BURLAP's EpsilonGreedy: epsilon/|A| to every action and the
    remaining 1 - epsilon shared by the tied maxima.
    """

    def __init__(self, runs: int, n_states: int, n_actions: int, *, alpha: float = 0.2,
                 epsilon: float = 0.2, reading: str = "regression"):
        if reading not in READINGS:
            raise ValueError(f"unknown TAMER reading {reading!r}; known: {', '.join(READINGS)}")
        super().__init__(runs, n_states, n_actions, epsilon)
        self.alpha, self.reading = alpha, reading

    @property
    def r_h(self) -> np.ndarray:
        """R_H(s,a), the predicted human reward, of every run: shape (runs, states, actions)."""
        return self.table

    def update(self, runs, s, a, f, s2=None, terminal=None) -> None:
        """`tamer_update` in this reading for each run in runs (s, a and f: one entry per run)."""
        _updates(self.r_h, runs, s, a, f, float(self.alpha), self.reading == "regression")
