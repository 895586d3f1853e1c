"""The paper's rank tests, written to give R's numbers to the last digit.

Each function mirrors one R call (quoted in its docstring) on the normal
approximation with the tie correction and no continuity correction. scipy's
own `wilcoxon` / `mannwhitneyu` differ from R in zero handling and defaults,
so the arithmetic is done here and only the normal and chi-squared tails come
from scipy. Every test returns a frozen dataclass and prints nothing; a test
that cannot be computed (no non-zero values, every value tied) says so in
`computable` / `reason` instead of raising.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.stats import chi2, norm, rankdata

ALTERNATIVES = ("two-sided", "greater", "less")


@dataclass(frozen=True)
class WilcoxonResult:
    """One-sample Wilcoxon signed-rank test of `x` against 0."""

    statistic: float
    """V, the sum of the ranks of the positive values (0 when every value is 0, as R)."""
    z: float
    """(V - n(n+1)/4) / sigma, sigma with the tie correction."""
    pvalue: float
    n: int
    """Non-zero values, the n the test uses."""
    zeros: int
    """Zeros dropped before ranking (as R does)."""
    alternative: str
    method: str = "Wilcoxon signed rank test (normal approximation, tie-corrected, no continuity correction)"
    computable: bool = True
    reason: str = ""


@dataclass(frozen=True)
class KruskalResult:
    """Kruskal-Wallis rank-sum test across groups."""

    statistic: float
    """H, divided by the tie correction 1 - sum(t^3 - t) / (n^3 - n)."""
    df: int
    pvalue: float
    n: int
    method: str = "Kruskal-Wallis rank sum test (tie-corrected)"
    computable: bool = True
    reason: str = ""


@dataclass(frozen=True)
class MannWhitneyResult:
    """Two-sample Wilcoxon rank-sum (Mann-Whitney) test of `a` against `b`."""

    statistic: float
    """W, the U of the first group: rank sum of `a` minus n_a(n_a+1)/2."""
    z: float
    pvalue: float
    n_a: int
    n_b: int
    alternative: str = "two-sided"
    method: str = "Wilcoxon rank sum test (normal approximation, tie-corrected, no continuity correction)"
    computable: bool = True
    reason: str = ""

    @property
    def n(self) -> int:
        """Both groups together, as `n` of the other results."""
        return self.n_a + self.n_b


def _as_array(values: Sequence[float]) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        raise ValueError("values must be a flat sequence of finite numbers")
    return arr


def _tie_term(values: np.ndarray) -> float:
    """sum(t^3 - t) over groups of tied values (R's `table(r)`)."""
    _, counts = np.unique(values, return_counts=True)
    counts = counts.astype(float)
    return float(np.sum(counts**3 - counts))


def _normal_p(z: float, alternative: str) -> float:
    if alternative == "less":
        return float(norm.cdf(z))
    if alternative == "greater":
        return float(norm.sf(z))
    if alternative == "two-sided":
        return float(2.0 * min(norm.cdf(z), norm.sf(z)))
    raise ValueError(f"alternative must be one of {ALTERNATIVES}, not {alternative!r}")


def wilcoxon_signed_rank(x: Sequence[float], alternative: str = "two-sided") -> WilcoxonResult:
    """As R's `wilcox.test(x, mu = 0, alternative = ..., exact = FALSE, correct = FALSE)`.

    Zeros are dropped, |x| gets mid-ranks, V = sum of positive ranks,
    sigma^2 = n(n+1)(2n+1)/24 - sum(t^3 - t)/48.
    """
    if alternative not in ALTERNATIVES:
        raise ValueError(f"alternative must be one of {ALTERNATIVES}, not {alternative!r}")
    arr = _as_array(x)
    zeros = int(np.sum(arr == 0))
    nonzero = arr[arr != 0]
    n = int(nonzero.size)
    if n == 0:
        return WilcoxonResult(0.0, math.nan, math.nan, 0, zeros, alternative,
                              computable=False, reason="no non-zero values")
    ranks = rankdata(np.abs(nonzero))  # mid-ranks, as R's rank()
    v = float(np.sum(ranks[nonzero > 0]))
    sigma = math.sqrt(n * (n + 1) * (2 * n + 1) / 24.0 - _tie_term(ranks) / 48.0)
    z = (v - n * (n + 1) / 4.0) / sigma
    return WilcoxonResult(v, z, _normal_p(z, alternative), n, zeros, alternative)


def kruskal_wallis(groups: Sequence[Sequence[float]]) -> KruskalResult:
    """As R's `kruskal.test(list(g1, g2, ...))`: H with the tie correction, df = k - 1."""
    arrays = [_as_array(g) for g in groups]
    arrays = [a for a in arrays if a.size > 0]
    k = len(arrays)
    pooled = np.concatenate(arrays) if arrays else np.empty(0)
    n = int(pooled.size)
    if k < 2:
        return KruskalResult(math.nan, max(k - 1, 0), math.nan, n,
                             computable=False, reason="fewer than two non-empty groups")
    ties = 1.0 - _tie_term(pooled) / (float(n) ** 3 - n)
    if ties == 0.0:
        return KruskalResult(math.nan, k - 1, math.nan, n,
                             computable=False, reason="all values are tied")
    ranks = rankdata(pooled)
    total, start = 0.0, 0
    for a in arrays:
        r = ranks[start:start + a.size]
        total += float(np.sum(r)) ** 2 / a.size
        start += a.size
    h = (12.0 * total / (n * (n + 1)) - 3.0 * (n + 1)) / ties
    return KruskalResult(h, k - 1, float(chi2.sf(h, k - 1)), n)


def mann_whitney(a: Sequence[float], b: Sequence[float]) -> MannWhitneyResult:
    """As R's `wilcox.test(a, b, exact = FALSE, correct = FALSE)`, two-sided.

    sigma^2 = n_a n_b / 12 * ((n + 1) - sum(t^3 - t) / (n (n - 1))).
    """
    xa, xb = _as_array(a), _as_array(b)
    na, nb = int(xa.size), int(xb.size)
    if na == 0 or nb == 0:
        return MannWhitneyResult(math.nan, math.nan, math.nan, na, nb,
                                 computable=False, reason="an empty group")
    pooled = np.concatenate([xa, xb])
    ranks = rankdata(pooled)
    w = float(np.sum(ranks[:na])) - na * (na + 1) / 2.0
    n = na + nb
    var = (na * nb / 12.0) * ((n + 1) - _tie_term(ranks) / (n * (n - 1)))
    if var <= 0.0:
        return MannWhitneyResult(w, math.nan, math.nan, na, nb,
                                 computable=False, reason="all values are tied")
    z = (w - na * nb / 2.0) / math.sqrt(var)
    return MannWhitneyResult(w, z, _normal_p(z, "two-sided"), na, nb)


def bonferroni(pvalues: Sequence[float]) -> list[float]:
    """As R's `p.adjust(p, "bonferroni")`: each p times the number of tests, capped at 1.

    NaN (a test that was not computable) stays NaN and, as in R, is not counted.
    """
    m = sum(1 for p in pvalues if not math.isnan(p))
    return [p if math.isnan(p) else min(1.0, p * m) for p in pvalues]
