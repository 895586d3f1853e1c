"""COACH with a tabular softmax actor and one eligibility trace: its update on one run's tables.

The seed's update (its Eq. 4 with Algorithm 1's trace, delay d = 0):
    e     <- lambda e + grad_theta pi(s,a) / pi(s,a)   (= grad log pi(s,a))
    theta <- theta + alpha f e
theta(s,a) = 0 to start, pi = softmax(beta theta), beta 1, alpha 0.05, lambda 0 (the seed).
The trace is cleared at each episode start. Unlike the authors' Java trace (which
never applies its decay), the trace here really decays by lambda each step.
"""

from __future__ import annotations

from study.agents.softmax import grad_log_softmax
from study.jit import jit


@jit
def update(theta, trace, s, a, f, alpha, lam, beta):
    """e = lambda e + grad log pi(s,a);  theta += alpha f e.

    theta, trace: one run's preferences and trace, shape (states, actions).
    """
    grad = grad_log_softmax(theta[s], a, beta)
    if lam == 0.0:  # then e is this step's gradient alone, nonzero in row s only
        for b in range(len(grad)):
            theta[s, b] += alpha * f * grad[b]
        return
    trace *= lam
    for b in range(len(grad)):
        trace[s, b] += grad[b]
    for i in range(len(theta)):
        for b in range(len(grad)):
            theta[i, b] += alpha * f * trace[i, b]
