"""The dog study (the paper's "Policy-dependent Feedback" experiment) as validated data.

A protocol is a grid, scripted behaviours (action sequences from the start), a tutorial
and the conditions, each a list of episodes that ends in the same behaviour. The dog
never reacts to feedback: the trials of a condition are fixed in advance, which is what
lets the first step of the final episode reveal policy-dependent feedback.

Episode numbering: the tutorial is episode 0 (phase "tutorial"); training episodes are
1..N (phase "training"); steps count from 0 within an episode.
"""

from __future__ import annotations

import json
from functools import cached_property
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from study.dog.texts import Texts
from study.envs.grid import MOVES, GridLayout

Action = Literal["up", "down", "left", "right"]
Cell = tuple[int, int]

TUTORIAL_EPISODE = 0


class ProtocolError(ValueError):
    """A protocol file that cannot be run as a study; the message says why."""


class Layout(BaseModel):
    model_config = ConfigDict(frozen=True)

    width: int = Field(6, ge=2, le=20)
    height: int = Field(3, ge=1, le=20)
    start: Cell = (1, 0)
    goal: Cell = (5, 0)
    green: list[Cell] = [(2, 0), (3, 0), (4, 0)]

    @model_validator(mode="after")
    def _cells(self) -> Layout:
        self.grid  # bounds are checked by GridLayout
        if self.start == self.goal:
            raise ValueError("start and goal are the same cell")
        if self.start in self.green or self.goal in self.green:
            raise ValueError("the start and the goal cannot be green")
        return self

    @cached_property
    def grid(self) -> GridLayout:
        return GridLayout(name="protocol", width=self.width, height=self.height, start=self.start, goal=self.goal, avoid=tuple(self.green))


class Condition(BaseModel):
    model_config = ConfigDict(frozen=True)

    prior_label: str = Field(description="What the participant is told the dog already is.")
    episodes: list[str] = Field(min_length=1, description="Behaviour names, one per training episode.")
    alternative: Literal["two-sided", "greater", "less"] = Field(
        "two-sided", description="The planned signed-rank test of the measured trial's feedback against 0.")


class Trial(BaseModel):
    """One move of the dog that the participant answers."""

    model_config = ConfigDict(frozen=True)

    phase: Literal["tutorial", "training"]
    episode: int
    step: int
    state: Cell
    action: Action
    next_state: Cell
    enters_green: bool
    reaches_goal: bool


# The paper's slider: responses coded -50..50, "do nothing" at 0. Fixed for every protocol,
# so every study's data are on the same scale.
SLIDER_MIN, SLIDER_MAX = -50, 50
SLIDER_LABELS = {-50: "mild electric shock", -25: "scold", 0: "do nothing", 25: "praise", 50: "treat"}


