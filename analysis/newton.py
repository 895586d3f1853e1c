"""Many small maximum-likelihood problems solved at once: one per participant, one row each.

The feedback models fit two to four numbers per person; a loop over people would spend
its time in Python. `newton` takes every person's problem as a row and steps all rows
together, dropping each as it converges.
"""

from __future__ import annotations

import numpy as np


def newton(objective, theta: np.ndarray, lower: np.ndarray, upper: np.ndarray,
            iterations: int = 200) -> np.ndarray:
    """Minimise a sum of per-person objectives, each on its own row of `theta`, by damped
    Newton steps (Levenberg-Marquardt) for every person at once, within bounds.
    `objective(theta, rows)` -> (values, gradients, Hessians) of those rows; a person
    leaves the loop once converged."""
    theta = theta.copy()
    n, p = theta.shape
    rows = np.arange(n)
    value, grad, hess = objective(theta, rows)
    damping = np.full(n, 1e-3)
    eye = np.eye(p)
    for _ in range(iterations):
        th = theta[rows]
        scale = np.maximum(np.abs(np.diagonal(hess, axis1=1, axis2=2)).max(axis=1), 1e-8)
        step = np.linalg.solve(hess + (damping[rows] * scale)[:, None, None] * eye, grad[..., None])[..., 0]
        trial = np.clip(th - step, lower, upper)
        new_value, new_grad, new_hess = objective(trial, rows)
        better = new_value < value - 1e-12
        theta[rows] = np.where(better[:, None], trial, th)
        value = np.where(better, new_value, value)
        grad = np.where(better[:, None], new_grad, grad)
        hess = np.where(better[:, None, None], new_hess, hess)
        damping[rows] = np.clip(np.where(better, damping[rows] / 4.0, damping[rows] * 8.0), 1e-9, 1e9)
        free = ~(((theta[rows] <= lower) & (grad > 0)) | ((theta[rows] >= upper) & (grad < 0)))
        going = (np.abs(grad * free).max(axis=1) >= 1e-5) & (damping[rows] < 1e9)
        if not going.any():
            break
        rows, value, grad, hess = rows[going], value[going], grad[going], hess[going]
    return theta


def newton_best(objective, starts, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`newton` from each start in turn (each an array of every row's start, clipped to the bounds);
    per row, the result with the lowest objective: (theta, objective value)."""
    best, best_value = None, None
    for theta0 in starts:
        theta = newton(objective, np.clip(theta0, lower, upper), lower, upper)
        value = objective(theta, np.arange(len(theta)), derivatives=False)
        if best is None:
            best, best_value = theta, value
        else:
            better = value < best_value
            best, best_value = np.where(better[:, None], theta, best), np.where(better, value, best_value)
    return best, best_value
