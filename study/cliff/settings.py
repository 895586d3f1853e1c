"""What a cliff-world comparison is made of: its settings, its learners' names, and each pair.

`CliffSettings` fixes a comparison; `play_pair` builds one (strategy, agent) pair's learner,
trainer and random stream from it and hands them to a training loop (the compiled one of
study.cliff.compiled, or the plain one of study.cliff.run). Both loops and the warm-up
that compiles them import this module, and it imports neither.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from study.agents.coach import Coach
from study.agents.qlearning import QLearning
from study.agents.tamer import READINGS as TAMER_READINGS
from study.agents.tamer import Tamer
from study.checks import check_range
from study.cliff.trainers import ACTION_READINGS, STRATEGIES, make_strategy
from study.envs.grid import ACTIONS, LAYOUTS

AGENTS = ("q", "tamer", "coach", "coach-0.9")


@dataclass(frozen=True)
class CliffSettings:
    """Everything that determines a cliff-world comparison; saved as settings.json beside it."""

    runs: int = 99
    """Independent runs per (strategy, agent) pair (the paper: 99)."""
    episodes: int = 100
    """Episodes per run (the paper's Figure 3 shows 100)."""
    cap: int = 1000
    """An episode that has not reached the goal after this many steps ends (the paper: 1000)."""
    agents: tuple[str, ...] = AGENTS
    """Learners: "q", "tamer" (default reading), "tamer-text", "tamer-regression", "coach" (lambda 0),
    "coach-<lambda>" (e.g. "coach-0.9")."""
    strategies: tuple[str, ...] = STRATEGIES
    """Simulated trainers: "task", "action", "improvement"."""
    seed: int = 0
    """Root of all randomness; each pair gets a child generator spawned from it."""
    layout: str = "cliff"
    """Grid layout name (study.envs.grid.LAYOUTS)."""
    tamer_reading: str = "regression"
    """TAMER update for agent "tamer": "regression" (R_H += alpha (f - R_H) every step, the authors' code;
    the default, because its share of never-improving runs under improvement feedback matches the
    paper's 29%) or "text" (R_H += alpha f, the paper's words)."""
    action_reading: str = "text"
    """Which moves action feedback calls optimal: "text" (shortest avoidance-free path) or
    "code" (the authors' Manhattan rule with "up" from the start)."""
    plus_reward: bool = False
    """If true, Q-learning and COACH get feedback + task reward under action and improvement
    feedback, as the authors' HumanFeedbackEnvironment delivers it (TAMER gets feedback alone)."""
    gamma: float = 0.99
    """Discount of Q-learning and of the improvement trainer's policy evaluation."""
    q_alpha: float = 0.2
    """Q-learning learning rate."""
    q_epsilon: float = 0.0
    """Q-learning exploration: 0 is the paper's greedy rule; 0.1 is BURLAP's default epsilon-greedy."""
    tamer_alpha: float = 0.2
    """TAMER learning rate."""
    tamer_epsilon: float = 0.2
    """TAMER exploration: epsilon/4 to every action, the rest to the tied maxima."""
    coach_alpha: float = 0.05
    """COACH learning rate."""
    coach_beta: float = 1.0
    """COACH softmax inverse temperature."""

    def __post_init__(self):
        for name in self.agents:
            parse_agent(name)
        for name in self.strategies:
            if name not in STRATEGIES:
                raise ValueError(f"unknown strategy {name!r}; known: {', '.join(STRATEGIES)}")
        if self.tamer_reading not in TAMER_READINGS:
            raise ValueError(f"unknown TAMER reading {self.tamer_reading!r}; known: {', '.join(TAMER_READINGS)}")
        if self.action_reading not in ACTION_READINGS:
            raise ValueError(f"unknown action-feedback reading {self.action_reading!r}; "
                             f"known: {', '.join(ACTION_READINGS)}")
        if self.layout not in LAYOUTS:
            raise ValueError(f"unknown layout {self.layout!r}")
        if len(set(self.agents)) < len(self.agents) or len(set(self.strategies)) < len(self.strategies):
            raise ValueError("agents and strategies must not repeat")
        if not 0.0 <= self.q_epsilon <= 1.0:
            raise ValueError("q_epsilon must lie in [0, 1]")
        if min(self.runs, self.episodes, self.cap) < 1:
            raise ValueError("runs, episodes and cap must be at least 1")
        check_range("seed", self.seed, 0)  # numpy's SeedSequence takes no negative seed


def parse_agent(name: str) -> tuple[str, dict]:
    """("q"|"tamer"|"coach", options) for an agent name such as "coach-0.9" or "tamer-regression"."""
    kind, _, option = name.partition("-")
    if kind == "q" and not option:
        return "q", {}
    if kind == "tamer" and (not option or option in TAMER_READINGS):
        return "tamer", {"reading": option} if option else {}
    if kind == "coach":
        try:
            lam = float(option) if option else 0.0
        except ValueError:
            raise ValueError(f"agent {name!r}: lambda {option!r} is not a number (use e.g. coach-0.9)") from None
        if not 0.0 <= lam < 1.0:
            raise ValueError(f"agent {name!r}: lambda must be in [0, 1), not {option}")
        return "coach", {"lam": lam}
    raise ValueError(f"unknown agent {name!r}; use q, tamer, tamer-text, tamer-regression, coach or coach-<lambda>")


def make_agent(name: str, settings: CliffSettings, n_states: int):
    """A fresh learner for all `settings.runs` runs, with the settings' parameters."""
    kind, opts = parse_agent(name)
    shape = (settings.runs, n_states, len(ACTIONS))
    if kind == "q":
        return QLearning(*shape, alpha=settings.q_alpha, gamma=settings.gamma, epsilon=settings.q_epsilon)
    if kind == "tamer":
        return Tamer(*shape, alpha=settings.tamer_alpha, epsilon=settings.tamer_epsilon,
                     reading=opts.get("reading", settings.tamer_reading))
    return Coach(*shape, alpha=settings.coach_alpha, lam=opts["lam"], beta=settings.coach_beta)


def play_pair(settings: CliffSettings, strategy_name: str, agent_name: str, loop: Callable,
              progress: Callable[[int], None] | None = None) -> tuple[np.ndarray, int]:
    """(steps of shape (runs, episodes), policy evaluations solved) of one (strategy, agent) pair,
    its episodes played by `loop` (a function with study.cliff.run.train's signature)."""
    layout = LAYOUTS[settings.layout]
    # a stable child stream per pair: the same seed gives the same steps in any selection
    entropy = [settings.seed, STRATEGIES.index(strategy_name), *map(ord, agent_name)]
    rng = np.random.default_rng(np.random.SeedSequence(entropy))
    agent = make_agent(agent_name, settings, layout.n_states)
    plus = settings.plus_reward and parse_agent(agent_name)[0] in ("q", "coach")
    strategy = make_strategy(strategy_name, layout, agent, settings.runs, gamma=settings.gamma,
                             action_reading=settings.action_reading, plus_reward=plus)
    steps = loop(layout, agent, strategy, runs=settings.runs, episodes=settings.episodes,
                 cap=settings.cap, rng=rng, progress=progress)
    return steps, getattr(strategy, "solves", 0)
