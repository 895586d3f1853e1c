"""Whole dog studies simulated offline, many at once, for `coachlab power`.

`simulate_studies` runs `reps` replications of the study with `participants` split
evenly over the conditions (as the server's balanced assignment does): every simulated
participant answers every trial of their condition, tutorial first, as
`SimulatedParticipant` does through the API. The dog never reacts to feedback, so a
trial's intended feedback is the same for everyone in a condition; the people of all
replications are drawn as arrays (`draw_person(size=...)`) and answer through
`respond_many`, the same noise as one participant's `respond`.

`only` limits the answers drawn to the trials an analysis reads (the planned tests
read one): the intended feedback still follows from the whole trial sequence, and
answers are independent given a person's traits, so the answers left out would not
change those that are drawn, only cost time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from study.dog.protocol import Protocol, Trial
from study.dog.trainers import (
    FeedbackModel,
    Move,
    draw_person,
    feedback_mean,
    judged_moves,
    respond_many,
)


def split(participants: int, conditions: tuple[str, ...]) -> dict[str, int]:
    """Participants per condition: as even as possible, the first conditions take the remainder."""
    base, extra = divmod(participants, len(conditions))
    return {c: base + (i < extra) for i, c in enumerate(conditions)}


def intended_along(protocol: Protocol, condition: str, model: FeedbackModel) -> np.ndarray:
    """(trials,) the noise-free feedback on each trial of `condition`, tutorial first."""
    trials = protocol.trials(condition)
    layout = protocol.layout.grid
    moves = [Move.from_trial(t.model_dump()) for t in trials]
    q, expected, _ = judged_moves(moves, [t.phase == "training" for t in trials],
                                  protocol.path(protocol.conditions[condition].prior_label), layout, model)
    return feedback_mean(q, expected, model)


@dataclass(frozen=True)
class SimulatedStudies:
    """Per condition, the answers of every replication: (reps, participants, trials drawn)."""

    trials: Mapping[str, tuple[Trial, ...]]
    value: Mapping[str, np.ndarray]
    touched: Mapping[str, np.ndarray]

    def measured(self, phase: str, episode: int, step: int) -> dict[str, np.ndarray]:
        """(reps, participants) answers to one trial per condition (the report's measure)."""
        out = {}
        for condition, trials in self.trials.items():
            at = [i for i, t in enumerate(trials) if (t.phase, t.episode, t.step) == (phase, episode, step)]
            if not at:
                raise ValueError(f"condition {condition!r} has no trial {phase} episode {episode} step {step}")
            out[condition] = self.value[condition][:, :, at[0]]
        return out


def simulate_studies(protocol: Protocol, model: FeedbackModel, participants: int, reps: int,
                     rng: np.random.Generator, only: tuple[str, int, int] | None = None) -> SimulatedStudies:
    """`reps` replications of the whole study with `participants` people in each; `only`
    (phase, episode, step) draws the answers to that trial alone."""
    values, touched, trials = {}, {}, {}
    for condition, n in split(participants, tuple(protocol.conditions)).items():
        intended = intended_along(protocol, condition, model)
        drawn = tuple(protocol.trials(condition))
        if only is not None:
            pick = [i for i, t in enumerate(drawn) if (t.phase, t.episode, t.step) == only]
            intended, drawn = intended[pick], tuple(drawn[i] for i in pick)
        people = draw_person(rng, model, size=(reps, n, 1))
        values[condition], touched[condition], _ = respond_many(rng, intended, people, model)
        trials[condition] = drawn
    return SimulatedStudies(trials, values, touched)
