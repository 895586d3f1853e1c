"""What every per-person model comparison shares: one model's fit, a person's fits ranked by AIC,
and how clear a finding must be (the dog study's feedback models, analysis.dog.feedback_models;
the live sessions' press models, analysis.live.press_models)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from scipy.stats import norm


@dataclass(frozen=True)
class ModelFit:
    """One model's maximum-likelihood fit to one person (the dog study's answers here, the robot
    study's presses in analysis.live.press_models)."""

    model: str
    params: Mapping[str, float]
    """The model's parameters by name: here bias, the model's weights, sigma, snaps (1.0 or 0.0)
    and untouched (pi); for presses c_minus, c_plus and (but for the constant) w."""
    loglik: float
    k: int
    """Free parameters."""

    @property
    def aic(self) -> float:
        return 2.0 * self.k - 2.0 * self.loglik


class RankedFits:
    """For a person's `fits` (model name -> ModelFit) over the class's `models`: AICs, the best, its margin."""

    models: tuple[str, ...]
    fits: Mapping[str, ModelFit]

    @property
    def aic(self) -> dict[str, float]:
        return {m: self.fits[m].aic for m in self.models}

    @property
    def best(self) -> str:
        return min(self.models, key=lambda m: self.fits[m].aic)

    @property
    def margin(self) -> float:
        """AIC of the runner-up minus AIC of the best model."""
        ranked = sorted(self.aic.values())
        return ranked[1] - ranked[0]


CLEAR_MARGIN = 2.0
"""AIC units by which a best model must lead the next to count as clear."""


WIDE_INTERVAL = 0.3
"""A share whose 95 % interval is wider than this is too uncertain to report as a finding."""


def wilson(share: float, n: int, level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial share."""
    z = float(norm.ppf(0.5 + level / 2))
    centre = (share + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(share * (1 - share) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)
