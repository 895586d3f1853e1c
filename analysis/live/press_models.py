"""Does a trainer's press follow the action's quality (TAMER's reading) or its advantage (COACH's)?

Each training decision t of a person's session is one observation: y_t = +1 or -1 when
presses of that sign were credited to it, 0 when none was. Its features (from the live
log replayed: server/reports/presses.py) are the quality q_t = q(s_t, a_t) of the
action taken for the behaviour trained (+1 right, -1 wrong, 0 anything goes) and
e_t = sum_b pi(b|s_t) q(s_t, b), the quality the robot's policy gets in expectation there;
the advantage is q_t - e_t. Three models of y_t, each an ordered logit on one index
eta_t = w x_t (docs/robot-study.md derives the choice):

    P(y_t = -1) = F(c_minus - eta_t),  P(y_t <= 0) = F(c_plus - eta_t),  F the logistic

    constant    x_t = 0              c_minus, c_plus           k = 2
    quality     x_t = q_t            c_minus, c_plus, w >= 0   k = 3   (TAMER's reading)
    advantage   x_t = q_t - e_t      c_minus, c_plus, w >= 0   k = 3   (COACH's reading)

A higher index makes a +1 likelier and a -1 less likely, and an index near 0 makes no
press likeliest, so the model speaks to the rate of presses as well as to their sign: a
robot that already does what is right, whose right actions have an advantage near 0, gets
few presses under COACH's reading and as many +1 as ever under TAMER's. The pooled test
blends the two, x_t = q_t - rho e_t, with one rho for everyone (rho = 0 quality, 1
advantage) and per-person thresholds and weights.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.special import expit
from scipy.stats import chi2

from analysis.fits import ModelFit
from analysis.newton import newton_best

MODELS = ("quality", "advantage", "constant")
RHO = {"quality": 0.0, "advantage": 1.0}
"""The pooled blend's rho of each model."""
WEIGHT_BOUNDS = (0.0, 50.0)
"""w >= 0: both readings say a better action is likelier to get a +1; a person pressing the other
way round is described by neither, and falls to the constant floor."""
CUT_BOUNDS = (-40.0, 40.0)
LOG_GAP_BOUNDS = (np.log(1e-3), np.log(80.0))
RHO_BOUNDS = (-10.0, 10.0)
"""rho < 0: presses follow the policy's expected quality in the scene as well as the action's own
(what a person sees of a robot that samples its actions is their blend; at -10 almost that alone);
rho > 1: more than the advantage."""
MIN_PRESSES = 10
"""Presses a person needs to enter the pooled test."""
MIN_SPREAD = 0.05
"""The pooled test needs the two readings to differ: the standard deviation of the advantage over a
person's decisions at least this. A greedy robot (TAMER's) takes the action its policy puts all
its weight on, so e_t is that action's quality and its advantage is 0 on every decision: its
trainer's presses may follow the quality, but cannot say anything about rho."""


@dataclass(frozen=True)
class Decisions:
    """One person's training decisions: the press credited to each and its features."""

    participant_id: str
    algorithm: str
    press: np.ndarray
    """+1, -1 or 0 per decision."""
    quality: np.ndarray
    """q(s_t, a_t)."""
    expected: np.ndarray
    """sum_b pi(b|s_t) q(s_t, b)."""
    counts: Mapping[str, int] = field(default_factory=dict)
    """What was left out on the way (presses of +4, presses with no decision to credit, ...)."""

    @property
    def advantage(self) -> np.ndarray:
        return self.quality - self.expected


class DecisionStack:
    """Everyone's decisions as (people, decisions) arrays, padded; `weight` 1 where a decision is."""

    def __init__(self, people: Sequence[Decisions]):
        t = max([len(p.press) for p in people] + [1])

        def pad(values) -> np.ndarray:
            out = np.zeros((len(people), t))
            for i, v in enumerate(values):
                out[i, :len(v)] = v
            return out

        self.press = pad([p.press for p in people])
        self.quality = pad([p.quality for p in people])
        self.expected = pad([p.expected for p in people])
        self.weight = pad([np.ones(len(p.press)) for p in people])

    def x(self, rho: float) -> np.ndarray:
        return self.quality - rho * self.expected


