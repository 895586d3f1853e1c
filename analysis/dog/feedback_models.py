"""Which feedback model explains each participant: per-person maximum likelihood, AIC, a pooled LRT.

Four models of the mean slider value mu_t a participant means to give on trial t,
each with a per-person bias b (docs/models-and-power.md has the derivations):

    constant           mu = b
    reward             mu = b + w_r r_t              r: the task reward of the cell entered
    task               mu = b + w_q q_t              q: the move's task quality
    policy-dependent   mu = b + w_q q_t + w_d d_t    d = q - e: improvement over the quality
                                                     e the person expects from the dog there

The noise model is the slider's (`analysis.dog.slider`): interval-censored Gaussian
answers with label snapping and lapses, an untouched slider as a point mass at 0 with
the person's untouched share. Snapping is a per-person yes/no chosen by likelihood; the
untouched share and the snap choice count as parameters in every model.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.stats import chi2

from analysis.dog.slider import answer_loglik, bins, sample_answers
from analysis.fits import ModelFit
from analysis.newton import newton_best

MODELS = ("task", "policy-dependent", "reward", "constant")
FEATURES = {"constant": (), "reward": ("reward",), "task": ("quality",), "policy-dependent": ("quality", "improvement")}
WEIGHT_NAMES = {"reward": "w_reward", "quality": "w_quality", "improvement": "w_improvement"}
SIGMA_BOUNDS = (3.0, 500.0)
"""Per-person noise sd in slider units: below a few units a person with few answers is
fitted almost exactly, which says more about the optimiser than about the person."""
MIN_ANSWERS = 10
"""Touched answers a person needs to enter the pooled test."""
WEIGHT_BOUND = 1000.0
RHO_BOUNDS = (-5.0, 5.0)
BOOTSTRAP_SEED = 20170807
"""The parametric bootstrap's generator seed (a report is reproducible)."""
SCREEN, SCREEN_SEED = 32, 20170806
"""Random starting points tried per fit, and their generator's seed (fits are reproducible)."""


@dataclass(frozen=True)
class Answers:
    """One participant's answers to every trial and the features of each judged move."""

    participant_id: str
    condition: str
    value: np.ndarray
    touched: np.ndarray
    quality: np.ndarray
    improvement: np.ndarray
    reward: np.ndarray


