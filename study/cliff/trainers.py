"""Simulated trainers of the paper's cliff-world comparison: task, action and improvement feedback.

Each strategy is batched over runs like the agents: `feedback(runs, s, a, s2)` returns
one feedback per run for the transition it just made, and `after_update(runs)` lets a
strategy that watches the learner (improvement) catch up with the updated policy.
"""

from __future__ import annotations

import numpy as np

from study.envs.grid import ACTIONS, AVOID_REWARD, GOAL_REWARD, GridLayout

STRATEGIES = ("task", "action", "improvement")
ACTION_READINGS = ("text", "code")


class TaskFeedback:
    """The task reward as feedback: +5 on reaching the goal, -1 on entering an avoidance cell, else 0."""

    def __init__(self, layout: GridLayout):
        self.reward = layout.state_reward

    def feedback(self, runs, s, a, s2) -> np.ndarray:
        return self.reward[s2]

    def after_update(self, runs, s) -> None:
        """Policy-independent: nothing to track."""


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


class ActionFeedback:
    """Policy-independent per-move feedback: +5 on reaching the goal, else -1 on entering an
    avoidance cell, else +1 for an "optimal" move (see `optimal_moves`), else 0."""

    def __init__(self, layout: GridLayout, reading: str = "text"):
        ns = layout.next_state
        avoid = np.isin(ns, [layout.index(c) for c in layout.avoid])
        bonus = np.where(optimal_moves(layout, reading), 1.0, 0.0)
        self.table = np.where(layout.terminal[ns], GOAL_REWARD, np.where(avoid, AVOID_REWARD, bonus))

    def feedback(self, runs, s, a, s2) -> np.ndarray:
        return self.table[s, a]

    def after_update(self, runs, s) -> None:
        """Policy-independent: nothing to track."""


