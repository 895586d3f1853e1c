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

from study.agents.softmax import sample
from study.cliff import compiled
from study.cliff.settings import CliffSettings, parse_agent, play_pair
from study.envs.grid import GridLayout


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

    `loop` plays the episodes: the compiled loop (study.cliff.compiled.train)
    unless another with `train`'s signature is given (the benchmark passes `train`).
    """
    return play_pair(settings, strategy_name, agent_name, compiled.train if loop is None else loop, progress)


def _pair_on_worker(args):
    """One pair on a cluster's worker (no progress callback crosses processes)."""
    settings, strategy_name, agent_name = args
    return run_pair(settings, strategy_name, agent_name)


def run_cliff(settings: CliffSettings, progress: Callable[[int], None] | None = None,
              workers: int = 1, cluster: str | None = None) -> CliffResult:
    """Train every (strategy, agent) pair of `settings`; `progress(n)` hears of finished episodes.

    With workers > 1 the pairs run in that many threads (the compiled loop releases the
    GIL, and threads share one copy of the compiled code); each pair's result depends
    only on the settings, so the steps are the same either way. `cluster`: a Dask scheduler's
    address (study.cluster): the pairs run on its workers instead, with the same steps; `progress`
    then hears of each pair's episodes when the pair is done.
    """
    result = CliffResult(settings)
    pairs = [(st, ag) for st in settings.strategies for ag in settings.agents]
    began = time.perf_counter()
    if cluster:
        from study.cluster import runner

        with runner(cluster) as pool:
            done = pool.map(_pair_on_worker, [(settings, st, ag) for st, ag in pairs])
        outcomes = dict(zip(pairs, done))
        if progress is not None:
            progress(settings.runs * settings.episodes * len(pairs))
    elif workers <= 1 or len(pairs) == 1:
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