def _loglik_u(u1: np.ndarray, u2: np.ndarray, y: np.ndarray, weight: np.ndarray, derivatives: bool):
    """The ordered logit's log-likelihood of each observation in u1 = c_minus - eta, u2 = c_plus - eta
    (u2 > u1), and its first and second derivatives in (u1, u2), weighted. The middle category's
    F(u2) - F(u1) is written F(u2) F(-u1) (1 - exp(u1 - u2)), which neither cancels nor underflows."""
    minus, zero, plus = (y < 0) * weight, (y == 0) * weight, (y > 0) * weight
    gap = -np.expm1(u1 - u2)
    log_f1, log_not_f2 = -np.logaddexp(0.0, -u1), -np.logaddexp(0.0, u2)
    log_p0 = -np.logaddexp(0.0, -u2) - np.logaddexp(0.0, u1) + np.log(np.maximum(gap, 1e-300))
    ll = minus * log_f1 + zero * log_p0 + plus * log_not_f2
    if not derivatives:
        return ll
    f1, f2, not_f1, not_f2 = expit(u1), expit(u2), expit(-u1), expit(-u2)
    r1 = f1 / (f2 * gap)          # F'(u1) / (F(u2) - F(u1))
    r2 = not_f2 / (not_f1 * gap)  # F'(u2) / (F(u2) - F(u1))
    g1 = minus * not_f1 - zero * r1
    g2 = zero * r2 - plus * f2
    h11 = -minus * f1 * not_f1 - zero * (r1 * (not_f1 - f1) + r1 ** 2)
    h22 = zero * (r2 * (not_f2 - f2) - r2 ** 2) - plus * f2 * not_f2
    h12 = zero * r1 * r2
    return ll, g1, g2, h11, h22, h12


def _objective(x: np.ndarray, y: np.ndarray, weight: np.ndarray, slope: bool):
    """The negative log-likelihood of theta = (c_minus, log gap[, w]) per person (c_plus = c_minus + gap)."""

    def objective(theta, rows, derivatives=True):
        c1, gap = theta[:, 0:1], np.exp(theta[:, 1:2])
        eta = theta[:, 2:3] * x[rows] if slope else 0.0
        out = _loglik_u(c1 - eta, c1 + gap - eta, y[rows], weight[rows], derivatives)
        if not derivatives:
            return -out.sum(axis=1)
        ll, g1, g2, h11, h22, h12 = out
        # u1 = c1 - w x, u2 = c1 + gap - w x: the chain rule in (c1, log gap, w), summed over decisions
        g, h, h2 = g1 + g2, h11 + h22 + 2 * h12, h22 + h12
        gap = gap[:, 0]
        k = 3 if slope else 2
        grad = np.empty((len(rows), k))
        hess = np.empty((len(rows), k, k))
        grad[:, 0], grad[:, 1] = g.sum(1), gap * g2.sum(1)
        hess[:, 0, 0] = h.sum(1)
        hess[:, 0, 1] = hess[:, 1, 0] = gap * h2.sum(1)
        hess[:, 1, 1] = gap ** 2 * h22.sum(1) + gap * g2.sum(1)  # d2 u2 / d(log gap)2 = gap
        if slope:
            xr = x[rows]
            grad[:, 2] = -(xr * g).sum(1)
            hess[:, 0, 2] = hess[:, 2, 0] = -(xr * h).sum(1)
            hess[:, 1, 2] = hess[:, 2, 1] = -gap * (xr * h2).sum(1)
            hess[:, 2, 2] = (xr * xr * h).sum(1)
        return -ll.sum(axis=1), -grad, -hess

    return objective