class AnswerStack:
    """Answers stacked into (people, trials) arrays, padded; `weight` 1 for a touched answer."""

    def __init__(self, people: Sequence[Answers]):
        t = max(len(a.value) for a in people)

        def pad(name: str, fill: float = 0.0) -> np.ndarray:
            out = np.full((len(people), t), fill)
            for i, a in enumerate(people):
                out[i, :len(a.value)] = getattr(a, name)
            return out

        self.value = pad("value")
        present = np.arange(t) < np.array([len(a.value) for a in people])[:, None]
        untouched = present & (pad("touched") == 0) & (self.value == 0)
        self.weight = (present & ~untouched).astype(float)
        self.features = {name: pad(name) for name in ("quality", "improvement", "reward")}
        n_untouched, n = untouched.sum(axis=1), present.sum(axis=1)
        pi = np.divide(n_untouched, n, out=np.zeros(len(people)), where=n > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            self.untouched_loglik = np.nan_to_num(n_untouched * np.log(pi)) + np.nan_to_num((n - n_untouched) * np.log1p(-pi))
        self.untouched_share = pi
        self.bins = {snaps: bins(self.value, snaps) for snaps in (False, True)}
        lo, hi, _ = self.bins[True]
        self.can_snap = ~np.any((self.weight > 0) & (lo > hi), axis=1)

    def design(self, model: str) -> np.ndarray:
        columns = [np.ones_like(self.value)] + [self.features[f] for f in FEATURES[model]]
        return np.stack(columns, axis=-1)


def _intervals(crowd: AnswerStack, snaps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each answer's latent interval and lapse probability, for the people who snap or not."""
    pick = snaps[:, None]
    return tuple(np.where(pick, s, n) for s, n in zip(crowd.bins[True], crowd.bins[False]))


def _start(x: np.ndarray, weight: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least squares per person (a small ridge keeps it defined) and the residual sd."""
    w = weight[..., None]
    xtx = np.einsum("ntk,ntj->nkj", x * w, x) + 1e-3 * np.eye(x.shape[-1])
    beta = np.linalg.solve(xtx, np.einsum("ntk,nt->nk", x * w, target)[..., None])[..., 0]
    resid = (target - np.einsum("ntk,nk->nt", x, beta)) * weight
    n = np.maximum(weight.sum(axis=1), 1.0)
    sd = np.sqrt(np.sum(resid**2, axis=1) / n)
    return np.clip(beta, -WEIGHT_BOUND / 2, WEIGHT_BOUND / 2), np.log(np.clip(sd + 1.0, *SIGMA_BOUNDS))


Start = tuple[np.ndarray, np.ndarray]
"""Starting points of a fit: beta (N, k) and log sigma (N,)."""


def _screened(objective, x: np.ndarray, tries: int, keep: int = 2) -> list[Start]:
    """The `keep` best of `tries` random parameter sets per person (a fixed generator, so
    fits are reproducible): bias on [-50, 50], each weight up to 100 slider units per
    standard deviation of its feature, sigma log-uniform on [3, 60]."""
    if tries <= 0:
        return []
    rng = np.random.default_rng(SCREEN_SEED)
    n, _, k = x.shape
    spread = np.maximum(np.std(x, axis=1), 1e-9)
    spread[:, 0] = 1.0
    scale = np.where(np.arange(k) == 0, 50.0, 100.0) / spread
    everyone = np.arange(n)
    thetas = np.stack([np.concatenate([rng.uniform(-1, 1, (n, k)) * scale,
                                       rng.uniform(np.log(3), np.log(60), (n, 1))], axis=1) for _ in range(tries)])
    nll = np.stack([objective(theta, everyone, derivatives=False) for theta in thetas])
    order = np.argsort(nll, axis=0)[:keep]
    return [(thetas[rank, everyone, :k], thetas[rank, everyone, k]) for rank in order]


def fit_linear(crowd: AnswerStack, x: np.ndarray, snaps: np.ndarray, starts: Sequence[Start] = (),
               least_squares: bool = True, screen: int = SCREEN, offset: np.ndarray | float = 0.0,
               who: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The MLE of mu = x @ beta + offset for every person (or the people `who` picks), all
    at once: beta (N, k), log sigma (N,) and the log-likelihood of the touched answers (N,).
    The likelihood can have several peaks (a steep weight against a flat one, clipped
    answers against snapped ones), so the fit starts from least squares, from the best of
    `screen` random points and from each of `starts`, and keeps each person's best."""
    who = np.arange(len(x)) if who is None else np.flatnonzero(who)  # `who`: a mask of people
    k = x.shape[-1]
    intervals = tuple(a[who] for a in _intervals(crowd, snaps))
    x = x[who]
    weight = crowd.weight[who]
    offset = np.broadcast_to(offset, crowd.value.shape)[who]
    starts = [(b[who], ls[who]) for b, ls in starts]

    def objective(theta, rows, derivatives=True):
        xr = x[rows]
        mu = np.einsum("ntk,nk->nt", xr, theta[:, :k]) + offset[rows]
        out = answer_loglik(mu, theta[:, k], weight[rows], tuple(a[rows] for a in intervals), derivatives)
        if not derivatives:
            return -out
        loglik, g_mu, h_mumu, h_mus, g_s, h_ss = out
        grad = np.concatenate([np.einsum("nt,ntk->nk", g_mu, xr), g_s[:, None]], axis=1)
        hess = np.empty((len(rows), k + 1, k + 1))
        hess[:, :k, :k] = np.einsum("nt,ntk,ntj->nkj", h_mumu, xr, xr)
        hess[:, :k, k] = hess[:, k, :k] = np.einsum("nt,ntk->nk", h_mus, xr)
        hess[:, k, k] = h_ss
        return -loglik, -grad, -hess

    lower = np.array([-WEIGHT_BOUND] * k + [np.log(SIGMA_BOUNDS[0])])
    upper = np.array([WEIGHT_BOUND] * k + [np.log(SIGMA_BOUNDS[1])])
    ls_start = _start(x, weight, crowd.value[who] - offset)
    tries = [np.concatenate([beta0, ls0[:, None]], axis=1)
             for beta0, ls0 in [*([ls_start] if least_squares else []), *_screened(objective, x, screen), *starts]]
    best, best_nll = newton_best(objective, tries, lower, upper)
    return best[:, :k], best[:, k], -best_nll


def _embed(fits: Sequence[ModelFit], model: str) -> Start:
    """A simpler model's fits as a start for `model` (weights it lacks at 0)."""
    names = ["bias"] + [WEIGHT_NAMES[f] for f in FEATURES[model]]
    return (np.array([[f.params.get(name, 0.0) for name in names] for f in fits]),
            np.log([f.params["sigma"] for f in fits]))


def fit_model(crowd: AnswerStack, model: str, nested: Sequence[Sequence[ModelFit]] = ()) -> list[ModelFit]:
    """One model for every person, snapping or not, whichever is likelier for that person.
    Starting also from the fits of `nested` models (special cases of this one) makes the
    larger model fit at least as well as each of them, as it must."""
    x = crowd.design(model)
    starts = [_embed(fits, model) for fits in nested]
    n = len(crowd.value)
    beta, ls, loglik = fit_linear(crowd, x, np.zeros(n, bool), starts)
    flags = np.zeros(n, bool)
    if crowd.can_snap.any():
        who = crowd.can_snap
        s_beta, s_ls, s_loglik = fit_linear(crowd, x, who, starts, who=who)
        better = s_loglik > loglik[who]
        flags[np.flatnonzero(who)[better]] = True
        beta[flags], ls[flags], loglik[flags] = s_beta[better], s_ls[better], s_loglik[better]
    names = ["bias"] + [WEIGHT_NAMES[f] for f in FEATURES[model]]
    return [ModelFit(model, {**dict(zip(names, map(float, beta[i]))), "sigma": float(np.exp(ls[i])),
                             "snaps": float(flags[i]), "untouched": float(crowd.untouched_share[i])},
                     float(loglik[i] + crowd.untouched_loglik[i]), len(names) + 3)
            for i in range(n)]


def fit_all(crowd: AnswerStack) -> dict[str, list[ModelFit]]:
    """The four models, each larger one started from the smaller ones it contains."""
    constant = fit_model(crowd, "constant")
    reward = fit_model(crowd, "reward", [constant])
    task = fit_model(crowd, "task", [constant])
    return {"task": task, "policy-dependent": fit_model(crowd, "policy-dependent", [task, constant]),
            "reward": reward, "constant": constant}


@dataclass(frozen=True)
class PooledLRT:
    """Policy dependence over the pooled data: mu = b_i + w_i (q + rho d) with one rho for
    everyone (per-person b_i, w_i, sigma_i, snap choice) against rho = 0, df = 1, over the
    people with at least MIN_ANSWERS touched answers (the arrays are theirs)."""

    statistic: float
    df: int
    pvalue: float
    rho: float
    """The shared weight of improvement relative to task quality."""
    included: np.ndarray
    """Mask of the people in the test."""
    bias: np.ndarray
    weight: np.ndarray
    sigma: np.ndarray
    snaps: np.ndarray


def pooled_lrt(crowd: AnswerStack, task: Sequence[ModelFit]) -> PooledLRT:
    """Profile the shared rho (each person's b, w, sigma refitted at every rho from the task
    fit and from the previous rho's fit, the snap choice kept from the task fit) and test
    rho = 0 against its maximum. The null is refitted from the alternative's optimum too,
    so a better peak found on the way counts for both sides, not as evidence. A person
    with a handful of answers can be fitted almost exactly whatever rho is, and would
    add noise to the statistic rather than evidence: such people are left out."""
    who = crowd.weight.sum(axis=1) >= MIN_ANSWERS
    snaps = np.array([f.params["snaps"] > 0 for f in task])
    q, d = crowd.features["quality"], crowd.features["improvement"]
    from_task = (np.array([[f.params["bias"], f.params["w_quality"]] for f in task]),
                 np.log([f.params["sigma"] for f in task]))
    last = [from_task]

    def fit(rho: float, starts: Sequence[Start], thorough: bool = False):
        x = np.stack([np.ones_like(q), q + rho * d], axis=-1)
        beta, ls, loglik = fit_linear(crowd, x, snaps, starts, least_squares=thorough,
                                      screen=SCREEN if thorough else 0, who=who)
        last[0] = (np.zeros_like(from_task[0]), np.zeros_like(from_task[1]))
        last[0][0][who], last[0][1][who] = beta, ls
        return beta, ls, loglik

    if not who.any():
        nan = np.full(0, np.nan)
        return PooledLRT(np.nan, 1, np.nan, np.nan, who, nan, nan, nan, nan)
    found = minimize_scalar(lambda rho: -fit(rho, [from_task, last[0]])[2].sum(), bounds=RHO_BOUNDS,
                            method="bounded", options={"xatol": 1e-2})
    rho = float(found.x)
    beta, ls, loglik = fit(rho, [from_task, last[0]], thorough=True)
    null = np.maximum((np.array([f.loglik for f in task]) - crowd.untouched_loglik)[who],
                      fit(0.0, [last[0]])[2])
    statistic = max(0.0, 2.0 * float(loglik.sum() - null.sum()))
    return PooledLRT(statistic, 1, float(chi2.sf(statistic, 1)), rho, who, beta[:, 0], beta[:, 1], np.exp(ls),
                     snaps[who])


@dataclass(frozen=True)
class NullCalibration:
    """The pooled test's null distribution by parametric bootstrap.

    With a few dozen answers per person, the per-person b_i, w_i and sigma_i are fitted
    with error that the shared rho soaks up (incidental parameters), so the statistic's
    null mean is well above chi2(1)'s 1 and the asymptotic p rejects too often
    (docs/models-and-power.md measures it). Crowds drawn from the fitted null (each
    person's task fit, through the slider's noise model) and refitted exactly as the data
    were give that mean; the statistic scaled by df / mean is referred to chi2(df) (a
    bootstrap Bartlett correction, stable with a few dozen replicates), and the Monte
    Carlo p (the share of replicates at least as large) is kept beside it."""

    reps: int
    null_mean: float
    statistic: float
    """The observed statistic, Bartlett-corrected."""
    pvalue: float
    monte_carlo_pvalue: float


def calibrate_lrt(people: Sequence[Answers], task: Sequence[ModelFit], observed: PooledLRT, reps: int,
                  seed: int = BOOTSTRAP_SEED) -> NullCalibration:
    """Refit the pooled test on `reps` crowds drawn from the task fits (rho = 0)."""
    rng = np.random.default_rng(seed)
    p = [f.params for f in task]
    sigma, snaps, untouched = (np.array([q[k] for q in p]) for k in ("sigma", "snaps", "untouched"))
    statistics = []
    for _ in range(reps):
        drawn = []
        for i, a in enumerate(people):
            mu = (p[i]["bias"] + p[i]["w_quality"] * a.quality)[None, :]
            value, touched = sample_answers(mu, sigma[i:i + 1], snaps[i:i + 1] > 0, untouched[i:i + 1], rng)
            keep = np.isfinite(a.value)  # an answer missing from the data stays missing
            drawn.append(replace(a, value=np.where(keep, value[0], a.value), touched=np.where(keep, touched[0], a.touched)))
        crowd = AnswerStack(drawn)
        statistics.append(pooled_lrt(crowd, fit_model(crowd, "task")).statistic)
    statistics = np.array(statistics)
    null_mean = float(np.mean(statistics))
    corrected = observed.statistic * observed.df / null_mean if null_mean > 0 else observed.statistic
    return NullCalibration(reps, null_mean, float(corrected), float(chi2.sf(corrected, observed.df)),
                           float((1 + np.sum(statistics >= observed.statistic)) / (reps + 1)))
