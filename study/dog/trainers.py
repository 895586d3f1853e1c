"""Simulated participants of the dog study: how a person might set the slider.

Two feedback models, both judging a move by its task quality (the optimal
advantage A*(s, a) = -1 + V*(s') - V*(s), minus a penalty for entering green,
plus a bonus for an optimal move and for reaching the goal):

- policy-independent: feedback = task_weight * quality(move). The same move gets
  the same distribution in every condition.
- policy-dependent (the paper's advantage view): the person also rewards
  improvement over what they believe the dog does, its current policy. The
  belief is what the dog did from that cell before (the prior label's example,
  then each training episode); a cell never seen gets the mean quality seen so
  far. Feedback = task_weight * q + improvement_weight * (q - expected q).
  Reading: A^pi(s, a) = Q(s, a) - Q(s, pi(s)) with the person's Q taken as the
  task quality, so "alright" after "bad" (left instead of walking into green)
  is praised, after "good" (left instead of up) scolded, and after "alright"
  left at the task baseline, which is mildly negative (the move goes away from
  the goal).

Both add human-like noise: a gain and a bias per person, noise per answer, a
per-person rate of untouched sliders (0, "do nothing"), occasional lapses,
snapping to the labelled points for some people, and whole-number answers.
Everything is a function of its inputs and an injected Generator; `SimulatedParticipant` holds
the one piece of state, the belief, for a person answering trial after trial.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache
from types import MappingProxyType
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from study.envs.grid import GridLayout

Cell = tuple[int, int]
TRAINERS = ("policy-dependent", "policy-independent")
SNAP_POINTS = (-50.0, -25.0, 25.0, 50.0)
"""Labelled slider points people snap to; 0 is reached by not touching the slider."""


@dataclass(frozen=True)
class FeedbackModel:
    """Parameters of a simulated participant population (defaults: policy-dependent)."""

    kind: str = "policy-dependent"
    """"policy-dependent" or "policy-independent"."""
    green_penalty: float = 10.0
    """Quality lost for entering a green cell (in steps of path length)."""
    optimal_bonus: float = 1.0
    """Quality added for a move on a shortest green-free path."""
    goal_bonus: float = 2.0
    """Quality added for reaching the goal."""
    task_weight: float = 8.0
    """Slider units per unit of quality."""
    improvement_weight: float = 3.5
    """Slider units per unit of improvement over the believed policy (0 = policy-independent)."""
    gain_sigma: float = 0.45
    """Per-person multiplicative gain, lognormal(0, gain_sigma)."""
    bias_sd: float = 6.0
    """Per-person additive bias."""
    noise_sd: float = 15.0
    """Per-answer noise before snapping and clipping."""
    zero_rate: float = 0.08
    """Mean per-person rate of leaving the slider at 0 (Beta-distributed across people)."""
    lapse_rate: float = 0.03
    """Answers drawn uniformly on [-50, 50] (inattention)."""
    snapper_share: float = 0.5
    """Share of people who snap to the labelled points when close."""
    snap_window: float = 5.0
    """How close (slider units) an answer must be to a labelled point to snap."""
    median_ms: float = 1800.0
    """Median answer time; lognormal with sigma 0.5."""


def model_for(kind: str, **overrides: Any) -> FeedbackModel:
    """The default model of a kind; policy-independent has no improvement term."""
    if kind not in TRAINERS:
        raise ValueError(f"trainer must be one of {', '.join(TRAINERS)}, not {kind!r}")
    base = FeedbackModel(kind=kind)
    if kind == "policy-independent":
        base = replace(base, improvement_weight=0.0)
    return replace(base, **overrides)


@dataclass(frozen=True)
class Move:
    """One move the participant watches (the fields of an API trial)."""

    state: Cell
    next_state: Cell
    enters_green: bool
    reaches_goal: bool

    @classmethod
    def from_trial(cls, trial: Mapping[str, Any]) -> Move:
        return cls(tuple(trial["state"]), tuple(trial["next_state"]),
                   bool(trial["enters_green"]), bool(trial["reaches_goal"]))


def moves_along(path: Sequence[Sequence[int]], layout: GridLayout) -> list[Move]:
    """The moves of a path of cells (as /api/study lists the example behaviours)."""
    cells = [tuple(c) for c in path]
    green = set(layout.avoid)
    return [Move(a, b, b in green, b == layout.goal) for a, b in zip(cells, cells[1:])]


@lru_cache(maxsize=32)
def task_values(layout: GridLayout) -> Mapping[Cell, float]:
    """V*(cell) = -(steps to the goal without entering green); a green cell is worth
    leaving it by its best neighbour."""
    dist = layout.safe_distances()
    values = {c: -float(d) for c, d in dist.items()}
    for cell in layout.avoid:
        exits = [values[(cell[0] + dx, cell[1] + dy)] for dx, dy in ((0, 1), (0, -1), (1, 0), (-1, 0))
                 if (cell[0] + dx, cell[1] + dy) in values]
        values[cell] = (max(exits) - 1.0) if exits else -float(layout.width * layout.height)
    return MappingProxyType(values)


def quality(move: Move, layout: GridLayout, model: FeedbackModel) -> float:
    """The policy-independent worth of a move; 0 for a cell outside the known grid."""
    values = task_values(layout)
    if move.state not in values or move.next_state not in values:
        return 0.0
    advantage = -1.0 + values[move.next_state] - values[move.state]
    q = advantage - (model.green_penalty if move.enters_green else 0.0)
    if abs(advantage) < 1e-9 and not move.enters_green:
        q += model.optimal_bonus
    if move.reaches_goal:
        q += model.goal_bonus
    return q


@dataclass(frozen=True)
class Belief:
    """What the participant thinks the dog does: expected quality of its move per cell."""

    expected: tuple[tuple[Cell, float], ...] = ()

    def expect(self, cell: Cell) -> float:
        table = dict(self.expected)
        if cell in table:
            return table[cell]
        return float(np.mean(list(table.values()))) if table else 0.0

    def remember(self, move: Move, layout: GridLayout, model: FeedbackModel) -> Belief:
        table = dict(self.expected)
        table[move.state] = quality(move, layout, model)
        return Belief(tuple(sorted(table.items())))


def prior_belief(example: Sequence[Sequence[int]], layout: GridLayout, model: FeedbackModel) -> Belief:
    """The belief after watching the example of the label the participant was told."""
    belief = Belief()
    for move in moves_along(example, layout):
        belief = belief.remember(move, layout, model)
    return belief


def feedback_mean(q: float | np.ndarray, expected: float | np.ndarray, model: FeedbackModel) -> float | np.ndarray:
    """task_weight * q + improvement_weight * (q - expected): what the model means to give."""
    return model.task_weight * q + model.improvement_weight * (q - expected)


def intended_feedback(move: Move, belief: Belief, layout: GridLayout, model: FeedbackModel) -> float:
    """The noise-free slider value the model means to give for `move`."""
    return feedback_mean(quality(move, layout, model), belief.expect(move.state), model)


@dataclass(frozen=True)
class Person:
    """Traits of one simulated participant, drawn once (arrays of traits for a batch)."""

    gain: float | np.ndarray
    bias: float | np.ndarray
    zero_rate: float | np.ndarray
    snaps: bool | np.ndarray


def draw_person(rng: np.random.Generator, model: FeedbackModel, size: int | tuple[int, ...] | None = None) -> Person:
    """One participant's traits (`size` None), or arrays of `size` people's. The zero rate
    is Beta with mean `model.zero_rate` and concentration 8, so some people leave the
    slider alone often and most rarely."""
    concentration = 8.0
    a = max(model.zero_rate * concentration, 1e-6)
    b = max((1.0 - model.zero_rate) * concentration, 1e-6)
    gain = rng.lognormal(0.0, model.gain_sigma, size)
    bias = rng.normal(0.0, model.bias_sd, size)
    zero = rng.beta(a, b, size) if model.zero_rate > 0 else np.zeros(size)
    snaps = rng.random(size) < model.snapper_share
    if size is None:
        return Person(gain=float(gain), bias=float(bias), zero_rate=float(zero), snaps=bool(snaps))
    return Person(gain=gain, bias=bias, zero_rate=zero, snaps=snaps)


@dataclass(frozen=True)
class Answer:
    """What the page would send: the value, whether the slider moved, the time taken."""

    value: float
    touched: bool
    client_ms: float


def respond_many(rng: np.random.Generator, intended: np.ndarray, person: Person,
                 model: FeedbackModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Slider answers (value, touched, client_ms) to an array of intended values, the
    person's traits broadcast against it: noise, zeros, lapses, snapping, clipping.

        raw   = gain * intended + bias + N(0, noise_sd^2)   (uniform on [-50, 50] for a lapse)
        value = clip(round(raw), -50, 50), moved to a labelled point within snap_window
                for a snapper, and 0 (untouched) with the person's zero rate.
    """
    intended = np.asarray(intended, dtype=float)
    shape = np.broadcast_shapes(intended.shape, np.shape(person.gain))
    client_ms = rng.lognormal(math.log(model.median_ms), 0.5, shape)
    untouched = rng.random(shape) < person.zero_rate
    lapse = rng.random(shape) < model.lapse_rate
    raw = np.array(person.gain * intended + person.bias + rng.normal(0.0, model.noise_sd, shape))
    raw[lapse] = rng.uniform(-50.0, 50.0, int(lapse.sum()))
    value = np.clip(np.round(raw), -50.0, 50.0)
    nearest = np.full(shape, np.inf)
    for point in SNAP_POINTS:  # the first of two equally near points wins, as min() does
        nearest = np.where(np.abs(point - value) < np.abs(nearest - value), point, nearest)
    value = np.where(np.asarray(person.snaps) & (np.abs(nearest - value) <= model.snap_window), nearest, value)
    value[untouched] = 0.0  # np.where gives an array, 0-d for one answer
    return value + 0.0, ~untouched, client_ms


