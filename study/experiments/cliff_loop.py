"""The compiled loop that trains one (strategy, agent) pair of the cliff-world comparison.

All runs of a pair advance together, one step each per pass, in the order of their
index, each drawing one uniform from the pair's generator; a run that ends an episode
starts its next one at once, and a run that has played all its episodes leaves the
pass. So the generator's stream, and with it every result, is fixed by the seed alone.
The cost is that of the simulated steps: each is a few scalar operations on one run's
tables (`study.agents.tabular`, `study.trainers.cliff`), with no per-pass overhead.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from study.agents.softmax import draw
from study.agents.tabular import Learner, learn, probs_into
from study.envs.grid import GridLayout
from study.jit import jit
from study.trainers.cliff import Trainer, catch_up, feedback, policy_moved


@jit
def _play(learner, trainer, next_state, terminal, start, cap, episodes, rng, active, s, t, episode, steps,
          budget):
    """Pass over the runs still playing until `budget` episodes have ended or every run is done.

    `active`, `s` and `t` list the runs still playing (their index, state and steps into the
    episode); returns how many still play (now the first entries of those lists) and how
    many episodes ended.
    """
    rule, table, trace, settings = learner
    given, watches, pi, v, reward, goal, gamma, local = (trainer.table, trainer.watches, trainer.pi, trainer.v,
                                                         trainer.reward, trainer.goal, trainer.gamma, trainer.local)
    probs = np.empty(next_state.shape[1])
    playing, ended = len(active), 0
    while playing and ended < budget:
        kept = 0
        for i in range(playing):
            r, here = active[i], s[i]
            probs_into(rule, settings, table[r, here], probs)
            a = draw(probs, rng.random())
            s2 = next_state[here, a]
            done = terminal[s2]
            f = feedback(given, watches, v, reward, goal, gamma, r, here, a, s2)
            learn(rule, settings, table[r], trace[r], here, a, f, s2, done)
            if watches:  # improvement feedback: keep up with the policy just learnt
                probs_into(rule, settings, table[r, here], probs)
                if policy_moved(local, pi[r, here], probs):
                    catch_up(trainer, r, here, probs, rule, settings, table[r])
            t[i] += 1
            s[i] = s2
            if done or t[i] >= cap:
                steps[r, episode[r]] = t[i]
                episode[r] += 1
                ended += 1
                trace[r] = 0.0  # a new episode: clear the trace (only COACH keeps one)
                s[i], t[i] = start, 0
            if episode[r] < episodes:  # keep it playing: close up the lists over the runs that left
                active[kept], s[kept], t[kept] = r, s[i], t[i]
                kept += 1
        playing = kept
    return playing, ended


def train(layout: GridLayout, learner: Learner, trainer: Trainer, *, runs: int, episodes: int, cap: int,
          rng: np.random.Generator, progress: Callable[[int], None] | None = None,
          compiled: bool = True) -> np.ndarray:
    """Steps of every (run, episode) of `runs` runs of `episodes` episodes; `progress(n)` hears of ended episodes.

    compiled=False runs the very same loop in the Python interpreter, one call into the
    compiled rules per step (the benchmark's and the tests' point of comparison).
    """
    play = _play if compiled else _play.py_func
    steps = np.zeros((runs, episodes), dtype=np.int64)
    episode = np.zeros(runs, dtype=np.int64)
    active = np.arange(runs, dtype=np.int64)
    t = np.zeros(runs, dtype=np.int64)
    learner.trace[:] = 0.0
    start = layout.index(layout.start)
    s = np.full(runs, start, dtype=np.int64)
    while len(active):
        playing, ended = play(learner, trainer, layout.next_state, layout.terminal, start, cap, episodes, rng,
                               active, s, t, episode, steps, runs)
        active, s, t = active[:playing], s[:playing], t[:playing]
        if progress is not None:
            progress(ended)
    return steps