def _bounds(slope: bool) -> tuple[np.ndarray, np.ndarray]:
    lower = [CUT_BOUNDS[0], LOG_GAP_BOUNDS[0]] + ([WEIGHT_BOUNDS[0]] if slope else [])
    upper = [CUT_BOUNDS[1], LOG_GAP_BOUNDS[1]] + ([WEIGHT_BOUNDS[1]] if slope else [])
    return np.array(lower), np.array(upper)


def _rates_start(stack: DecisionStack) -> np.ndarray:
    """Thresholds matching each person's share of -1, 0 and +1 decisions (w = 0)."""
    n = np.maximum(stack.weight.sum(axis=1), 1.0)
    minus = np.clip(((stack.press < 0) * stack.weight).sum(axis=1) / n, 1e-4, 0.5)
    plus = np.clip(((stack.press > 0) * stack.weight).sum(axis=1) / n, 1e-4, 0.5)
    c1 = np.log(minus / (1 - minus))
    c2 = np.log((1 - plus) / plus)
    return np.stack([c1, np.log(np.clip(c2 - c1, np.exp(LOG_GAP_BOUNDS[0]), np.exp(LOG_GAP_BOUNDS[1])))], axis=1)


def fit_index(stack: DecisionStack, x: np.ndarray | None, starts: Sequence[np.ndarray] = (),
              who: np.ndarray | None = None, rates: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The MLE of the ordered logit on w x (x None: no slope) for every person (or those `who` picks):
    theta (N, 2 or 3) and the log-likelihood (N,). Starts: (with `rates`) the thresholds of each
    person's press rates with w = 0, 1 and 5, and `starts`; each person keeps the best."""
    rows = np.arange(len(stack.press)) if who is None else np.flatnonzero(who)
    slope = x is not None
    objective = _objective(x[rows] if slope else None, stack.press[rows], stack.weight[rows], slope)
    lower, upper = _bounds(slope)
    base = _rates_start(stack)[rows]
    tries = ([np.concatenate([base, np.full((len(rows), 1), w)], axis=1) for w in (0.0, 1.0, 5.0)] if slope else [base]
             ) if rates else []
    tries += [s[rows] for s in starts]
    best, best_nll = newton_best(objective, tries, lower, upper)
    return best, -best_nll


def _fits(model: str, theta: np.ndarray, loglik: np.ndarray) -> list[ModelFit]:
    out = []
    for th, ll in zip(theta, loglik):
        params = {"c_minus": float(th[0]), "c_plus": float(th[0] + np.exp(th[1]))}
        if model != "constant":
            params["w"] = float(th[2])
        out.append(ModelFit(model, params, float(ll), 2 if model == "constant" else 3))
    return out


def fit_all(stack: DecisionStack) -> dict[str, list[ModelFit]]:
    """The three models for everyone; each slope model also starts from the constant fit (w = 0),
    so it fits at least as well as the floor it contains."""
    const_theta, const_ll = fit_index(stack, None)
    from_const = np.concatenate([const_theta, np.zeros((len(const_theta), 1))], axis=1)
    out = {"constant": _fits("constant", const_theta, const_ll)}
    for model in ("quality", "advantage"):
        theta, ll = fit_index(stack, stack.x(RHO[model]), [from_const])
        out[model] = _fits(model, theta, ll)
    return {m: out[m] for m in MODELS}


def _theta(fits: Sequence[ModelFit]) -> np.ndarray:
    return np.array([[f.params["c_minus"], np.log(max(f.params["c_plus"] - f.params["c_minus"], 1e-3)),
                      f.params.get("w", 0.0)] for f in fits])


@dataclass(frozen=True)
class PooledTest:
    """x = q - rho e with one rho for everyone in the test (per-person thresholds and w), profiled:
    its maximum against rho = 0 (TAMER's reading) and against rho = 1 (COACH's reading), df = 1 each."""

    rho: float
    """The shared weight of the policy's expected quality: 0 is pure quality, 1 pure advantage."""
    interval: tuple[float, float]
    """Where the profile stays within chi2(1)'s 95 % point of its maximum (clipped to RHO_BOUNDS)."""
    statistic_quality: float
    """2 (log L(rho hat) - log L(rho = 0)): evidence against TAMER's reading."""
    pvalue_quality: float
    statistic_advantage: float
    """2 (log L(rho hat) - log L(rho = 1)): evidence against COACH's reading."""
    pvalue_advantage: float
    statistic_slope: float
    """2 (log L(rho hat) - log L(constant)): do the presses follow the action at all? Without it
    (every w = 0) rho means nothing and its two tests are not read (df: one w per person and rho;
    conservative, since w >= 0 sits on its bound under the null)."""
    pvalue_slope: float
    included: np.ndarray
    """Mask of the people in the test."""


def pooled_test(stack: DecisionStack, people: Sequence[Decisions], fits: Mapping[str, Sequence[ModelFit]]) -> PooledTest:
    """Profile rho over the people with at least MIN_PRESSES presses whose advantage varies
    (MIN_SPREAD); each rho refits every person's thresholds and w from the previous rho's fit
    (and, at the maximum, from both readings' fits and the press rates), and a reading's own fit counts
    at its rho, so the maximum is never below either reading. The interval: where the profile stays
    within chi2(1)'s 95 % point of the maximum, bisected on each side of the maximum (a profile
    with one peak)."""
    who = np.array([np.sum(p.press != 0) >= MIN_PRESSES and len(p.press) > 1
                    and float(np.std(p.advantage)) >= MIN_SPREAD for p in people], dtype=bool)
    if not who.any():
        return PooledTest(np.nan, (np.nan, np.nan), np.nan, np.nan, np.nan, np.nan, np.nan, np.nan, who)
    views = [_theta(fits["quality"]), _theta(fits["advantage"])]
    last = [views[0]]

    def profile(rho: float, thorough: bool = False) -> float:
        theta, ll = fit_index(stack, stack.x(rho), [*views, last[0]] if thorough else [last[0]], who=who,
                              rates=thorough)
        full = last[0].copy()
        full[who] = theta
        last[0] = full
        return float(ll.sum())

    found = minimize_scalar(lambda rho: -profile(rho), bounds=RHO_BOUNDS, method="bounded", options={"xatol": 1e-2})
    rho, best = float(found.x), profile(float(found.x), thorough=True)
    at_best = last[0]
    at = {}
    for view, r in RHO.items():  # each reading at its rho: its own fits, or the profile's refit if better
        at[view] = max(float(sum(f.loglik for f, w in zip(fits[view], who) if w)), profile(r, thorough=True))
        if at[view] > best:
            rho, best, at_best = r, at[view], last[0]
    stat = {m: max(0.0, 2.0 * (best - at[m])) for m in RHO}
    limit = best - chi2.ppf(0.95, 1) / 2.0
    ends = []
    for bound in RHO_BOUNDS:  # the profile is within reach up to the bound, or crosses on the way: bisect
        last[0] = at_best
        if profile(bound) >= limit:
            ends.append(bound)
            continue
        inner, outer = rho, bound
        while abs(outer - inner) > 0.02:
            middle = (inner + outer) / 2
            last[0] = at_best
            if profile(middle) >= limit:
                inner = middle
            else:
                outer = middle
        ends.append(inner)
    floor = float(sum(f.loglik for f, w in zip(fits["constant"], who) if w))
    slope, df = max(0.0, 2.0 * (best - floor)), int(who.sum()) + 1
    return PooledTest(rho, (float(ends[0]), float(ends[1])),
                      stat["quality"], float(chi2.sf(stat["quality"], 1)),
                      stat["advantage"], float(chi2.sf(stat["advantage"], 1)),
                      slope, float(chi2.sf(slope, df)), who)
