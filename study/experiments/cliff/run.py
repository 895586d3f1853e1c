"""The paper's "Comparison of Update Rules": Q-learning, TAMER and COACH under three trainers.

`run_cliff(settings)` trains every (strategy, agent) pair for `runs` independent runs of
`episodes` episodes in the 8x5 cliff world and returns the steps each episode took.
All runs of a pair advance together (arrays with a leading runs axis); a run that
ends an episode starts its next one at once, so a batched step moves every run that
still has episodes to play. Each pair draws from its own generator, spawned from
`seed`, so the same seed gives the same steps whatever else is run beside it.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from study.agents.coach import Coach
from study.agents.qlearning import QLearning
from study.agents.softmax import sample
from study.agents.tamer import READINGS as TAMER_READINGS
from study.agents.tamer import Tamer
from study.checks import check_range
from study.envs.grid import ACTIONS, LAYOUTS, GridLayout
from study.trainers.cliff import ACTION_READINGS, STRATEGIES, make_strategy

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


def train(layout: GridLayout, agent, strategy, *, runs: int, episodes: int, cap: int,
          rng: np.random.Generator, progress: Callable[[int], None] | None = None) -> np.ndarray:
    """Steps of every (run, episode): all unfinished runs advance one step per loop.

    `active`, `s` and `t` list only the runs still playing (their index, state and steps
    into the episode); they shrink when a run has played all its episodes.
    """
    steps = np.zeros((runs, episodes), dtype=np.int64)
    episode = np.zeros(runs, dtype=np.int64)
    start = layout.index(layout.start)
    next_state, terminal = layout.next_state, layout.terminal
    active = np.arange(runs)
    s = np.full(runs, start)
    t = np.zeros(runs, dtype=np.int64)
    agent.start_episode(active)
    while active.size:
        a = sample(agent.probs(active, s), rng)
        s2 = next_state[s, a]
        done = terminal[s2]
        f = strategy.feedback(active, s, a, s2)
        agent.update(active, s, a, f, s2, done)
        strategy.after_update(active, s)
        t += 1
        ended = done | (t >= cap)
        if not ended.any():
            s = s2
            continue
        over = active[ended]
        steps[over, episode[over]] = t[ended]
        episode[over] += 1
        agent.start_episode(over)
        s = np.where(ended, start, s2)
        t[ended] = 0
        playing = episode[active] < episodes
        if not playing.all():
            active, s, t = active[playing], s[playing], t[playing]
        if progress is not None:
            progress(len(over))
    return steps


@dataclass
class CliffResult:
    """Steps per (run, episode) for each "<strategy>/<agent>", and what the run cost."""

    settings: CliffSettings
    steps: dict[str, np.ndarray] = field(default_factory=dict)
    elapsed_s: float = 0.0
    solves: int = 0

    @property
    def steps_simulated(self) -> int:
        return int(sum(int(s.sum()) for s in self.steps.values()))


def run_pair(settings: CliffSettings, strategy_name: str, agent_name: str,
             progress: Callable[[int], None] | None = None, *, loop: Callable | None = None) -> tuple[np.ndarray, int]:
    """(steps of shape (runs, episodes), policy evaluations solved) of one (strategy, agent) pair.

    `loop` plays the episodes: the compiled loop (study.experiments.cliff.compiled.train)
    unless another with `train`'s signature is given (the benchmark passes `train`).
    """
    if loop is None:
        from study.experiments.cliff.compiled import train as loop  # loads numba only to run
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


def run_cliff(settings: CliffSettings, progress: Callable[[int], None] | None = None,
              workers: int = 1) -> CliffResult:
    """Train every (strategy, agent) pair of `settings`; `progress(n)` hears of finished episodes.

    With workers > 1 the pairs run in that many threads (the compiled loop releases the
    GIL, and threads share one copy of the compiled code); each pair's result depends
    only on the settings, so the steps are the same either way.
    """
    result = CliffResult(settings)
    pairs = [(st, ag) for st in settings.strategies for ag in settings.agents]
    began = time.perf_counter()
    if workers <= 1 or len(pairs) == 1:
        outcomes = {(st, ag): run_pair(settings, st, ag, progress) for st, ag in pairs}
    else:
        lock = threading.Lock()

        def report(n: int) -> None:
            if progress is not None:
                with lock:
                    progress(n)

        # the costliest first (improvement feedback, above all with a trace), so the threads finish together
        def cost(pair):
            kind, opts = parse_agent(pair[1])
            return ("improvement", "action", "task").index(pair[0]), -opts.get("lam", 0.0)

        order = sorted(pairs, key=cost)
        with ThreadPoolExecutor(workers) as pool:
            futures = {pair: pool.submit(run_pair, settings, *pair, report) for pair in order}
            outcomes = {pair: f.result() for pair, f in futures.items()}
    for st, ag in pairs:
        result.steps[f"{st}/{ag}"], solves = outcomes[(st, ag)]
        result.solves += solves
    result.elapsed_s = time.perf_counter() - began
    return result
