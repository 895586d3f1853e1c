"""The simulated trainers: task, action (both readings) and improvement feedback."""

import numpy as np
import pytest

from study.agents.coach import Coach
from study.agents.qlearning import QLearning
from study.agents.tamer import Tamer
from study.cliff.trainers import (
    ActionFeedback,
    ImprovementFeedback,
    PlusTaskReward,
    TaskFeedback,
    evaluate_policy,
    make_strategy,
    optimal_moves,
)
from study.envs.grid import ACTIONS, LAYOUTS

L = LAYOUTS["cliff"]
UP, DOWN, LEFT, RIGHT = range(4)


def feedback(strategy, cell, action):
    s = np.array([L.index(cell)])
    a = np.array([action])
    return float(strategy.feedback(np.array([0]), s, a, L.next_state[s, a])[0])


def test_task_feedback_is_the_task_reward():
    task = TaskFeedback(L)
    assert feedback(task, (6, 0), RIGHT) == 5.0
    assert feedback(task, (0, 0), RIGHT) == -1.0
    assert feedback(task, (0, 0), UP) == 0.0
    assert feedback(task, (2, 1), DOWN) == -1.0


def test_action_feedback_text_reading():
    act = ActionFeedback(L, "text")
    assert feedback(act, (0, 0), UP) == 1.0  # the only safe shortest move from the start
    assert feedback(act, (0, 0), RIGHT) == -1.0  # into the cliff
    assert feedback(act, (0, 0), LEFT) == 0.0  # a wall bump
    assert feedback(act, (0, 1), RIGHT) == 1.0
    assert feedback(act, (0, 1), DOWN) == 0.0  # back to the start is not on a shortest path
    assert feedback(act, (3, 2), DOWN) == 1.0 and feedback(act, (3, 2), RIGHT) == 1.0
    assert feedback(act, (7, 1), DOWN) == 5.0  # the goal
    assert feedback(act, (3, 0), UP) == 1.0  # leaving the cliff the short way


def test_action_feedback_code_reading_rewards_manhattan_progress():
    act = ActionFeedback(L, "code")
    assert feedback(act, (0, 0), UP) == 1.0  # the special case: "up" from the start
    assert feedback(act, (0, 1), DOWN) == 1.0  # nearer by Manhattan distance: the positive cycle
    assert feedback(act, (0, 1), RIGHT) == 1.0
    assert feedback(act, (3, 2), LEFT) == 0.0
    assert feedback(act, (0, 0), RIGHT) == -1.0


def test_every_cell_has_an_optimal_move_in_the_text_reading():
    best = optimal_moves(L, "text")
    live = [i for i in range(L.n_states) if not L.terminal[i]]
    assert best[live].any(axis=1).all()
    # following any optimal move from the start reaches the goal in the BFS distance, 9
    cell, path = L.start, [L.start]
    while cell != L.goal:
        cell = L.step(cell, int(np.flatnonzero(best[L.index(cell)])[0]))
        path.append(cell)
    assert L.is_shortest_safe_path(path) and len(path) - 1 == 9
    with pytest.raises(ValueError):
        optimal_moves(L, "vibes")


def independent_evaluation(pi, gamma=0.99, sweeps=4000):
    """Bellman expectation backups in plain Python over the layout's cells (no matrices)."""
    reward = {c: (5.0 if c == L.goal else -1.0 if c in L.avoid else 0.0) for c in L.cells()}
    v = {c: 0.0 for c in L.cells()}
    for _ in range(sweeps):
        new = {}
        for c in L.cells():
            if c == L.goal:
                new[c] = 0.0
                continue
            total = 0.0
            for a, name in enumerate(ACTIONS):
                n = L.step(c, name)
                total += pi[L.index(c), a] * (reward[n] + gamma * v[n])
            new[c] = total
        v = new
    q = {(c, a): reward[L.step(c, name)] + gamma * v[L.step(c, name)] for c in L.cells()
         for a, name in enumerate(ACTIONS) if c != L.goal}
    return v, q


@pytest.mark.slow
def test_policy_evaluation_matches_independent_iteration():
    rng = np.random.default_rng(4)
    pis = rng.dirichlet(np.ones(4), size=(2, L.n_states))
    q, v = evaluate_policy(pis, L, 0.99)
    for i in range(2):
        v_ref, q_ref = independent_evaluation(pis[i])
        for c in L.cells():
            assert v[i, L.index(c)] == pytest.approx(v_ref[c], abs=1e-9)
            if c != L.goal:
                for a in range(4):
                    assert q[i, L.index(c), a] == pytest.approx(q_ref[(c, a)], abs=1e-9)


