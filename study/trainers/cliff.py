"""Simulated trainers of the seed's cliff-world comparison: task, action and improvement feedback.

A trainer is a `Trainer` record, read by the compiled training loop one run at a time:
`feedback` is a run's feedback for the move it just made; a trainer that watches the
learner (improvement) then catches up with the policy the learner's update produced
(`policy_moved` says whether it must, `catch_up` does it). `Trainer.feedback` and
`Trainer.after_update` make the same calls from Python.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from study.agents.tabular import Learner, policy_into
from study.envs.grid import ACTIONS, AVOID_REWARD, GOAL_REWARD, GridLayout
from study.jit import jit
from study.trainers.policy_values import bandwidth, gauss_solve, policy_system

STRATEGIES = ("task", "action", "improvement")
ACTION_READINGS = ("text", "code")


class Trainer(NamedTuple):
    """Feedback = table[s, a], plus A^pi(s,a) of the learner's current policy if `watches`.

    The per-run arrays are what improvement feedback keeps to know V^pi exactly (they have
    no runs for the trainers that do not watch the policy).
    """

    table: np.ndarray
    """(states, actions): the feedback that does not depend on the learner (task reward, action
    feedback, the task reward added under plus_reward; 0 for improvement alone)."""
    watches: bool
    """Improvement feedback: add A^pi(s,a) = Q^pi(s,a) - V^pi(s)."""
    pi: np.ndarray
    """(runs, states, actions): the policy V^pi belongs to."""
    v: np.ndarray
    """(runs, states): V^pi."""
    inverse: np.ndarray
    """(runs, states, states): M = (I - gamma P_pi)^-1, kept when updates are local."""
    counts: np.ndarray
    """(runs, 2): rank-one corrections to M since it was last inverted afresh; exact evaluations
    (fresh inverses or solves) so far."""
    next_state: np.ndarray
    """(states, actions): the layout's moves."""
    reward: np.ndarray
    """(states, actions): task reward R(s,a) for entering s'(s,a)."""
    goal: int
    """The goal's state: absorbing, with value 0."""
    band: int
    """Bandwidth of I - gamma P_pi (see policy_values.bandwidth)."""
    gamma: float
    refresh: int
    """Rank-one corrections after which M is inverted afresh, so rounding cannot pile up."""
    local: bool
    """True: the learner's updates move one row of pi, so M follows by Sherman-Morrison."""

    @property
    def solves(self) -> int:
        """Exact policy evaluations so far (0 for the trainers that do not watch the policy)."""
        return int(self.counts[:, 1].sum())

    def feedback(self, r: int, s: int, a: int, s2: int) -> float:
        """Run r's feedback for the move s -a-> s2."""
        return feedback(self.table, self.watches, self.v, self.reward, self.goal, self.gamma, r, s, a, s2)

    def after_update(self, learner: Learner, r: int, s: int) -> None:
        """Catch up with run r's policy after the learner's update in state s."""
        row = learner.probs(r, s)
        if self.watches and policy_moved(self.local, self.pi[r, s], row):
            catch_up(self, r, s, row, learner.rule, learner.settings, learner.table[r])


def _trainer(layout: GridLayout, table: np.ndarray, pi: np.ndarray, gamma: float = 0.0, refresh: int = 1,
             local: bool = True) -> Trainer:
    runs, n_s, _ = pi.shape
    return Trainer(np.asarray(table, dtype=float), runs > 0, pi, np.zeros((runs, n_s)),
                   np.zeros((runs if local else 0, n_s, n_s)), np.zeros((runs, 2), dtype=np.int64),
                   layout.next_state, layout.state_reward[layout.next_state], layout.index(layout.goal),
                   bandwidth(layout), float(gamma), int(refresh), bool(local))


def table_trainer(layout: GridLayout, table: np.ndarray) -> Trainer:
    """A trainer whose feedback is a fixed (states, actions) table."""
    return _trainer(layout, table, np.zeros((0, layout.n_states, len(ACTIONS))))


def task_feedback(layout: GridLayout) -> Trainer:
    """The task reward as feedback: +5 on reaching the goal, -1 on entering an avoidance cell, else 0."""
    return table_trainer(layout, layout.state_reward[layout.next_state])


