"""analysis.dog.feedback_models: the slider noise model is a distribution, the fits are maxima, the pooled weight is recovered.

The crowds are simulated with study.dog.trainers through study.dog.power
(tests may use both sides; analysis itself never imports study).
"""

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.stats import norm

from analysis.dog.feedback_models import (
    Answers,
    AnswerStack,
    _intervals,
    calibrate_lrt,
    fit_all,
    fit_model,
    pooled_lrt,
)
from analysis.dog.slider import (
    LABELS,
    LAPSE,
    SNAP_WINDOW,
    answer_loglik,
    bins,
    sample_answers,
)
from study.dog.power import simulate_studies
from study.dog.protocol import Protocol
from study.dog.trainers import Move, judged_moves, model_for

PROTOCOL = Protocol()


def _crowd(kind: str, participants: int, seed: int) -> list[Answers]:
    model = model_for(kind)
    studies = simulate_studies(PROTOCOL, model, participants, 1, np.random.default_rng(seed))
    people = []
    for condition, trials in studies.trials.items():
        moves = [Move.from_trial(t.model_dump()) for t in trials]
        q, e, r = judged_moves(moves, [t.phase == "training" for t in trials],
                               PROTOCOL.path(PROTOCOL.conditions[condition].prior_label), PROTOCOL.layout.grid, model)
        for i in range(studies.value[condition].shape[1]):
            people.append(Answers(f"{condition}-{i}", condition, studies.value[condition][0, i],
                                  studies.touched[condition][0, i], q, q - e, r))
    return people


@pytest.mark.parametrize("snaps", [False, True])
@pytest.mark.parametrize("mu, sigma", [(0.0, 15.0), (37.0, 8.0), (-80.0, 20.0), (24.0, 2.0)])
def test_a_touched_answer_has_a_probability_that_sums_to_one(snaps, mu, sigma):
    values = np.arange(-50.0, 51.0)
    lo, hi, uniform = bins(values, snaps)
    possible = lo <= hi
    if snaps:  # a snapper never answers within the window of a label, except on it
        near = [v for v in values if any(0 < abs(v - L) <= SNAP_WINDOW for L in LABELS)]
        assert not possible[np.isin(values, near)].any() and possible[np.isin(values, LABELS)].all()
    p = LAPSE * uniform + (1 - LAPSE) * (norm.cdf((hi - mu) / sigma) - norm.cdf((lo - mu) / sigma))
    assert p[possible].sum() == pytest.approx(1.0, abs=1e-12)
    assert uniform[possible].sum() == pytest.approx(1.0, abs=1e-12)


def test_derivatives_match_finite_differences():
    rng = np.random.default_rng(0)
    values = rng.choice(np.arange(-50.0, 51.0), size=(2, 40))
    values[:, :6] = [-50, 50, 25, -25, 0, 49]
    weight = (rng.random((2, 40)) < 0.9).astype(float)
    intervals = bins(values, False)
    mu, s = rng.normal(0, 30, (2, 40)), np.log([12.0, 30.0])
    _, g_mu, h_mumu, h_mus, g_s, h_ss = answer_loglik(mu, s, weight, intervals)

    def ll(mu, s):
        return answer_loglik(mu, s, weight, intervals, derivatives=False)

    eps = 1e-5
    for t in (0, 1, 5, 17):
        bump = np.zeros_like(mu)
        bump[:, t] = eps
        up, down = answer_loglik(mu + bump, s, weight, intervals), answer_loglik(mu - bump, s, weight, intervals)
        assert g_mu[:, t] == pytest.approx((ll(mu + bump, s) - ll(mu - bump, s)) / (2 * eps), rel=1e-5, abs=1e-8)
        assert h_mumu[:, t] == pytest.approx((up[1][:, t] - down[1][:, t]) / (2 * eps), rel=1e-4, abs=1e-8)
        assert h_mus[:, t] == pytest.approx((up[4] - down[4]) / (2 * eps), rel=1e-4, abs=1e-8)
    assert g_s == pytest.approx((ll(mu, s + eps) - ll(mu, s - eps)) / (2 * eps), rel=1e-5)
    assert h_ss == pytest.approx((answer_loglik(mu, s + eps, weight, intervals)[4]
                                  - answer_loglik(mu, s - eps, weight, intervals)[4]) / (2 * eps), rel=1e-4)


@pytest.fixture(scope="module")
def pd_crowd():
    people = _crowd("policy-dependent", 30, seed=4)
    crowd = AnswerStack(people)
    return people, crowd, fit_all(crowd)


