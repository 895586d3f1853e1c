"""The real-time learners' linear action preferences over the camera features."""

from __future__ import annotations

import numpy as np


class LinearModel:
    """h_a(x) = W_a . x + tanh(theta_a): the paper's representation, shared with TAMER."""

    def __init__(self, n_actions: int, n_features: int, rng: np.random.Generator, bias_init: float):
        self.W = np.zeros((n_actions, n_features))
        self.theta = rng.uniform(-bias_init, bias_init, n_actions)  # authors: U(-0.03, 0.03)

    def values(self, x: np.ndarray) -> np.ndarray:
        return self.W @ x + np.tanh(self.theta)

    def bias_grad(self) -> np.ndarray:
        return 1.0 - np.tanh(self.theta) ** 2