def optimal_moves(layout: GridLayout, reading: str = "text") -> np.ndarray:
    """(states, actions) True where the trainer calls the move "optimal".

    text: the move lies on a shortest avoidance-free path to the goal, i.e. it reaches a
      safe cell one step nearer (BFS) than where it left. From inside an avoidance cell the
      distance is 1 + that of its nearest safe neighbour, so leaving it the short way counts.
    code: the authors' rule (CliffWorldCoach.ActionFeedback): "up" from the start, else any
      move that shrinks the Manhattan distance to the goal.
    """
    if reading not in ACTION_READINGS:
        raise ValueError(f"unknown action-feedback reading {reading!r}; known: {', '.join(ACTION_READINGS)}")
    safe = layout.safe_distances()
    best = np.zeros((layout.n_states, len(ACTIONS)), dtype=bool)
    gx, gy = layout.goal
    for cell in layout.cells():
        moves = [layout.step(cell, a) for a in ACTIONS]
        if reading == "code":
            here = abs(gx - cell[0]) + abs(gy - cell[1])
            ok = [abs(gx - m[0]) + abs(gy - m[1]) < here for m in moves]
            if cell == layout.start:
                ok = [a == "up" for a in ACTIONS]
        else:
            near = [safe.get(m, np.inf) for m in moves]
            dist = safe.get(cell, 1 + min(near))
            ok = [m != cell and n < np.inf and n == dist - 1 for m, n in zip(moves, near)]
        best[layout.index(cell)] = ok
    return best


def action_feedback(layout: GridLayout, reading: str = "text") -> Trainer:
    """Policy-independent per-move feedback: +5 on reaching the goal, else -1 on entering an
    avoidance cell, else +1 for an "optimal" move (see `optimal_moves`), else 0."""
    ns = layout.next_state
    avoid = np.isin(ns, [layout.index(c) for c in layout.avoid])
    bonus = np.where(optimal_moves(layout, reading), 1.0, 0.0)
    return table_trainer(layout, np.where(layout.terminal[ns], GOAL_REWARD, np.where(avoid, AVOID_REWARD, bonus)))


def improvement_feedback(layout: GridLayout, learner: Learner, gamma: float = 0.99, *, refresh: int = 64,
                         local: bool | None = None) -> Trainer:
    """Feedback A^pi(s,a) = Q^pi(s,a) - V^pi(s) = R(s,a) + gamma V^pi(s') - V^pi(s) for the
    learner's policy at that moment, with V^pi exact (to rounding) for every run.

    Each run keeps V^pi (and, for local updates, M = (I - gamma P_pi)^-1), brought up to date
    only when the run's policy changed in the last update:
    - an update that can only move the visited state's row of pi (`learner.local_update`:
      Q-learning, TAMER, COACH with lambda 0) is a rank-one change of I - gamma P_pi, so M
      and V^pi follow exactly by the Sherman-Morrison identity in O(S^2), with M inverted
      afresh after `refresh` corrections so rounding cannot pile up;
    - otherwise (COACH with a trace, which moves many rows at once) V^pi is solved afresh.
    `local=False` forces the fresh solve for any learner (the benchmark's comparison).
    """
    local = learner.local_update if local is None else local
    trainer = _trainer(layout, np.zeros(learner.table.shape[1:]), np.empty(learner.table.shape), gamma, refresh,
                       local)
    trainer.pi[:] = learner.policy(range(len(learner.table)))
    for r in range(len(learner.table)):
        (_invert if local else _solve)(trainer, r)
    return trainer


def plus_task_reward(trainer: Trainer, layout: GridLayout) -> Trainer:
    """Feedback plus the task reward, the signal the authors' HumanFeedbackEnvironment hands
    to learners that read the environment's reward (their Q-learning and COACH set-up)."""
    return trainer._replace(table=trainer.table + layout.state_reward[layout.next_state])


def make_strategy(name: str, layout: GridLayout, learner: Learner | None, *, gamma: float = 0.99,
                  action_reading: str = "text", plus_reward: bool = False) -> Trainer:
    """The named feedback strategy, bound to `learner` where it needs to watch its policy.

    plus_reward adds the task reward to action and improvement feedback (see plus_task_reward).
    """
    if name == "task":
        return task_feedback(layout)
    if name == "action":
        trainer = action_feedback(layout, action_reading)
    elif name == "improvement":
        trainer = improvement_feedback(layout, learner, gamma)
    else:
        raise ValueError(f"unknown feedback strategy {name!r}; known: {', '.join(STRATEGIES)}")
    return plus_task_reward(trainer, layout) if plus_reward else trainer


