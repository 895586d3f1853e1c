"""Tabular Q-learning, the seed's reward-maximising baseline: its update on one run's table.

Q(s,a) = 0 to start; alpha 0.2, gamma 0.99; greedy on Q with random tie-breaking (the
seed). `epsilon` > 0 in `study.agents.tabular.q_learning` makes it epsilon-greedy
instead; 0.1 is the default learning policy of BURLAP's QLearning, which the authors'
toolkit would have used unless told otherwise. The seed's text says greedy, so 0 is the
default.
"""

from __future__ import annotations

from study.agents.greedy import largest
from study.jit import jit


@jit
def update(q, s, a, f, s2, terminal, alpha, gamma):
    """Delta Q(s,a) = alpha [f + gamma max_a' Q(s',a') - Q(s,a)]  (seed, Eq. 3).

    q: one run's Q, shape (states, actions). No bootstrap from the goal:
    max_a' Q(s',a') counts as 0 when s' is terminal.
    """
    future = 0.0 if terminal else largest(q[s2])
    q[s, a] += alpha * (f + gamma * future - q[s, a])
