"""Power of the report's planned tests, from simulated measures: the share of studies that reject.

`rejection_rates` takes many replications of a study's measure (one answer per
participant per condition, as `coachlab report` analyses) and runs on all of them at
once the tests the report runs, through the same functions of `analysis.stats` (the
report calls them one study at a time): each condition's signed-rank test with its
planned alternative, Kruskal-Wallis, and the Bonferroni-corrected pairwise tests. A
test that cannot be computed counts as not rejecting. The data come from whoever
simulated them; this module never imports the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations
from typing import Any, Mapping, Sequence

import numpy as np

from analysis.stats import bonferroni, kruskal_rows, mann_whitney_rows, signed_rank_rows

HEADLINE = "kruskal_wallis"
"""The test whose power picks the sample size (the paper's main effect across conditions)."""


@dataclass(frozen=True)
class PowerAtSize:
    """Rejection shares at one sample size (in [0, 1])."""

    participants: int
    per_condition: Mapping[str, int]
    reps: int
    kruskal_wallis: float
    wilcoxon: Mapping[str, float]
    pairwise: Mapping[str, float]
    """Keyed "a-b", rejection of the Bonferroni-adjusted p."""

    def mc_error(self, power: float) -> float:
        """Binomial standard error of a share estimated from `reps` replications."""
        return math.sqrt(power * (1.0 - power) / self.reps)


def _rejects(result, alpha: float, pvalue=None) -> float:
    p = result.pvalue if pvalue is None else pvalue
    return float(np.mean(result.computable & (np.nan_to_num(p, nan=1.0) < alpha)))


def rejection_rates(measured: Mapping[str, np.ndarray], *, alpha: float = 0.05,
                    alternatives: Mapping[str, str] | None = None) -> PowerAtSize:
    """`measured[condition]` is (reps, participants): one simulated study per row, the
    conditions in the study's order; `alternatives` are the planned signed-rank
    alternatives (two-sided where absent), as the report takes them from the study's facts."""
    reps = {v.shape[0] for v in measured.values()}
    if len(reps) != 1:
        raise ValueError("every condition needs the same number of replications")
    alt = alternatives or {}
    wilcoxon = {c: _rejects(signed_rank_rows(v, alt.get(c, "two-sided")), alpha) for c, v in measured.items()}
    kruskal = kruskal_rows(list(measured.values()))
    pairs = list(combinations(measured, 2))
    tests = [mann_whitney_rows(measured[a], measured[b]) for a, b in pairs]
    adjusted = bonferroni(np.stack([t.pvalue for t in tests], axis=-1))
    pairwise = {f"{a}-{b}": _rejects(t, alpha, adjusted[:, i]) for i, ((a, b), t) in enumerate(zip(pairs, tests))}
    return PowerAtSize(participants=sum(v.shape[1] for v in measured.values()),
                       per_condition={c: v.shape[1] for c, v in measured.items()}, reps=reps.pop(),
                       kruskal_wallis=_rejects(kruskal, alpha), wilcoxon=wilcoxon, pairwise=pairwise)


def n_for(sizes: Sequence[PowerAtSize], target: float) -> int | None:
    """The smallest simulated sample size whose headline power reaches `target` (None if none)."""
    reached = [s.participants for s in sizes if getattr(s, HEADLINE) >= target]
    return min(reached) if reached else None


def to_json(sizes: Sequence[PowerAtSize], **facts: Any) -> dict[str, Any]:
    """The documented shape (docs/models-and-power.md); `facts` (alpha, trainer, seed, ...) are added as given."""
    return {
        **facts,
        "headline": HEADLINE,
        "sizes": [{"participants": s.participants, "per_condition": dict(s.per_condition), "reps": s.reps,
                   "kruskal_wallis": s.kruskal_wallis, "wilcoxon": dict(s.wilcoxon), "pairwise": dict(s.pairwise)}
                  for s in sizes],
        "n_for_80": n_for(sizes, 0.8),
        "n_for_90": n_for(sizes, 0.9),
    }


def _pct(share: float) -> str:
    return f"{100 * share:.1f} %"


def to_markdown(sizes: Sequence[PowerAtSize], *, alpha: float, trainer: str) -> str:
    """One row per sample size, then where the headline test reaches 80 % and 90 %."""
    conditions = list(sizes[0].wilcoxon)
    pairs = list(sizes[0].pairwise)
    head = ["N", "per condition", "Kruskal-Wallis"] + [f"Wilcoxon {c}" for c in conditions] + pairs
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for s in sizes:
        cells = [str(s.participants), "/".join(str(n) for n in s.per_condition.values()), _pct(s.kruskal_wallis)]
        cells += [_pct(s.wilcoxon[c]) for c in conditions] + [_pct(s.pairwise[p]) for p in pairs]
        lines.append("| " + " | ".join(cells) + " |")
    worst = max(s.mc_error(0.5) for s in sizes)
    parts = [f"# Power of the planned tests ({trainer} crowd, alpha = {alpha:g})",
             f"Share of {sizes[0].reps} simulated studies per size in which each test rejects "
             f"(Monte Carlo standard error at most {_pct(worst)}). Pairwise tests are two-sided "
             f"Mann-Whitney with the Bonferroni correction, as in `coachlab report`.",
             "\n".join(lines)]
    for target in (0.8, 0.9):
        n = n_for(sizes, target)
        largest = max(s.participants for s in sizes)
        parts.append(f"- {int(target * 100)} % power for the Kruskal-Wallis test: "
                     + (f"N = {n} (the smallest size simulated that reaches it)." if n is not None
                        else f"not reached at any size simulated (up to N = {largest})."))
    return "\n\n".join(parts) + "\n"
