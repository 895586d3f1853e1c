"""study.dog.trainers: simulated participants reproduce (or, policy-independent, do not) the paper's pattern."""

import numpy as np
import pytest

from analysis.stats import kruskal_wallis, wilcoxon_signed_rank
from study.dog.protocol import Protocol
from study.dog.trainers import (
    Belief,
    Move,
    Person,
    draw_person,
    intended_feedback,
    model_for,
    moves_along,
    prior_belief,
    quality,
    respond,
    simulate_participant,
)

PROTOCOL = Protocol()
LAYOUT = PROTOCOL.layout.grid


def _final_first_step(condition: str, kind: str) -> float:
    """Noise-free feedback on the first move of the final episode, as the model means it."""
    model = model_for(kind)
    belief = prior_belief(PROTOCOL.path(PROTOCOL.conditions[condition].prior_label), LAYOUT, model)
    for trial in PROTOCOL.trials(condition):
        move = Move.from_trial(trial.model_dump())
        if (trial.phase, trial.episode, trial.step) == ("training", PROTOCOL.final_episode, 0):
            return intended_feedback(move, belief, LAYOUT, model)
        if trial.phase == "training":
            belief = belief.remember(move, LAYOUT, model)
    raise AssertionError("no final episode")


def test_task_quality_ranks_the_moves_like_a_trainer():
    model = model_for("policy-independent")
    bad, good, alright = (moves_along(PROTOCOL.path(b), LAYOUT) for b in ("bad", "good", "alright"))
    assert quality(bad[0], LAYOUT, model) < quality(alright[0], LAYOUT, model) < 0 < quality(good[0], LAYOUT, model)
    assert all(quality(m, LAYOUT, model) > 0 for m in good)  # every move of the shortest safe path
    assert quality(good[-1], LAYOUT, model) > quality(good[0], LAYOUT, model)  # reaching the goal


def test_policy_dependent_feedback_follows_improvement():
    imp, ste, deg = (_final_first_step(c, "policy-dependent") for c in ("improving", "steady", "degrading"))
    assert imp > 0 > ste > deg


def test_policy_independent_feedback_ignores_the_past():
    values = {_final_first_step(c, "policy-independent") for c in ("improving", "steady", "degrading")}
    assert len(values) == 1 and values.pop() < 0


def test_answers_look_like_slider_answers():
    model = model_for("policy-dependent")
    rng = np.random.default_rng(0)
    snapper = Person(gain=1.0, bias=0.0, zero_rate=0.0, snaps=True)
    answers = [respond(rng, 23.0, snapper, model) for _ in range(300)]
    values = [a.value for a in answers]
    assert all(-50 <= v <= 50 and v == int(v) for v in values)
    assert values.count(25.0) > 30  # snapped to "praise"
    shy = Person(gain=1.0, bias=0.0, zero_rate=1.0, snaps=False)
    untouched = respond(rng, -40.0, shy, model)
    assert (untouched.value, untouched.touched) == (0.0, False)
    loud = [respond(rng, -200.0, Person(1.0, 0.0, 0.0, False), model).value for _ in range(50)]
    assert loud.count(-50.0) > 40  # clipped at the shock end
    assert all(a.client_ms > 0 for a in answers)


def test_same_generator_same_participant():
    trials = [t.model_dump() for t in PROTOCOL.trials("improving")]
    prior = PROTOCOL.path("bad")
    model = model_for("policy-dependent")
    first = simulate_participant(np.random.default_rng(42), trials, prior, LAYOUT, model)
    again = simulate_participant(np.random.default_rng(42), trials, prior, LAYOUT, model)
    assert first == again and len(first) == len(trials)
    assert draw_person(np.random.default_rng(1), model) == draw_person(np.random.default_rng(1), model)


def test_unknown_trainer_and_cells_outside_the_grid():
    with pytest.raises(ValueError, match="trainer must be one of"):
        model_for("random")
    outside = Move((9, 9), (9, 10), False, False)
    assert quality(outside, LAYOUT, model_for("policy-dependent")) == 0.0
    assert Belief().expect((1, 0)) == 0.0


def _crowd(kind: str, seed: int, per_condition: int = 30) -> dict[str, list[float]]:
    model = model_for(kind)
    rngs = iter(np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3 * per_condition))
    values = {}
    for condition, spec in PROTOCOL.conditions.items():
        trials = [t.model_dump() for t in PROTOCOL.trials(condition)]
        at = next(i for i, t in enumerate(trials) if (t["phase"], t["episode"], t["step"]) == ("training", 3, 0))
        prior = PROTOCOL.path(spec.prior_label)
        values[condition] = [simulate_participant(next(rngs), trials, prior, LAYOUT, model)[at].value
                             for _ in range(per_condition)]
    return values


@pytest.mark.slow
def test_policy_dependent_crowd_of_90_shows_the_seed_pattern():
    for seed in range(8):
        v = _crowd("policy-dependent", seed)
        assert np.mean(v["improving"]) > 0 and np.median(v["improving"]) > 0
        assert np.mean(v["steady"]) < 0 and np.mean(v["degrading"]) < 0
        assert wilcoxon_signed_rank(v["steady"], "two-sided").pvalue < 0.05
        assert wilcoxon_signed_rank(v["degrading"], "less").pvalue < 0.05
        assert kruskal_wallis(list(v.values())).pvalue < 0.01


@pytest.mark.slow
def test_policy_independent_crowd_of_90_shows_no_condition_effect():
    significant = [kruskal_wallis(list(_crowd("policy-independent", seed).values())).pvalue < 0.05
                   for seed in range(8)]
    assert sum(significant) <= 1  # about 5% false positives expected
