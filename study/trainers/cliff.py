"""Simulated trainers of the seed's cliff-world comparison: task, action and improvement feedback.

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


def transition_tensor(layout: GridLayout) -> np.ndarray:
    """(states, actions, states) one-hot T(s'|s,a) of the deterministic grid."""
    n_s, n_a = layout.next_state.shape
    onehot = np.zeros((n_s, n_a, n_s))
    onehot[np.arange(n_s)[:, None], np.arange(n_a)[None, :], layout.next_state] = 1.0
    return onehot


def evaluate_policy(pi: np.ndarray, layout: GridLayout, gamma: float,
                    onehot: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Exact Q^pi and V^pi on the task rewards for a batch of policies pi (n, states, actions).

    V^pi = (I - gamma P_pi)^-1 r_pi, the goal absorbing with value 0; then
    Q^pi(s,a) = R(s,a) + gamma V^pi(s'). One batched linear solve; gamma < 1 keeps it regular.
    Returns (Q of shape (n, states, actions), V of shape (n, states)).
    """
    n, n_s, n_a = pi.shape
    ns, term = layout.next_state, layout.terminal
    reward = layout.state_reward[ns]  # (states, actions): reward for entering s'
    onehot = transition_tensor(layout) if onehot is None else onehot
    p = np.matmul(pi.transpose(1, 0, 2), onehot).transpose(1, 0, 2)  # (n, s, s')
    p[:, term, :] = 0.0
    r_pi = (pi * reward).sum(axis=-1)
    r_pi[:, term] = 0.0
    v = np.linalg.solve(np.eye(n_s) - gamma * p, r_pi[..., None])[..., 0]
    q = reward + gamma * v[:, ns]
    q[:, term, :] = 0.0
    return q, v


class ImprovementFeedback:
    """Feedback A^pi(s,a) = Q^pi(s,a) - V^pi(s) for the learner's policy at that moment.

    The advantage table of every run is cached and re-solved only for runs whose policy
    actually changed in the last update (Q-learning and TAMER change theirs rarely).
    """

    def __init__(self, layout: GridLayout, agent, n_runs: int, gamma: float = 0.99):
        self.layout, self.agent, self.gamma = layout, agent, gamma
        self.onehot = transition_tensor(layout)
        self.pi = agent.policy(np.arange(n_runs))
        self.advantage = self._advantage(self.pi)
        self.solves = n_runs

    def _advantage(self, pi: np.ndarray) -> np.ndarray:
        q, v = evaluate_policy(pi, self.layout, self.gamma, self.onehot)
        return q - v[..., None]

    def feedback(self, runs, s, a, s2) -> np.ndarray:
        return self.advantage[runs, s, a]

    def after_update(self, runs, s) -> None:
        if self.agent.local_update:  # only the visited state's action probabilities can move
            rows = self.agent.probs(runs, s)
            changed = (rows != self.pi[runs, s]).any(axis=-1)
            if not changed.any():
                return
            moved = runs[changed]
            self.pi[moved, s[changed]] = rows[changed]
            new = self.pi[moved]
        else:
            new = self.agent.policy(runs)
            changed = (new != self.pi[runs]).any(axis=(1, 2))
            if not changed.any():
                return
            moved, new = runs[changed], new[changed]
            self.pi[moved] = new
        self.advantage[moved] = self._advantage(new)
        self.solves += len(moved)


def make_strategy(name: str, layout: GridLayout, agent, n_runs: int, *, gamma: float = 0.99,
                  action_reading: str = "text"):
    """The named feedback strategy, bound to `agent` where it needs to watch its policy."""
    if name == "task":
        return TaskFeedback(layout)
    if name == "action":
        return ActionFeedback(layout, action_reading)
    if name == "improvement":
        return ImprovementFeedback(layout, agent, n_runs, gamma)
    raise ValueError(f"unknown feedback strategy {name!r}; known: {', '.join(STRATEGIES)}")