@jit
def feedback(table, watches, v, reward, goal, gamma, r, s, a, s2):
    """Run r's feedback for the move s -a-> s2 by the policy that chose a (not yet updated):
    table[s, a], plus, if the trainer watches, A^pi(s,a) = R(s,a) + gamma V^pi(s') - V^pi(s)
    with v[r] the run's V^pi (0 at the goal)."""
    f = table[s, a]
    if watches:
        future = 0.0 if s2 == goal else gamma * v[r, s2]
        f += reward[s, a] + future - v[r, s]
    return f


@jit
def policy_moved(local, pi, row):
    """Must V^pi follow the learner, whose row of pi (kept: `pi`) is now `row`? Always, if not local."""
    if not local:
        return True
    for b in range(len(row)):
        if row[b] != pi[b]:
            return True
    return False


@jit
def catch_up(trainer, r, s, row, rule, settings, table):
    """Bring run r's V^pi up to date with the learner's policy (its table `table`), whose row in s is now `row`."""
    if trainer.local:
        sherman_morrison(trainer.inverse[r], trainer.v[r], trainer.pi[r, s], row, trainer.next_state[s],
                         trainer.reward[s], s, trainer.gamma)
        trainer.counts[r, 0] += 1
        if trainer.counts[r, 0] >= trainer.refresh:
            _invert(trainer, r)
    else:  # a trace moves many rows: solve afresh
        policy_into(rule, settings, table, trainer.pi[r])
        _solve(trainer, r)


@jit
def sherman_morrison(m, v, pi, row, next_s, reward_s, s, gamma):
    """Only pi(s,.) moved (from pi to row): A' = A + e_s c^T, c the change of row s of A = I - gamma P_pi.

    M' = M - M e_s c^T M / d and V' = V + M e_s (dr - c.V) / d, with d = 1 + c^T M e_s and
    dr = sum_a delta(a) R(s,a) the change of r_pi(s), where delta is the change of pi(s,.)
    and c is -gamma delta(a) at column s'(s,a). m = M and v = V^pi (updated in place), pi
    (set to row), next_s = s'(s,.), reward_s = R(s,.).
    """
    n = len(v)
    u = np.empty(n)  # M e_s
    c_m = np.zeros(n)  # c^T M: the rows of M at s'(s,a), weighted by c(a)
    dr = c_v = 0.0
    for b in range(len(pi)):
        delta = row[b] - pi[b]
        pi[b] = row[b]
        c = -gamma * delta
        dr += delta * reward_s[b]
        c_v += c * v[next_s[b]]
        for j in range(n):
            c_m[j] += c * m[next_s[b], j]
    d = 1.0 + c_m[s]
    step = (dr - c_v) / d
    for i in range(n):
        u[i] = m[i, s]
        v[i] += u[i] * step
    c_m /= d
    for i in range(n):
        for j in range(n):
            m[i, j] -= u[i] * c_m[j]


@jit
def _invert(trainer, r):
    """Fresh M = (I - gamma P_pi)^-1 and V^pi = M r_pi for run r."""
    a, r_pi = policy_system(trainer.pi[r], trainer.next_state, trainer.reward, trainer.goal, trainer.gamma)
    m = trainer.inverse[r]
    m[:] = 0.0
    for i in range(len(m)):
        m[i, i] = 1.0
    gauss_solve(a, m, trainer.band)
    for i in range(len(m)):
        trainer.v[r, i] = 0.0
        for j in range(len(m)):
            trainer.v[r, i] += m[i, j] * r_pi[j, 0]
    trainer.counts[r, 0] = 0
    trainer.counts[r, 1] += 1


@jit
def _solve(trainer, r):
    """Fresh V^pi = (I - gamma P_pi)^-1 r_pi for run r."""
    a, r_pi = policy_system(trainer.pi[r], trainer.next_state, trainer.reward, trainer.goal, trainer.gamma)
    gauss_solve(a, r_pi, trainer.band)
    for i in range(len(r_pi)):
        trainer.v[r, i] = r_pi[i, 0]
    trainer.counts[r, 1] += 1
