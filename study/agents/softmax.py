"""The softmax (Boltzmann) policy, its log-gradient and inverse-CDF sampling, shared by COACH and the robot.

COACH's actor is pi(a|s) = exp(beta theta(s,a)) / sum_b exp(beta theta(s,b)).
For that policy the gradient of log pi(a|s) with respect to the preferences of
state s is beta (onehot(a) - pi(.|s)); with linear preferences
theta_a . phi(s) it is beta (onehot(a) - pi(.|s)) outer phi(s).

Each is written once, for one state's row, as a compiled function (`softmax_row`,
`add_grad_log_softmax`, `sample_row`) that the cliff world's compiled loop calls step by
step; `softmax`, `grad_log_softmax` and `sample` apply the same functions to every row of
an array with any leading batch axes (a runs axis, for example).
"""

from __future__ import annotations

import numpy as np

from study.jit import jit, jit_inline

__all__ = ["softmax_row", "add_grad_log_softmax", "sample_row",
           "softmax", "grad_log_softmax", "grad_log_softmax_linear", "sample"]


@jit_inline
def softmax_row(prefs, beta, out):
    """out = exp(beta x - m) / sum_b exp(beta x_b - m) with m = max_b beta x_b, so it never overflows."""
    n = len(prefs)
    top = prefs[0] * beta
    for b in range(1, n):
        if prefs[b] * beta > top:
            top = prefs[b] * beta
    total = 0.0
    for b in range(n):
        out[b] = np.exp(beta * prefs[b] - top)
        total += out[b]
    for b in range(n):
        out[b] /= total


@jit_inline
def add_grad_log_softmax(pi, a, beta, scale, out):
    """out += scale grad log pi(a) = scale beta (onehot(a) - pi), for one state's probabilities pi."""
    for b in range(len(pi)):
        out[b] += scale * (beta * ((1.0 if b == a else 0.0) - pi[b]))


@jit_inline
def sample_row(probs, u):
    """The action whose cumulative probability first exceeds u times the total (u uniform in [0, 1))."""
    n = len(probs)
    total = 0.0
    for b in range(n):
        total += probs[b]
    x, cdf, count = u * total, 0.0, 0
    for b in range(n):
        cdf += probs[b]
        if x >= cdf:
            count += 1
    return min(count, n - 1)


@jit
def _softmax_rows(prefs, beta, out):
    for i in range(prefs.shape[0]):
        softmax_row(prefs[i], beta, out[i])


@jit
def _grad_rows(pi, actions, beta, out):
    for i in range(pi.shape[0]):
        add_grad_log_softmax(pi[i], actions[i], beta, 1.0, out[i])


@jit
def _sample_rows(probs, u, out):
    for i in range(probs.shape[0]):
        out[i] = sample_row(probs[i], u[i])


def _rows(x: np.ndarray) -> np.ndarray:
    """x as a C-ordered float (rows, last axis) array."""
    x = np.ascontiguousarray(x, dtype=float)
    return x.reshape(-1, x.shape[-1])


def softmax(prefs: np.ndarray, beta: float = 1.0) -> np.ndarray:
    """`softmax_row` over the last axis of prefs (..., n_actions)."""
    rows = _rows(prefs)
    out = np.empty_like(rows)
    _softmax_rows(rows, float(beta), out)
    return out.reshape(np.shape(prefs))


def grad_log_softmax(prefs: np.ndarray, action: np.ndarray | int, beta: float = 1.0) -> np.ndarray:
    """d log pi(a) / d prefs = beta (onehot(a) - pi), for tabular preferences.

    prefs: (..., n_actions), the preferences of the visited state(s);
    action: integer array of shape (...) (or a scalar) naming the action taken.
    Returns an array shaped like prefs.
    """
    pi = _rows(softmax(prefs, beta))
    out = np.zeros_like(pi)
    _grad_rows(pi, np.broadcast_to(np.asarray(action, dtype=np.int64), np.shape(prefs)[:-1]).ravel(), float(beta), out)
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
    g = grad_log_softmax(prefs, action, beta)
    return g[..., :, None] * np.asarray(features, dtype=float)[..., None, :]


def sample(probs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One action per row of probs (..., n_actions), by `sample_row` with one uniform each from rng."""
    u = rng.random(np.shape(probs)[:-1])
    rows = _rows(probs)
    out = np.empty(len(rows), dtype=np.int64)
    _sample_rows(rows, np.ravel(u), out)
    return out.reshape(np.shape(probs)[:-1])
