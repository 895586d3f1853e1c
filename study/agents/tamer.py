"""The seed's simplified TAMER: each feedback is credited to the last action.

R_H(s,a) = 0 to start; epsilon-greedy on R_H with epsilon 0.2; alpha 0.2 (the seed).
Epsilon-greedy as in BURLAP's EpsilonGreedy: epsilon/|A| to every action and the
remaining 1 - epsilon shared by the tied maxima (study/agents/greedy.py).

Two readings of its update, switchable with `reading`:
- "text": the seed's words, Delta R_H(s,a) = alpha f (feedback accumulates);
- "regression": R_H(s,a) += alpha (f - R_H(s,a)) on every step, f = 0 included, which is
  what the authors' published code does (GDHumanRewardModel fed by TamerInfrequent).
"regression" is the default: in the cliff world its share of runs that never improve under
improvement feedback (22-30% per seed, seeds 0-5) matches the seed's 29%; "text" gives 11-19%
(docs/cliff.md).
"""

from __future__ import annotations

from study.jit import jit

READINGS = ("text", "regression")


@jit
def update(r_h, s, a, f, alpha, regression):
    """text: Delta R_H(s,a) = alpha f;  regression: Delta R_H(s,a) = alpha (f - R_H(s,a)).

    r_h: one run's R_H, the predicted human reward, shape (states, actions).
    """
    if regression:
        r_h[s, a] += alpha * (f - r_h[s, a])
    else:
        r_h[s, a] += alpha * f