class Protocol(BaseModel):
    """The whole study a page renders; the default is the paper's."""

    model_config = ConfigDict(frozen=True)

    layout: Layout = Layout()
    behaviours: dict[str, list[Action]] = {
        "bad": ["right"] * 4,
        "good": ["up", "right", "right", "right", "right", "down"],
        "alright": ["left", "up"] + ["right"] * 5 + ["down"],
    }
    examples: list[str] = Field(["bad", "alright", "good"], description="Behaviours shown before training, in order.")
    tutorial: list[Action] = ["up", "right", "down"]
    conditions: dict[str, Condition] = {
        "improving": Condition(prior_label="bad", episodes=["bad", "bad", "alright"], alternative="greater"),
        "steady": Condition(prior_label="alright", episodes=["alright"] * 3),
        "degrading": Condition(prior_label="good", episodes=["good", "good", "alright"], alternative="less"),
    }
    texts: Texts = Texts()

    @model_validator(mode="after")
    def _runnable(self) -> Protocol:
        for name, actions in self.behaviours.items():
            path = self._walk(actions, what=f"behaviour {name!r}")
            if path[-1] != self.layout.goal:
                raise ValueError(f"behaviour {name!r} does not end at the goal {list(self.layout.goal)}")
        self._walk(self.tutorial, what="the tutorial")
        if "good" in self.behaviours and not self.layout.grid.is_shortest_safe_path(self._walk(self.behaviours["good"], what="good")):
            raise ValueError("behaviour 'good' is not a shortest path to the goal that avoids the green cells")
        for name in self.examples:
            if name not in self.behaviours:
                raise ValueError(f"example {name!r} is not a behaviour")
        finals = set()
        for cname, condition in self.conditions.items():
            for episode in condition.episodes:
                if episode not in self.behaviours:
                    raise ValueError(f"condition {cname!r} names unknown behaviour {episode!r}")
            finals.add((len(condition.episodes), tuple(self.behaviours[condition.episodes[-1]])))
        if len(finals) > 1:
            raise ValueError("conditions do not share an identical final episode (same moves, same episode number)")
        if not self.conditions:
            raise ValueError("a protocol needs at least one condition")
        return self

    def _walk(self, actions: list[str], *, what: str) -> list[Cell]:
        cell = self.layout.start
        path = [cell]
        for i, action in enumerate(actions):
            dx, dy = MOVES[action]
            cell = (cell[0] + dx, cell[1] + dy)
            if not self.layout.grid.in_bounds(cell):
                raise ValueError(f"{what} leaves the grid at step {i} ({action} to {list(cell)})")
            path.append(cell)
        return path

    def path(self, behaviour: str) -> list[Cell]:
        """The cells a behaviour visits, the start first."""
        return self._walk(self.behaviours[behaviour], what=f"behaviour {behaviour!r}")

    @property
    def final_episode(self) -> int:
        return len(next(iter(self.conditions.values())).episodes)

    @property
    def prior_labels(self) -> dict[str, str]:
        """Each condition and what its participants are told the dog already is."""
        return {c: k.prior_label for c, k in self.conditions.items()}

    def facts(self) -> dict:
        """What an analysis needs to know of this study (exported as study.json)."""
        final = self.conditions[next(iter(self.conditions))].episodes[-1]
        first = self.trials(next(iter(self.conditions)))
        first = next(t for t in first if (t.phase, t.episode, t.step) == ("training", self.final_episode, 0))
        return {
            "conditions": list(self.conditions),
            "prior_labels": self.prior_labels,
            "alternatives": {c: k.alternative for c, k in self.conditions.items()},
            "final_episode": self.final_episode,
            "measure": {"phase": "training", "episode": self.final_episode, "step": 0,
                        "behaviour": final, "state": list(first.state), "action": first.action},
            "slider": {"min": SLIDER_MIN, "max": SLIDER_MAX, "labels": {str(k): v for k, v in SLIDER_LABELS.items()}},
            "trials": {c: len(self.trials(c)) for c in self.conditions},
        }

    def trials(self, condition: str) -> list[Trial]:
        """Every trial a participant in `condition` answers, tutorial first."""
        episodes = [("tutorial", TUTORIAL_EPISODE, self.tutorial)]
        episodes += [("training", i, self.behaviours[b]) for i, b in enumerate(self.conditions[condition].episodes, start=1)]
        trials = []
        green, goal = set(self.layout.green), self.layout.goal
        for phase, episode, actions in episodes:
            path = self._walk(actions, what=phase)
            for step, action in enumerate(actions):
                nxt = path[step + 1]
                trials.append(Trial(phase=phase, episode=episode, step=step, state=path[step], action=action,
                                    next_state=nxt, enters_green=nxt in green, reaches_goal=nxt == goal))
        return trials


def load_protocol(path: Path | str | None, model: type[BaseModel] = Protocol):
    """The protocol in a JSON file, or the paper's when `path` is None; `model` is its
    class (the robot study's: study.robot_study.protocol.RobotProtocol)."""
    if path is None:
        return model()
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise ProtocolError(f"cannot read protocol {path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise ProtocolError(f"protocol {path} is not JSON: {exc.msg} at line {exc.lineno}") from None
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        msg = first["msg"].removeprefix("Value error, ")
        raise ProtocolError(f"protocol {path}: {where + ': ' if where else ''}{msg}") from None
