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

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.stats import chi2, norm, rankdata

ALTERNATIVES = ("two-sided", "greater", "less")

ALPHA = 0.05
"""The level at which every report claims a direction unless told otherwise."""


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


def _as_rows(values: np.ndarray) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 2 or not np.all(np.isfinite(arr)):
        raise ValueError("values must be a (rows, n) array of finite numbers")
    return arr


def _tie_terms(values: np.ndarray, counted: np.ndarray | None = None) -> np.ndarray:
    """Per row, sum(t^3 - t) over groups of tied values (R's `table(r)`), as the sum over
    values of t^2 - 1 where t is the size of the value's group; `counted` masks values out."""
    t = rankdata(values, method="max", axis=-1) - rankdata(values, method="min", axis=-1) + 1.0
    terms = t**2 - 1.0
    return np.sum(terms if counted is None else np.where(counted, terms, 0.0), axis=-1)


def _normal_p(z, alternative: str):
    if alternative == "less":
        return norm.cdf(z)
    if alternative == "greater":
        return norm.sf(z)
    if alternative == "two-sided":
        return 2.0 * np.minimum(norm.cdf(z), norm.sf(z))
    raise ValueError(f"alternative must be one of {ALTERNATIVES}, not {alternative!r}")


def _row(result, reason: str):
    """Row 0 of a result over rows, as the one-sample result with Python numbers."""
    fields = {k: (v[0].item() if isinstance(v, np.ndarray) else v) for k, v in vars(result).items()}
    fields["reason"] = "" if fields["computable"] else reason
    return type(result)(**fields)


def signed_rank_rows(x: np.ndarray, alternative: str = "two-sided") -> WilcoxonResult:
    """`wilcoxon_signed_rank` of every row of `x` (rows, n) at once; the fields are arrays.

    The zeros share the lowest ranks of |x|, so a non-zero value's rank among the
    non-zero ones is its rank minus the row's count of zeros.
    """
    if alternative not in ALTERNATIVES:
        raise ValueError(f"alternative must be one of {ALTERNATIVES}, not {alternative!r}")
    arr = _as_rows(x)
    nonzero = arr != 0
    zeros = np.sum(~nonzero, axis=-1)
    n = arr.shape[-1] - zeros
    absolute = np.abs(arr)
    ranks = rankdata(absolute, axis=-1) - zeros[:, None]  # mid-ranks, as R's rank()
    v = np.sum(np.where(arr > 0, ranks, 0.0), axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        sigma = np.sqrt(n * (n + 1) * (2 * n + 1) / 24.0 - _tie_terms(absolute, nonzero) / 48.0)
        z = np.where(n > 0, (v - n * (n + 1) / 4.0) / sigma, np.nan)
    return WilcoxonResult(v, z, np.where(n > 0, _normal_p(z, alternative), np.nan), n, zeros, alternative,
                          computable=n > 0)


def wilcoxon_signed_rank(x: Sequence[float], alternative: str = "two-sided") -> WilcoxonResult:
    """As R's `wilcox.test(x, mu = 0, alternative = ..., exact = FALSE, correct = FALSE)`.

    Zeros are dropped, |x| gets mid-ranks, V = sum of positive ranks,
    sigma^2 = n(n+1)(2n+1)/24 - sum(t^3 - t)/48.
    """
    return _row(signed_rank_rows(_as_array(x)[None, :], alternative), "no non-zero values")


def kruskal_rows(groups: Sequence[np.ndarray]) -> KruskalResult:
    """`kruskal_wallis` of every row at once: group g is (rows, n_g), every group's row r
    one study; the fields are arrays."""
    arrays = [_as_rows(g) for g in groups]
    arrays = [a for a in arrays if a.shape[-1] > 0]
    k = len(arrays)
    rows = arrays[0].shape[0] if arrays else 1
    n = sum(a.shape[-1] for a in arrays)
    if k < 2:
        nan = np.full(rows, np.nan)
        return KruskalResult(nan, max(k - 1, 0), nan, np.full(rows, n), computable=np.zeros(rows, bool))
    pooled = np.concatenate(arrays, axis=-1)
    ties = 1.0 - _tie_terms(pooled) / (float(n) ** 3 - n)
    ranks = rankdata(pooled, axis=-1)
    total, start = 0.0, 0
    for a in arrays:
        total = total + np.sum(ranks[:, start:start + a.shape[-1]], axis=-1) ** 2 / a.shape[-1]
        start += a.shape[-1]
    with np.errstate(invalid="ignore", divide="ignore"):
        h = np.where(ties > 0, (12.0 * total / (n * (n + 1)) - 3.0 * (n + 1)) / ties, np.nan)
    return KruskalResult(h, k - 1, np.where(ties > 0, chi2.sf(h, k - 1), np.nan), np.full(rows, n),
                         computable=ties > 0)


def kruskal_wallis(groups: Sequence[Sequence[float]]) -> KruskalResult:
    """As R's `kruskal.test(list(g1, g2, ...))`: H with the tie correction, df = k - 1."""
    arrays = [_as_array(g) for g in groups]
    reason = "fewer than two non-empty groups" if sum(a.size > 0 for a in arrays) < 2 else "all values are tied"
    return _row(kruskal_rows([a[None, :] for a in arrays]), reason)


def mann_whitney_rows(a: np.ndarray, b: np.ndarray) -> MannWhitneyResult:
    """`mann_whitney` of every row of `a` (rows, n_a) against the same row of `b`; arrays."""
    xa, xb = _as_rows(a), _as_rows(b)
    na, nb = xa.shape[-1], xb.shape[-1]
    rows = xa.shape[0]
    if na == 0 or nb == 0:
        nan = np.full(rows, np.nan)
        return MannWhitneyResult(nan, nan, nan, na, nb, computable=np.zeros(rows, bool))
    pooled = np.concatenate([xa, xb], axis=-1)
    ranks = rankdata(pooled, axis=-1)
    w = np.sum(ranks[:, :na], axis=-1) - na * (na + 1) / 2.0
    n = na + nb
    var = (na * nb / 12.0) * ((n + 1) - _tie_terms(pooled) / (n * (n - 1)))
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.where(var > 0, (w - na * nb / 2.0) / np.sqrt(var), np.nan)
    return MannWhitneyResult(w, z, np.where(var > 0, _normal_p(z, "two-sided"), np.nan), na, nb,
                             computable=var > 0)


def mann_whitney(a: Sequence[float], b: Sequence[float]) -> MannWhitneyResult:
    """As R's `wilcox.test(a, b, exact = FALSE, correct = FALSE)`, two-sided.

    sigma^2 = n_a n_b / 12 * ((n + 1) - sum(t^3 - t) / (n (n - 1))).
    """
    xa, xb = _as_array(a), _as_array(b)
    reason = "an empty group" if xa.size == 0 or xb.size == 0 else "all values are tied"
    return _row(mann_whitney_rows(xa[None, :], xb[None, :]), reason)


def bonferroni(pvalues):
    """As R's `p.adjust(p, "bonferroni")`: each p times the number of tests, capped at 1.

    NaN (a test that was not computable) stays NaN and, as in R, is not counted. A
    (rows, tests) array is adjusted row by row; a sequence gives a list.
    """
    p = np.asarray(pvalues, dtype=float)
    m = np.sum(~np.isnan(p), axis=-1, keepdims=True)
    adjusted = np.where(np.isnan(p), np.nan, np.minimum(1.0, p * m))
    return adjusted if isinstance(pvalues, np.ndarray) and p.ndim > 1 else [float(v) for v in adjusted]
