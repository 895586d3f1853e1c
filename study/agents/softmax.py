"""The softmax (Boltzmann) policy and its log-gradient, shared by COACH and the robot.

COACH's actor is pi(a|s) = exp(beta theta(s,a)) / sum_b exp(beta theta(s,b)).
For that policy the gradient of log pi(a|s) with respect to the preferences of
state s is beta (onehot(a) - pi(.|s)); with linear preferences
theta_a . phi(s) it is beta (onehot(a) - pi(.|s)) outer phi(s). Both are written
here once, over any leading batch axes (a runs axis, for example).
"""

from __future__ import annotations

import numpy as np

__all__ = ["softmax", "grad_log_softmax", "grad_log_softmax_linear", "sample"]


def softmax(prefs: np.ndarray, beta: float = 1.0) -> np.ndarray:
    """exp(beta x) / sum exp(beta x) over the last axis, shifted by the max so it never overflows."""
    z = beta * np.asarray(prefs, dtype=float)
    z = z - z.max(axis=-1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=-1, keepdims=True)


def grad_log_softmax(prefs: np.ndarray, action: np.ndarray | int, beta: float = 1.0) -> np.ndarray:
    """d log pi(a) / d prefs = beta (onehot(a) - pi), for tabular preferences.

    prefs: (..., n_actions), the preferences of the visited state(s);
    action: integer array of shape (...) (or a scalar) naming the action taken.
    Returns an array shaped like prefs.
    """
    pi = softmax(prefs, beta)
    onehot = np.zeros_like(pi)
    a = np.asarray(action)
    np.put_along_axis(onehot, a[..., None], 1.0, axis=-1)
    return beta * (onehot - pi)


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
    """One action per row of probs (..., n_actions) by inverse CDF with one uniform each."""
    cdf = np.cumsum(probs, axis=-1)
    u = rng.random(cdf.shape[:-1])[..., None] * cdf[..., -1:]
    return np.minimum((u >= cdf).sum(axis=-1), probs.shape[-1] - 1)
