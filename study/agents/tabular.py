"""The cliff-world learners as one record, and the compiled calls the training loop makes on it.

A `Learner` holds a (runs, states, actions) table (Q, R_H or theta), COACH's trace, which
update rule applies and the settings the rules read. Compiled code asks three things of
one run of it: its action probabilities in a state (`probs_into`), its whole policy
(`policy_into`) and to learn from a step (`learn`); each takes the run's own table, so the
rules themselves, one per file (qlearning.py, tamer.py, coach.py), read like the seed's
formulas. This file only routes to them. (Compiled functions take arrays and the
all-float `Settings`, never the record: numba counts a reference for every array of a
record it passes, which would cost more than the step.)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from study.agents import coach as _coach
from study.agents import qlearning as _qlearning
from study.agents import tamer as _tamer
from study.agents.greedy import epsilon_greedy_into, epsilon_greedy_rows
from study.agents.softmax import softmax_into, softmax_rows
from study.jit import jit

Q_LEARNING, TAMER_TEXT, TAMER_REGRESSION, COACH = range(4)


class Settings(NamedTuple):
    """What the update rules read (0 where a rule has no such setting)."""

    alpha: float
    """Learning rate."""
    gamma: float
    """Q-learning's discount."""
    epsilon: float
    """Exploration of the epsilon-greedy learners (Q-learning, TAMER)."""
    lam: float
    """COACH's trace decay lambda."""
    beta: float
    """COACH's softmax inverse temperature."""


class Learner(NamedTuple):
    """One learner for a batch of independent runs."""

    rule: int
    """Q_LEARNING, TAMER_TEXT, TAMER_REGRESSION or COACH."""
    table: np.ndarray
    """(runs, states, actions): Q for Q-learning, R_H for TAMER, theta for COACH; 0 to start."""
    trace: np.ndarray
    """(runs, states, actions): COACH's eligibility trace e (unused by the others)."""
    settings: Settings

    @property
    def local_update(self) -> bool:
        """An update changes the policy in the visited state only (Q-learning, TAMER, COACH with lambda 0)."""
        return self.rule != COACH or self.settings.lam == 0.0

    def probs(self, r: int, s: int) -> np.ndarray:
        """Run r's action probabilities in state s."""
        out = np.empty(self.table.shape[-1])
        probs_into(self.rule, self.settings, self.table[r, s], out)
        return out

    def policy(self, runs) -> np.ndarray:
        """(len(runs), states, actions): the current policies of the given runs."""
        out = np.empty((len(runs), *self.table.shape[1:]))
        for i, r in enumerate(runs):
            policy_into(self.rule, self.settings, self.table[r], out[i])
        return out

    def learn(self, r: int, s: int, a: int, f: float, s2: int = 0, terminal: bool = False) -> None:
        """Run r learns from feedback f for taking a in s (reaching s2, terminal or not)."""
        learn(self.rule, self.settings, self.table[r], self.trace[r], s, a, float(f), s2, bool(terminal))


def _new(rule: int, shape: tuple[int, int, int], **settings: float) -> Learner:
    given = {"alpha": 0.0, "gamma": 0.0, "epsilon": 0.0, "lam": 0.0, "beta": 0.0, **settings}
    return Learner(rule, np.zeros(shape), np.zeros(shape), Settings(**{k: float(v) for k, v in given.items()}))


def q_learning(runs: int, n_states: int, n_actions: int, *, alpha: float = 0.2, gamma: float = 0.99,
               epsilon: float = 0.0) -> Learner:
    """Q-learning (qlearning.py): the seed's alpha 0.2, gamma 0.99, greedy (epsilon 0)."""
    return _new(Q_LEARNING, (runs, n_states, n_actions), alpha=alpha, gamma=gamma, epsilon=epsilon)


def tamer(runs: int, n_states: int, n_actions: int, *, alpha: float = 0.2, epsilon: float = 0.2,
          reading: str = "regression") -> Learner:
    """TAMER (tamer.py): the seed's alpha 0.2, epsilon 0.2; `reading` "regression" or "text"."""
    if reading not in _tamer.READINGS:
        raise ValueError(f"unknown TAMER reading {reading!r}; known: {', '.join(_tamer.READINGS)}")
    rule = TAMER_REGRESSION if reading == "regression" else TAMER_TEXT
    return _new(rule, (runs, n_states, n_actions), alpha=alpha, epsilon=epsilon)


def coach(runs: int, n_states: int, n_actions: int, *, alpha: float = 0.05, lam: float = 0.0,
          beta: float = 1.0) -> Learner:
    """COACH (coach.py): the seed's alpha 0.05, beta 1, lambda 0."""
    return _new(COACH, (runs, n_states, n_actions), alpha=alpha, lam=lam, beta=beta)


@jit
def probs_into(rule, settings, values, out):
    """out = the action probabilities for one state's row of a run's table: softmax(beta theta)
    for COACH, epsilon-greedy on the values otherwise."""
    if rule == COACH:
        softmax_into(values, settings.beta, out)
    else:
        epsilon_greedy_into(values, settings.epsilon, out)


@jit
def policy_into(rule, settings, table, out):
    """out (states, actions) = the whole policy of one run's table."""
    if rule == COACH:
        softmax_rows(table, settings.beta, out)
    else:
        epsilon_greedy_rows(table, settings.epsilon, out)


@jit
def learn(rule, settings, table, trace, s, a, f, s2, terminal):
    """One run's update (its table and trace) from feedback f for taking a in s and reaching s2."""
    if rule == Q_LEARNING:
        _qlearning.update(table, s, a, f, s2, terminal, settings.alpha, settings.gamma)
    elif rule == COACH:
        _coach.update(table, trace, s, a, f, settings.alpha, settings.lam, settings.beta)
    else:
        _tamer.update(table, s, a, f, settings.alpha, rule == TAMER_REGRESSION)