@pytest.mark.slow
def test_fits_are_maxima_that_scipy_cannot_improve(pd_crowd):
    """An independent optimiser (scipy's L-BFGS-B, several starts) started around our optimum
    of each person finds nothing better."""
    people, crowd, fits = pd_crowd
    for model in ("task", "policy-dependent"):
        x = crowd.design(model)
        k = x.shape[-1]
        for i in range(0, len(people), 10):
            fit = fits[model][i]
            snaps = np.array([fit.params["snaps"] > 0])
            rows = np.array([i])
            intervals = tuple(a[rows] for a in _intervals(crowd, np.repeat(snaps, len(people))))

            def nll(theta):
                mu = np.einsum("ntk,k->nt", x[rows], theta[:k])
                return -float(answer_loglik(mu, theta[k:], crowd.weight[rows], intervals, derivatives=False)[0])

            ours = -(fit.loglik - crowd.untouched_loglik[i])
            theta = np.array([v for key, v in fit.params.items() if key in ("bias", "w_quality", "w_improvement")]
                             + [np.log(fit.params["sigma"])])
            rng = np.random.default_rng(i)
            for _ in range(3):
                start = theta + rng.normal(0, [5.0] + [2.0] * (k - 1) + [0.3])
                found = minimize(nll, start, method="L-BFGS-B")
                assert found.fun >= ours - 1e-4, (model, i, found.fun, ours)


def test_larger_models_fit_at_least_as_well_as_those_they_contain(pd_crowd):
    _, _, fits = pd_crowd
    for i in range(len(fits["task"])):
        ll = {m: fits[m][i].loglik for m in fits}
        assert ll["policy-dependent"] >= ll["task"] - 1e-6 >= ll["constant"] - 2e-6
        assert ll["reward"] >= ll["constant"] - 1e-6


@pytest.mark.slow
def test_pooled_fit_recovers_the_simulated_weight_of_policy_dependence(pd_crowd):
    people, crowd, fits = pd_crowd
    pooled = pooled_lrt(crowd, fits["task"])
    default = model_for("policy-dependent")
    assert pooled.rho == pytest.approx(default.improvement_weight / default.task_weight, abs=0.12)
    assert pooled.pvalue < 1e-6 and pooled.df == 1
    assert np.median(pooled.sigma) == pytest.approx(default.noise_sd, rel=0.25)


@pytest.mark.parametrize("snaps", [False, True])
@pytest.mark.parametrize("mu, sigma", [(0.0, 15.0), (37.0, 8.0), (-80.0, 20.0)])
def test_sampled_answers_follow_the_likelihood_they_are_fitted_with(snaps, mu, sigma):
    n = 200_000
    value, touched = sample_answers(np.full((1, n), mu), np.array([sigma]), np.array([snaps]), np.array([0.1]),
                                    np.random.default_rng(1))
    assert abs(1 - touched.mean() - 0.1) < 0.005 and np.all(value[touched == 0] == 0)
    values = np.arange(-50.0, 51.0)
    lo, hi, uniform = bins(values, snaps)
    p = np.where(lo <= hi, LAPSE * uniform + (1 - LAPSE) * (norm.cdf((hi - mu) / sigma) - norm.cdf((lo - mu) / sigma)), 0)
    seen = np.array([(value[touched == 1] == v).sum() for v in values]) / touched.sum()
    assert np.max(np.abs(seen - p)) < 0.005  # each value's share within sampling error of its probability
    assert seen[p == 0].sum() == 0  # a snapper never gives an answer the model says it cannot


@pytest.mark.slow
def test_the_bootstrap_calibrates_the_pooled_test():
    """The asymptotic chi2 rejects this crowd without policy dependence (seed 101 of the
    experiment in docs/models-and-power.md); against its bootstrap null it does not, and a
    policy-dependent crowd is still found so."""
    for kind, seed, rejects in [("policy-independent", 101, False), ("policy-dependent", 10, True)]:
        people = _crowd(kind, 90, seed)
        crowd = AnswerStack(people)
        task = fit_model(crowd, "task")
        observed = pooled_lrt(crowd, task)
        calibration = calibrate_lrt(people, task, observed, reps=5)
        assert observed.pvalue < 0.05  # the asymptotic p rejects both
        assert calibration.null_mean > 1.0  # the statistic's null mean is above chi2(1)'s
        assert calibration.statistic == pytest.approx(observed.statistic / calibration.null_mean)
        assert (calibration.pvalue < 0.05) is rejects, (kind, calibration)