class PolicyEvaluator:
    """Exact Q^pi and V^pi on the task rewards for batches of policies (n, states, actions).

    V^pi = (I - gamma P_pi)^-1 r_pi with the goal absorbing at value 0, then
    Q^pi(s,a) = R(s,a) + gamma V^pi(s'): one batched linear solve (gamma < 1 keeps
    I - gamma P_pi regular). P_pi is scattered straight from pi: in the deterministic
    grid, (s, a) moves all of pi(s,a) to the single cell s'(s,a).
    """

    def __init__(self, layout: GridLayout, gamma: float):
        self.gamma = gamma
        self.n_states, self.n_actions = layout.next_state.shape
        self.next_state = layout.next_state
        self.live = (~layout.terminal).astype(float)  # goal rows of P and r_pi stay 0
        self.reward = layout.state_reward[layout.next_state]  # (states, actions): reward for entering s'
        # flat position of P[s, s'(s,a)] for each action; distinct across s for a fixed a
        self.flat = np.arange(self.n_states)[:, None] * self.n_states + layout.next_state
        self.diagonal = np.arange(self.n_states) * (self.n_states + 1)

    def system(self, pi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(I - gamma P_pi of shape (n, states, states), r_pi of shape (n, states))."""
        n, n_s = pi.shape[0], self.n_states
        weight = pi * (-self.gamma * self.live)[:, None]  # -gamma pi(s,a), 0 in the goal row
        a_flat = np.zeros((n, n_s * n_s))
        for a in range(self.n_actions):
            a_flat[:, self.flat[:, a]] += weight[:, :, a]
        a_flat[:, self.diagonal] += 1.0
        return a_flat.reshape(n, n_s, n_s), self.expected_reward(pi)

    def expected_reward(self, pi: np.ndarray) -> np.ndarray:
        """r_pi(s) = sum_a pi(s,a) R(s,a), 0 at the goal."""
        return (pi * self.reward).sum(axis=-1) * self.live

    def action_values(self, v: np.ndarray) -> np.ndarray:
        """Q(s,a) = R(s,a) + gamma V(s'(s,a)), 0 at the goal."""
        return (self.reward + self.gamma * v[:, self.next_state]) * self.live[:, None]

    def values(self, pi: np.ndarray) -> np.ndarray:
        """V^pi of shape (n, states) of each policy in pi."""
        matrix, r_pi = self.system(pi)
        return np.linalg.solve(matrix, r_pi[..., None])[..., 0]

    def __call__(self, pi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(Q of shape (n, states, actions), V of shape (n, states)) of each policy in pi."""
        v = self.values(pi)
        return self.action_values(v), v


def evaluate_policy(pi: np.ndarray, layout: GridLayout, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact (Q^pi, V^pi) of a batch of policies; see `PolicyEvaluator`."""
    return PolicyEvaluator(layout, gamma)(pi)


class ImprovementFeedback:
    """Feedback A^pi(s,a) = Q^pi(s,a) - V^pi(s) = R(s,a) + gamma V^pi(s') - V^pi(s) for the
    learner's policy at that moment, with V^pi exact (to rounding) for every run.

    Each run keeps V^pi and M = (I - gamma P_pi)^-1, and both are brought up to date only
    when the run's policy changed in the last update:
    - an update that can only move the visited state's row of pi (`agent.local_update`:
      Q-learning, TAMER, COACH with lambda 0) is a rank-one change of I - gamma P_pi, so M
      and V^pi follow exactly by the Sherman-Morrison identity in O(S^2);
    - otherwise (COACH with a trace, which moves many rows at once) V^pi is solved afresh
      by one batched linear solve for the runs that changed.
    M is rebuilt by a direct inverse after `refresh` rank-one corrections so rounding
    cannot pile up.
    """

    def __init__(self, layout: GridLayout, agent, n_runs: int, gamma: float = 0.99, *, refresh: int = 64):
        self.agent, self.refresh = agent, refresh
        self.evaluate = ev = PolicyEvaluator(layout, gamma)
        self.pi = agent.policy(np.arange(n_runs))
        self.v = np.empty((n_runs, ev.n_states))
        self.solves = 0
        if agent.local_update:
            self.inverse = np.empty((n_runs, ev.n_states, ev.n_states))
            self._scratch = np.empty_like(self.inverse)
            self.corrections = np.zeros(n_runs, dtype=np.int64)
            self._rebuild(np.arange(n_runs))
        else:
            self._solve(np.arange(n_runs))

    def _rebuild(self, runs: np.ndarray) -> None:
        """Fresh M and V^pi by a direct inverse."""
        matrix, r_pi = self.evaluate.system(self.pi[runs])
        self.inverse[runs] = m = np.linalg.inv(matrix)
        self.v[runs] = np.einsum("nst,nt->ns", m, r_pi)
        self.corrections[runs] = 0
        self.solves += len(runs)

    def _solve(self, runs: np.ndarray) -> None:
        """Fresh V^pi by a direct batched solve."""
        self.v[runs] = self.evaluate.values(self.pi[runs])
        self.solves += len(runs)

    def feedback(self, runs, s, a, s2) -> np.ndarray:
        """A^pi(s,a) with the V^pi of the policy that chose a (the learner has not yet learnt from it)."""
        ev = self.evaluate
        return ev.reward[s, a] + ev.gamma * self.v[runs, s2] * ev.live[s2] - self.v[runs, s]

    def after_update(self, runs, s) -> None:
        """Bring V^pi up to date with the policy the learner's update just produced."""
        if self.agent.local_update:
            self._rank_one(runs, s)
            return
        self.pi[runs] = self.agent.policy(runs)  # a trace moves many rows: solve afresh
        self._solve(runs)

    def _rank_one(self, runs, s) -> None:
        """Only pi(s, .) moved: A' = A + e_s c^T with c the change of row s of I - gamma P_pi."""
        rows = self.agent.probs(runs, s)
        changed = (rows != self.pi[runs, s]).any(axis=-1)
        if not changed.any():
            return
        moved, ms, rows = runs[changed], s[changed], rows[changed]
        ev, k = self.evaluate, np.arange(len(moved))
        delta = rows - self.pi[moved, ms]
        self.pi[moved, ms] = rows
        m, v = self.inverse, self.v[moved]
        u = m[moved, :, ms]  # M e_s
        nxt = ev.next_state[ms]  # (k, actions): c = -gamma delta(a) at column s'(s,a), summed
        c = -ev.gamma * delta
        c_m = np.einsum("ka,kat->kt", c, m[moved[:, None], nxt])  # c^T M
        c_v = (c * v[k[:, None], nxt]).sum(axis=-1)  # c . V
        d = 1.0 + c_m[k, ms]  # 1 + c^T M e_s
        d_r = (delta * ev.reward[ms]).sum(axis=-1)  # change of r_pi(s)
        self.v[moved] = v + u * ((d_r - c_v) / d)[:, None]  # V' = V + M e_s (dr - c.V) / d
        c_m /= d[:, None]
        if 2 * len(moved) >= len(self.inverse):  # most runs moved: update all in place, others by 0
            u_all, w_all = np.zeros(self.v.shape), np.zeros(self.v.shape)
            u_all[moved], w_all[moved] = u, c_m
            np.multiply(u_all[:, :, None], w_all[:, None, :], out=self._scratch)
            self.inverse -= self._scratch  # M' = M - M e_s c^T M / d
        else:
            self.inverse[moved] = m[moved] - u[:, :, None] * c_m[:, None, :]
        self.corrections[moved] += 1
        stale = moved[self.corrections[moved] >= self.refresh]
        if len(stale):
            self._rebuild(stale)


class PlusTaskReward:
    """Feedback plus the task reward, the signal the authors' HumanFeedbackEnvironment hands
    to learners that read the environment's reward (their Q-learning and COACH set-up)."""

    def __init__(self, inner, layout: GridLayout):
        self.inner, self.reward = inner, layout.state_reward

    def feedback(self, runs, s, a, s2) -> np.ndarray:
        return self.inner.feedback(runs, s, a, s2) + self.reward[s2]

    def after_update(self, runs, s) -> None:
        self.inner.after_update(runs, s)

    @property
    def solves(self) -> int:
        """The inner strategy's count of exact policy evaluations (0 if it needs none)."""
        return getattr(self.inner, "solves", 0)


def make_strategy(name: str, layout: GridLayout, agent, n_runs: int, *, gamma: float = 0.99,
                  action_reading: str = "text", plus_reward: bool = False):
    """The named feedback strategy, bound to `agent` where it needs to watch its policy.

    plus_reward adds the task reward to action and improvement feedback (see PlusTaskReward).
    """
    if name == "task":
        return TaskFeedback(layout)
    if name == "action":
        strategy = ActionFeedback(layout, action_reading)
    elif name == "improvement":
        strategy = ImprovementFeedback(layout, agent, n_runs, gamma)
    else:
        raise ValueError(f"unknown feedback strategy {name!r}; known: {', '.join(STRATEGIES)}")
    return PlusTaskReward(strategy, layout) if plus_reward else strategy