def respond(rng: np.random.Generator, intended: float, person: Person, model: FeedbackModel) -> Answer:
    """One slider answer to one intended value (`respond_many` for a single answer)."""
    value, touched, client_ms = respond_many(rng, np.asarray(intended, dtype=float), person, model)
    return Answer(float(value), bool(touched), float(client_ms))


def judged_moves(moves: Sequence[Move], training: Sequence[bool], example: Sequence[Sequence[int]],
                 layout: GridLayout, model: FeedbackModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per move, in order: its quality q, the quality the person expects there (the
    belief before the move) and the task reward of the cell it enters. A belief starts
    from the told label's `example` and learns from the `training` moves only, as
    `SimulatedParticipant` does; `feedback_mean(q, expected)` is the intended feedback."""
    belief = prior_belief(example, layout, model)
    q, expected, reward = [], [], []
    for move, learns in zip(moves, training, strict=True):
        q.append(quality(move, layout, model))
        expected.append(belief.expect(move.state))
        reward.append(float(layout.state_reward[layout.index(move.next_state)]) if layout.in_bounds(move.next_state) else 0.0)
        if learns:
            belief = belief.remember(move, layout, model)
    return np.asarray(q), np.asarray(expected), np.asarray(reward)


class SimulatedParticipant:
    """One simulated person part-way through the study: traits drawn once, and a belief
    about the dog that each training move updates.

    The one place that turns a trial into an answer, shared by `simulate_participant`
    and the HTTP crowd (server/crowd.py), so both give the same answers for the same
    Generator. Tutorial moves (phase "tutorial") are judged by the same model but teach
    nothing about the dog, so they leave the belief alone.
    """

    def __init__(self, rng: np.random.Generator, example: Sequence[Sequence[int]],
                 layout: GridLayout, model: FeedbackModel):
        self.rng, self.layout, self.model = rng, layout, model
        self.person = draw_person(rng, model)
        self.belief = prior_belief(example, layout, model)

    def answer(self, trial: Mapping[str, Any]) -> Answer:
        move = Move.from_trial(trial)
        answer = respond(self.rng, intended_feedback(move, self.belief, self.layout, self.model),
                         self.person, self.model)
        if trial.get("phase", "training") == "training":
            self.belief = self.belief.remember(move, self.layout, self.model)
        return answer


def simulate_participant(
    rng: np.random.Generator,
    trials: Iterable[Mapping[str, Any]],
    example: Sequence[Sequence[int]],
    layout: GridLayout,
    model: FeedbackModel,
) -> list[Answer]:
    """Answers to every trial in order, without a server (see `SimulatedParticipant`)."""
    participant = SimulatedParticipant(rng, example, layout, model)
    return [participant.answer(trial) for trial in trials]
