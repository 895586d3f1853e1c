"""Exact V^pi by banded elimination (the compiled loop's arithmetic) against dense numpy solves."""

import numpy as np
import pytest

from study.cliff.policy_values import evaluate_into, numbering
from study.cliff.trainers import PolicyEvaluator, evaluate_policy
from study.envs.grid import LAYOUTS


@pytest.mark.parametrize("name, band", [("cliff", 5), ("dog", 3)])
def test_banded_evaluation_matches_a_dense_solve(name, band):
    layout = LAYOUTS[name]
    rank, found = numbering(layout)
    assert found == band and sorted(rank) == list(range(layout.n_states))
    pi = np.random.default_rng(2).dirichlet(np.ones(4), size=(1, layout.n_states))
    n = layout.n_states
    v, inverse = np.zeros((1, n)), np.zeros((1, n, n))
    scratch = np.empty((n, n)), np.empty((n, n)), np.empty((n, 1))
    args = (layout.next_state.astype(np.int64), (~layout.terminal).astype(float),
            layout.state_reward[layout.next_state], 0.99, rank, band)
    evaluate_into(pi, v, inverse, 0, *args, True, *scratch)
    q_ref, v_ref = evaluate_policy(pi, layout, 0.99)
    np.testing.assert_allclose(v, v_ref, atol=1e-12)
    matrix, _ = PolicyEvaluator(layout, 0.99).system(pi)
    np.testing.assert_allclose(inverse, np.linalg.inv(matrix), atol=1e-12)
    v2 = np.zeros((1, n))
    evaluate_into(pi, v2, inverse, 0, *args, False, *scratch)
    np.testing.assert_allclose(v2, v_ref, atol=1e-12)