def test_advantage_of_the_optimal_policy_is_never_positive():
    pi = np.zeros((1, L.n_states, 4))
    best = optimal_moves(L, "text")
    pi[0] = best / best.sum(axis=1, keepdims=True).clip(min=1)
    pi[0, L.index(L.goal)] = 0.25
    q, v = evaluate_policy(pi, L, 0.99)
    adv = q - v[..., None]
    live = ~L.terminal
    assert (adv[0, live] <= 1e-12).all()
    assert v[0, L.index(L.start)] == pytest.approx(5 * 0.99 ** 8)


@pytest.mark.parametrize("make", [
    lambda: QLearning(5, 40, 4), lambda: Tamer(5, 40, 4), lambda: Coach(5, 40, 4), lambda: Coach(5, 40, 4, lam=0.9),
])
@pytest.mark.slow
def test_improvement_feedback_follows_the_changing_policy_exactly(make):
    """After hundreds of updates (Sherman-Morrison or fresh solves) A equals a fresh evaluation."""
    rng = np.random.default_rng(7)
    agent = make()
    imp = ImprovementFeedback(L, agent, 5, refresh=1000)  # no refresh: rounding must stay small anyway
    runs, s = np.arange(5), np.full(5, L.index(L.start))
    agent.start_episode(runs)
    for _ in range(400):
        a = rng.integers(0, 4, size=5)
        s2 = L.next_state[s, a]
        f = imp.feedback(runs, s, a, s2)
        q, v = evaluate_policy(agent.policy(runs), L, 0.99)
        np.testing.assert_allclose(f, q[runs, s, a] - v[runs, s], atol=1e-9)
        agent.update(runs, s, a, f, s2, L.terminal[s2])
        imp.after_update(runs, s)
        s = np.where(L.terminal[s2], L.index(L.start), s2)


def test_improvement_feedback_for_a_uniform_policy_by_hand():
    """From the start, a wall bump keeps the agent put: A = (gamma - 1) V(start)."""
    coach = Coach(1, 40, 4)
    imp = ImprovementFeedback(L, coach, 1)
    q, v = evaluate_policy(np.full((1, 40, 4), 0.25), L, 0.99)
    assert feedback(imp, (0, 0), LEFT) == pytest.approx(-0.01 * v[0, L.index((0, 0))])
    assert feedback(imp, (0, 0), RIGHT) == pytest.approx(-1 + 0.99 * v[0, L.index((1, 0))] - v[0, 0])


def test_plus_reward_adds_the_task_reward():
    plus = make_strategy("action", L, None, 1, plus_reward=True)
    assert isinstance(plus, PlusTaskReward)
    assert feedback(plus, (7, 1), DOWN) == 10.0 and feedback(plus, (0, 0), RIGHT) == -2.0
    assert feedback(plus, (0, 0), UP) == 1.0
    with pytest.raises(ValueError):
        make_strategy("demonstration", L, None, 1)


def test_improvement_feedback_in_a_two_cell_world_by_hand():
    """Start (0,0), goal (1,0): only "right" leaves, the other three moves bump a wall.

    Uniform policy: V = 1/4 * 5 + 3/4 * 0.99 V, so V = 1.25 / (1 - 0.7425);
    A(right) = 5 - V, A(bump) = 0.99 V - V. After COACH (lambda 0) learns from
    f = A(right), pi(right) = e^{0.75 x} / (e^{0.75 x} + 3 e^{-0.25 x}) with
    x = 0.05 A(right), and V = 5 pi(right) / (1 - 0.99 (1 - pi(right))).
    """
    from study.envs.grid import GridLayout

    tiny = GridLayout("tiny", 2, 1, start=(0, 0), goal=(1, 0), avoid=())
    coach = Coach(1, 2, 4)
    imp = ImprovementFeedback(tiny, coach, 1)
    runs, s = np.array([0]), np.array([0])
    v = 1.25 / (1 - 0.7425)

    def advantage(action):
        a = np.array([action])
        return float(imp.feedback(runs, s, a, tiny.next_state[s, a])[0])

    assert advantage(RIGHT) == pytest.approx(5 - v, rel=1e-12)
    assert advantage(LEFT) == pytest.approx(-0.01 * v, rel=1e-12)
    f = advantage(RIGHT)
    coach.update(runs, s, np.array([RIGHT]), np.array([f]))
    imp.after_update(runs, s)
    x = 0.05 * f
    p = np.exp(0.75 * x) / (np.exp(0.75 * x) + 3 * np.exp(-0.25 * x))
    v2 = 5 * p / (1 - 0.99 * (1 - p))
    assert advantage(RIGHT) == pytest.approx(5 - v2, rel=1e-12)
    assert advantage(UP) == pytest.approx(-0.01 * v2, rel=1e-12)


def test_plus_reward_keeps_the_count_of_policy_evaluations():
    coach = Coach(2, 40, 4)
    plus = make_strategy("improvement", L, coach, 2, plus_reward=True)
    assert plus.solves == 2  # one exact evaluation per run to start
    assert make_strategy("action", L, None, 1, plus_reward=True).solves == 0
