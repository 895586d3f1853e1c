"""The cliff-world training loop compiled with numba, so that its cost follows the simulated steps.

`train` plays what `study.cliff.run.train` (the numpy loop) plays, on the
same learner's and trainer's arrays: the runs step in the order of their index, one
uniform each per pass, so they draw the same stream. The numpy loop spends a dozen numpy
calls on every batched step whatever the number of runs in it; here a step is a few
scalar operations on one run's tables, with nothing per pass.

The update rules are not restated here: a step calls, on the run's own table, the compiled
functions of study.agents that the agent classes apply to all runs at once
(softmax_row or epsilon_greedy_row to act, sample_row to draw, q_update, tamer_update or
coach_update to learn). The trainers' side is this loop's own: the feedback as
study.cliff.trainers gives it (a lookup in the task or action table; A^pi(s,a) =
R(s,a) + gamma V^pi(s') - V^pi(s); plus the task reward), and V^pi kept as
ImprovementFeedback keeps it (Sherman-Morrison for local updates, a fresh solve per step
for COACH with a trace) but solved by study.cliff.policy_values instead of LAPACK, one
run at a time. So under task and action feedback the two loops take the same actions and
learn the same tables bit for bit (tests/study/cliff/test_compiled.py); under improvement
feedback V^pi is the same to rounding, which is all a softmax learner sees, but a greedy
learner's exact ties can fall otherwise, so Q-learning's and TAMER's runs under
improvement feedback are not the numpy loop's.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from study.agents.coach import Coach, coach_update
from study.agents.greedy import epsilon_greedy_row
from study.agents.qlearning import QLearning, q_update
from study.agents.softmax import sample_row, softmax_row
from study.agents.tamer import Tamer, tamer_update
from study.cliff.policy_values import evaluate_into, numbering, sherman_morrison
from study.cliff.settings import CliffSettings, play_pair
from study.cliff.trainers import (
    ActionFeedback,
    ImprovementFeedback,
    PlusTaskReward,
    TaskFeedback,
)
from study.envs.grid import GridLayout
from study.jit import jit

Q_LEARNING, TAMER_TEXT, TAMER_REGRESSION, COACH = range(4)



@jit
def _probs(rule, table, r, s, epsilon, beta, out):
    """out = run r's action probabilities in state s: softmax(beta theta) for COACH, else epsilon-greedy."""
    if rule == COACH:
        softmax_row(table[r, s], beta, out)
    else:
        epsilon_greedy_row(table[r, s], epsilon, out)


@jit
def _learn(rule, table, trace, r, s, a, f, s2, done, probs, alpha, gamma, lam, beta):
    """Run r's update from feedback f for taking a in s (reaching s2); probs = pi(s, .) before it."""
    if rule == Q_LEARNING:
        q_update(table[r], s, a, f, s2, done, alpha, gamma)
    elif rule == COACH:
        coach_update(table[r], trace[r], s, a, f, probs, alpha, lam, beta)
    else:
        tamer_update(table[r], s, a, f, alpha, rule == TAMER_REGRESSION)


@jit
def _play(rule, alpha, q_gamma, epsilon, lam, beta, table, trace,
          given, watches, plus, gamma, local, refresh, pi, v, inverse, corrections,
          next_state, terminal, live, reward, state_reward, rank, band, start, cap, episodes,
          rng, active, s, t, episode, steps, budget):
    """Passes over the runs still playing until `budget` episodes have ended or none plays.

    active, s and t list the runs still playing (index, state, steps into the episode);
    returns (how many still play, now the first entries of those lists; episodes ended;
    exact policy evaluations made).
    """
    n_s, n_a = next_state.shape
    probs, delta = np.empty(n_a), np.empty(n_a)
    u, c_m = np.empty(n_s), np.empty(n_s)
    matrix, work, rhs = np.empty((n_s, n_s)), np.empty((n_s, n_s)), np.empty((n_s, 1))
    playing, ended, solves = len(active), 0, 0
    while playing and ended < budget:
        kept = 0
        for i in range(playing):
            r, here = active[i], s[i]
            _probs(rule, table, r, here, epsilon, beta, probs)
            a = sample_row(probs, rng.random())
            s2 = next_state[here, a]
            done = terminal[s2]
            if watches:  # A^pi(s, a) of the policy that chose a
                f = reward[here, a] + gamma * v[r, s2] * live[s2] - v[r, here]
                if plus:
                    f = f + state_reward[s2]
            else:
                f = given[here, a]
            _learn(rule, table, trace, r, here, a, f, s2, done, probs, alpha, q_gamma, lam, beta)
            if watches and local:
                _probs(rule, table, r, here, epsilon, beta, probs)
                moved = False
                for b in range(n_a):
                    if probs[b] != pi[r, here, b]:
                        moved = True
                if moved:
                    sherman_morrison(inverse, v, pi, r, here, probs, next_state, reward, gamma, delta, u, c_m)
                    corrections[r] += 1
                    if corrections[r] >= refresh:
                        evaluate_into(pi, v, inverse, r, next_state, live, reward, gamma, rank, band, local,
                                  matrix, work, rhs)
                        corrections[r] = 0
                        solves += 1
            elif watches:  # a trace moves every row it holds: those rows of pi, then V^pi afresh
                if alpha * f != 0.0:
                    for x in range(n_s):
                        for b in range(n_a):
                            if trace[r, x, b] != 0.0:
                                _probs(rule, table, r, x, epsilon, beta, pi[r, x])
                                break
                evaluate_into(pi, v, inverse, r, next_state, live, reward, gamma, rank, band, local,
                          matrix, work, rhs)
                solves += 1
            t[i] += 1
            s[i] = s2
            if done or t[i] >= cap:
                steps[r, episode[r]] = t[i]
                episode[r] += 1
                ended += 1
                if rule == COACH and lam != 0.0:
                    for x in range(n_s):
                        for b in range(n_a):
                            trace[r, x, b] = 0.0
                s[i], t[i] = start, 0
            if episode[r] < episodes:
                active[kept], s[kept], t[kept] = r, s[i], t[i]
                kept += 1
        playing = kept
    return playing, ended, solves


