"""The slider's noise model: the probability of a recorded answer given the value a person means.

A touched answer is a lapse (uniform on [-50, 50], probability LAPSE, fixed) or the
latent y = mu + N(0, sigma^2), rounded, clipped to [-50, 50] (so -50 and 50 collect
the tails) and, for a person who snaps, moved to a labelled point within SNAP_WINDOW.
So each answer stands for an interval of latent values (interval censoring):

    P(v) = LAPSE * |I(v) & [-50, 50]| / 100 + (1 - LAPSE) * (Phi((hi - mu) / sigma) - Phi((lo - mu) / sigma))

with I(v) = [lo, hi] = [v - 0.5, v + 0.5]; (-inf, -49.5] for -50 and [49.5, inf) for 50;
for a snapper [L - 5.5, L + 5.5] for a label L (+-50: [44.5, inf) and its mirror) and
empty for any other value within 5 of a label. An untouched slider (0, touched = 0)
is a point mass with the person's untouched share, outside this model.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

LABELS = (-50.0, -25.0, 25.0, 50.0)
"""Labelled slider points (0, "do nothing", is reached by leaving the slider alone)."""
SNAP_WINDOW = 5.0
"""A snapper's answer within this many units of a label is recorded as the label."""
LAPSE = 0.03
"""Share of touched answers drawn uniformly (inattention); fixed, it keeps outliers from steering a fit."""
LOW, HIGH = -50.0, 50.0
FAR = 1e6
"""Stands for an infinite bound (ndtr and the density are exactly 0 or 1 there)."""


def bins(value: np.ndarray, snaps: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Latent interval [lo, hi] that gives each value, and its share of [-50, 50] (the
    lapse's probability). An answer a snapper cannot give gets lo > hi."""
    lo, hi = value - 0.5, value + 0.5
    reach = SNAP_WINDOW + 0.5 if snaps else 0.5
    for label in LABELS:
        on = value == label
        lo, hi = np.where(on, label - reach, lo), np.where(on, label + reach, hi)
        if snaps:
            near = ~on & (np.abs(value - label) <= SNAP_WINDOW)
            lo, hi = np.where(near, 1.0, lo), np.where(near, 0.0, hi)
    lo = np.where(value <= LOW, -FAR, lo)
    hi = np.where(value >= HIGH, FAR, hi)
    uniform = np.clip(np.minimum(hi, HIGH) - np.maximum(lo, LOW), 0.0, None) / (HIGH - LOW)
    return lo, hi, uniform


def _phi(z: np.ndarray) -> np.ndarray:
    return np.exp(-0.5 * z * z) * (1.0 / np.sqrt(2.0 * np.pi))


def answer_loglik(mu: np.ndarray, log_sigma: np.ndarray, weight: np.ndarray, intervals, derivatives: bool = True):
    """Log-likelihood of each person's answers (rows; `weight` 0 leaves an answer out).

    Returns (loglik (N,), and with `derivatives` per answer d/dmu, d2/dmu2, d2/dmu ds,
    and per person d/ds, d2/ds2, where s = log sigma), for Newton steps.
    """
    lo, hi, uniform = intervals
    sigma = np.exp(log_sigma)[:, None]
    zl, zh = (lo - mu) / sigma, (hi - mu) / sigma
    normal = np.clip(ndtr(zh) - ndtr(zl), 0.0, None)
    p = np.where(weight > 0, LAPSE * uniform + (1.0 - LAPSE) * normal, 1.0)
    loglik = np.sum(weight * np.log(p), axis=1)
    if not derivatives:
        return loglik
    fl, fh = _phi(zl), _phi(zh)
    a = weight * (1.0 - LAPSE) / p
    n_mu = (fl - fh) / sigma
    n_s = zl * fl - zh * fh
    n_mumu = (zl * fl - zh * fh) / sigma**2
    n_mus = ((zl * zl - 1.0) * fl - (zh * zh - 1.0) * fh) / sigma
    n_ss = zl * fl * (zl * zl - 1.0) - zh * fh * (zh * zh - 1.0)
    g_mu, g_s = a * n_mu, a * n_s
    h_mumu = a * n_mumu - g_mu * g_mu / np.where(weight > 0, weight, 1.0)
    h_mus = a * n_mus - g_mu * g_s / np.where(weight > 0, weight, 1.0)
    h_ss = a * n_ss - g_s * g_s / np.where(weight > 0, weight, 1.0)
    return loglik, g_mu, h_mumu, h_mus, g_s.sum(axis=1), h_ss.sum(axis=1)


def sample_answers(mu: np.ndarray, sigma: np.ndarray, snaps: np.ndarray, untouched: np.ndarray,
                   rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Answers drawn from this noise model (the inverse of `answer_loglik`): (value, touched).

    Per person (rows) sigma, snaps and the untouched share; per answer mu. A lapse is drawn
    uniformly and then recorded like any other answer (rounded, clipped, snapped), which is
    what `bins` assumes of it."""
    sigma, snaps, untouched = (np.asarray(a)[:, None] for a in (sigma, snaps, untouched))
    latent = np.where(rng.random(mu.shape) < LAPSE, rng.uniform(LOW, HIGH, mu.shape),
                      mu + sigma * rng.standard_normal(mu.shape))
    value = np.clip(np.round(latent), LOW, HIGH)
    labels = np.array(LABELS)
    nearest = labels[np.argmin(np.abs(value[..., None] - labels), axis=-1)]
    value = np.where(snaps & (np.abs(nearest - value) <= SNAP_WINDOW), nearest, value)
    touched = rng.random(mu.shape) >= untouched
    return np.where(touched, value, 0.0), touched.astype(float)
