"""The compiled cliff loop against the numpy loop it replaces, and its exact policy values."""

import numpy as np
import pytest

from study.cliff import compiled
from study.cliff.run import train
from study.cliff.settings import CliffSettings, make_agent
from study.cliff.trainers import evaluate_policy, make_strategy
from study.envs.grid import LAYOUTS

L = LAYOUTS["cliff"]
AGENTS = ("q", "tamer", "tamer-text", "coach", "coach-0.9")


def play(loop, strategy_name, agent_name, *, runs=3, episodes=6, cap=300, seed=3, **options):
    settings = CliffSettings(runs=runs, episodes=episodes, cap=cap, **options)
    agent = make_agent(agent_name, settings, L.n_states)
    plus = settings.plus_reward and not agent_name.startswith("tamer")
    strategy = make_strategy(strategy_name, L, agent, runs, action_reading=settings.action_reading,
                             plus_reward=plus)
    steps = loop(L, agent, strategy, runs=runs, episodes=episodes, cap=cap, rng=np.random.default_rng(seed))
    return steps, agent, strategy


def table(agent):
    return agent.theta if hasattr(agent, "theta") else agent.table


@pytest.mark.parametrize("agent_name", AGENTS)
@pytest.mark.parametrize("strategy_name, options", [
    ("task", {}), ("action", {}), ("action", {"action_reading": "code"}), ("action", {"plus_reward": True}),
    ("task", {"q_epsilon": 0.1}),
])
def test_same_steps_and_tables_as_the_numpy_loop(strategy_name, options, agent_name):
    """Policy-independent trainers: the very same actions, so the same steps and learnt tables, bit for bit."""
    ref_steps, ref_agent, _ = play(train, strategy_name, agent_name, **options)
    steps, agent, _ = play(compiled.train, strategy_name, agent_name, **options)
    np.testing.assert_array_equal(steps, ref_steps)
    np.testing.assert_array_equal(table(agent), table(ref_agent))


@pytest.mark.parametrize("agent_name, plus", [("coach", False), ("coach-0.9", False), ("coach", True)])
def test_improvement_feedback_for_coach_plays_the_numpy_loops_steps(agent_name, plus):
    """V^pi differs from numpy's LAPACK solve only by rounding, far too little to move a softmax draw."""
    ref_steps, ref_agent, ref = play(train, "improvement", agent_name, plus_reward=plus)
    steps, agent, strategy = play(compiled.train, "improvement", agent_name, plus_reward=plus)
    np.testing.assert_array_equal(steps, ref_steps)
    np.testing.assert_allclose(agent.theta, ref_agent.theta, atol=1e-12)
    inner, ref_inner = getattr(strategy, "inner", strategy), getattr(ref, "inner", ref)
    np.testing.assert_allclose(inner.v, ref_inner.v, atol=1e-12)
    assert strategy.solves == ref.solves


@pytest.mark.parametrize("refresh", [64, 10**6])
@pytest.mark.parametrize("agent_name", AGENTS)
def test_improvement_feedback_keeps_the_exact_values_of_the_policy_learnt(agent_name, refresh):
    """After a few thousand steps (rank-one corrections, fresh inverses or solves) V^pi and M are exact,
    also with no fresh inverse at all (refresh 10**6): rounding does not pile up."""
    settings = CliffSettings(runs=4, episodes=8, cap=300)
    agent = make_agent(agent_name, settings, L.n_states)
    strategy = make_strategy("improvement", L, agent, 4)
    strategy.refresh = refresh
    steps = compiled.train(L, agent, strategy, runs=4, episodes=8, cap=300, rng=np.random.default_rng(3))
    assert steps.sum() > 1000
    runs = np.arange(4)
    pi = agent.policy(runs)
    np.testing.assert_array_equal(strategy.pi, pi)
    q, v = evaluate_policy(pi, L, 0.99)
    np.testing.assert_allclose(strategy.v, v, atol=1e-9)
    if agent.local_update:
        matrix, _ = strategy.evaluate.system(pi)
        np.testing.assert_allclose(strategy.inverse, np.linalg.inv(matrix), atol=1e-9)