def _learner(agent) -> tuple:
    """(rule, alpha, gamma, epsilon, lambda, beta, table, trace) of a study.agents learner."""
    if isinstance(agent, QLearning):
        return Q_LEARNING, agent.alpha, agent.gamma, agent.epsilon, 0.0, 0.0, agent.table, None
    if isinstance(agent, Tamer):
        rule = TAMER_REGRESSION if agent.reading == "regression" else TAMER_TEXT
        return rule, agent.alpha, 0.0, agent.epsilon, 0.0, 0.0, agent.table, None
    if isinstance(agent, Coach):
        return COACH, agent.alpha, 0.0, 0.0, agent.lam, agent.beta, agent.theta, agent.trace
    raise TypeError(f"no compiled rule for {type(agent).__name__}")


def train(layout: GridLayout, agent, strategy, *, runs: int, episodes: int, cap: int,
          rng: np.random.Generator, progress: Callable[[int], None] | None = None) -> np.ndarray:
    """Steps of every (run, episode), as run.train plays them; the agent and strategy learn in place."""
    rule, alpha, q_gamma, epsilon, lam, beta, table, trace = _learner(agent)
    n_s, n_a = layout.next_state.shape
    plus = isinstance(strategy, PlusTaskReward)
    inner = strategy.inner if plus else strategy
    entered = layout.state_reward[layout.next_state]
    none3, none2 = np.zeros((runs, 0, 0)), np.zeros((runs, 0))
    watches = isinstance(inner, ImprovementFeedback)
    if isinstance(inner, TaskFeedback):
        given = entered
    elif isinstance(inner, ActionFeedback):
        given = inner.table + entered if plus else inner.table
    elif watches:
        given = np.zeros((n_s, n_a))
    else:
        raise TypeError(f"no compiled trainer for {type(inner).__name__}")
    local = watches and agent.local_update
    ev = inner.evaluate if watches else None
    pi, v = (inner.pi, inner.v) if watches else (none3, none2)
    inverse, corrections = (inner.inverse, inner.corrections) if local else (none3, np.zeros(runs, dtype=np.int64))
    args = (int(rule), float(alpha), float(q_gamma), float(epsilon), float(lam), float(beta), table,
            none3 if trace is None else trace, np.ascontiguousarray(given, dtype=float), watches, plus,
            float(ev.gamma if watches else 0.0), local, int(getattr(inner, "refresh", 1)), pi, v, inverse,
            corrections, np.ascontiguousarray(layout.next_state, dtype=np.int64), layout.terminal.copy(),
            (~layout.terminal).astype(float), np.ascontiguousarray(entered, dtype=float),
            layout.state_reward.copy(), *numbering(layout), layout.index(layout.start), int(cap), int(episodes), rng)
    steps = np.zeros((runs, episodes), dtype=np.int64)
    episode = np.zeros(runs, dtype=np.int64)
    active = np.arange(runs, dtype=np.int64)
    s = np.full(runs, layout.index(layout.start), dtype=np.int64)
    t = np.zeros(runs, dtype=np.int64)
    agent.start_episode(active)
    while len(active):
        playing, ended, solves = _play(*args, active, s, t, episode, steps, runs)
        active, s, t = active[:playing], s[:playing], t[:playing]
        if watches:
            inner.solves += solves
        if progress is not None:
            progress(ended)
    return steps


def warm() -> None:
    """Compile every specialisation `coachlab cliff` runs, or load it from the cache, on a tiny run.

    `make` calls this when it builds the environment, so that the first `coachlab cliff` on a
    fresh clone runs at once instead of first spending seconds in the compiler; the types of
    a tiny run are those of the full one, so nothing is compiled again later."""
    tiny = CliffSettings(runs=2, episodes=2, cap=20)
    for strategy_name in tiny.strategies:
        for agent_name in tiny.agents:
            play_pair(tiny, strategy_name, agent_name, train)


if __name__ == "__main__":
    warm()
