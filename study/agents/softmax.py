"""The softmax (Boltzmann) policy, its log-gradient and inverse-CDF sampling, compiled.

COACH's actor is pi(a|s) = exp(beta theta(s,a)) / sum_b exp(beta theta(s,b)).
For that policy the gradient of log pi(a|s) with respect to the preferences of
state s is beta (onehot(a) - pi(.|s)); with linear preferences
theta_a . phi(s) it is beta (onehot(a) - pi(.|s)) outer phi(s). Each is written
here once: the compiled functions work on one state's row (what the cliff loop calls),
and `softmax`, `grad_log_softmax_linear` and `sample` apply them to numpy arrays with any
leading batch axes (the robot's use).
"""

from __future__ import annotations

import numpy as np

from study.jit import jit

__all__ = ["softmax", "softmax_into", "softmax_rows", "grad_log_softmax", "grad_log_softmax_linear",
           "sample", "draw"]


@jit
def softmax_into(prefs, beta, out):
    """out = exp(beta x) / sum exp(beta x) for one row x, shifted by the max so it never overflows."""
    top = beta * prefs[0]
    for b in range(1, len(prefs)):
        if beta * prefs[b] > top:
            top = beta * prefs[b]
    total = 0.0
    for b in range(len(prefs)):
        out[b] = np.exp(beta * prefs[b] - top)
        total += out[b]
    out /= total


@jit
def softmax_rows(prefs, beta, out):
    """`softmax_into` for every row of a (rows, actions) array."""
    for i in range(len(prefs)):
        softmax_into(prefs[i], beta, out[i])


@jit
def grad_log_softmax(prefs, action, beta=1.0):
    """d log pi(action) / d prefs = beta (onehot(action) - pi) for one state's preferences (actions,)."""
    grad = np.empty(len(prefs))
    softmax_into(prefs, beta, grad)
    for b in range(len(grad)):
        grad[b] = beta * ((b == action) - grad[b])
    return grad


@jit
def draw(probs, u):
    """The action of one row of probs whose cumulative probability first exceeds u * total (inverse CDF)."""
    total = 0.0
    for b in range(len(probs)):
        total += probs[b]
    threshold, cumulative = u * total, 0.0
    for b in range(len(probs) - 1):
        cumulative += probs[b]
        if threshold < cumulative:
            return b
    return len(probs) - 1


def _rows(x) -> np.ndarray:
    x = np.ascontiguousarray(x, dtype=float)
    return x.reshape(-1, x.shape[-1])


def softmax(prefs, beta: float = 1.0) -> np.ndarray:
    """`softmax_into` over the last axis of a numpy array of any shape."""
    rows = _rows(prefs)
    out = np.empty_like(rows)
    softmax_rows(rows, float(beta), out)
    return out.reshape(np.shape(prefs))


def grad_log_softmax_linear(
    weights: np.ndarray, features: np.ndarray, action: np.ndarray | int, beta: float = 1.0
) -> np.ndarray:
    """d log pi(a|s) / d weights for linear preferences theta = weights @ features.

    weights: (..., n_actions, n_features); features: (..., n_features);
    action: (...) integers. Returns beta (onehot(a) - pi) outer features,
    shaped like weights.
    """
    prefs = np.einsum("...af,...f->...a", weights, features)
    actions = np.broadcast_to(action, prefs.shape[:-1]).reshape(-1)
    g = np.array([grad_log_softmax(p, int(a), float(beta)) for p, a in zip(_rows(prefs), actions)])
    return g.reshape(prefs.shape)[..., :, None] * np.asarray(features, dtype=float)[..., None, :]


def sample(probs, rng: np.random.Generator) -> np.ndarray:
    """One action per row of probs (..., n_actions) by inverse CDF with one uniform each."""
    shape = np.shape(probs)[:-1]
    u = rng.random(shape).reshape(-1)
    return np.array([draw(p, x) for p, x in zip(_rows(probs), u)], dtype=np.int64).reshape(shape)
