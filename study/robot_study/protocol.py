"""The robot study as data: the behaviour taught, the algorithms compared, the time budgets,
the test and probe sets, and the page's texts.

`coachlab serve --robot-protocol FILE` reads one from JSON (any field may be left out;
study.dog.protocol.load_protocol checks it, with the same one-line errors as the dog study's);
without a file the defaults below run: follow, COACH against TAMER, 3 minutes of
training. Times are simulated seconds, which run only while the robot runs.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from study.robot.turtlebot import DT
from study.robot_study.texts import RobotTexts, fill

__all__ = ["RobotProtocol", "BEHAVIORS", "PRACTICE_LEARNER", "steps", "duration"]

BEHAVIORS = ("follow", "push-pull", "cylinder")
"""What a crowd can teach in a few minutes with the ball (and, for the lure, the cylinder)."""
Algorithm = Literal["coach", "tamer"]
Reading = Literal["paper", "authors", "live"]
"""study.robot.readings: what the training robot is built under."""
PRACTICE_LEARNER = ("coach", {"alpha": 0.0})
"""The practice robot: a COACH policy that never changes (step size 0), so nothing is learnable."""


def steps(seconds: float) -> int:
    """Decisions in `seconds` of simulated time (at least one)."""
    return max(1, math.ceil(seconds / DT - 1e-9))


def duration(seconds: float) -> str:
    """'3 minutes', '1 minute 30 seconds', '45 seconds': a budget in words."""
    whole = round(seconds)
    minutes, rest = divmod(whole, 60)
    parts = [f"{minutes} minute{'s' * (minutes != 1)}"] if minutes else []
    if rest or not parts:
        parts.append(f"{rest} second{'s' * (rest != 1)}")
    return " ".join(parts)


class RobotProtocol(BaseModel):
    """One robot study: see the module docstring."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    behavior: Literal["follow", "push-pull", "cylinder"] = Field("follow", description="What participants teach.")
    algorithms: list[Algorithm] = Field(["coach", "tamer"], min_length=1, description="Assigned at random, balanced.")
    reading: Reading = Field("paper", description="The reading the training robot learns under (study.robot.readings): "
                             "paper, authors, or live (the COACH people can teach in a few minutes; docs/robot.md).")
    credit_indicator: bool = Field(False, description="After each press, show for a moment what the learner credited it "
                                   "to (as /live/ does); off by default: it changes what is being measured.")
    budget_seconds: float = Field(180.0, ge=5, le=3600, description="Training time, simulated s (pauses do not count).")
    practice_seconds: float = Field(30.0, ge=1, le=600, description="The practice on a robot that cannot learn.")
    curve_every: float = Field(15.0, ge=1, le=600, description="The training curve is measured this often, simulated s.")
    probe_episodes: int = Field(4, ge=1, le=32, description="Episodes of the probe set behind each curve point.")
    probe_seed: int = Field(1, ge=0, description="Seeds the probe set's placements (the same for everyone).")
    test_episodes: int = Field(8, ge=1, le=32, description="Episodes of the final test (the offline table's 8).")
    test_seed: int = Field(2, ge=0, description="Seeds the test's placements (the same for everyone).")
    playback_speed: float = Field(2.0, ge=0.5, le=10, description="How fast the page replays the test.")
    texts: RobotTexts = RobotTexts()

    @model_validator(mode="after")
    def _checked(self) -> RobotProtocol:
        if len(set(self.algorithms)) != len(self.algorithms):
            raise ValueError("algorithms repeat")
        if self.probe_seed == self.test_seed:
            raise ValueError("the probe set and the test set need different seeds")
        for alg in self.algorithms:
            if alg not in self.texts.algorithms:
                raise ValueError(f"texts.algorithms has no description of {alg!r} for the debrief")
        if self.behavior not in self.texts.goals:
            raise ValueError(f"texts.goals has no goal for {self.behavior!r}")
        return self

    @property
    def objects(self) -> list[str]:
        """The objects a participant may move: the ball, and for the lure the cylinder too."""
        return ["ball", "cylinder"] if self.behavior == "cylinder" else ["ball"]

    @property
    def budget_step(self) -> int:
        return steps(self.budget_seconds)

    @property
    def practice_step(self) -> int:
        return steps(self.practice_seconds)

    @property
    def curve_steps(self) -> int:
        return steps(self.curve_every)

    def page_texts(self) -> dict:
        """The texts as the page shows them: every placeholder but {algorithm} filled."""
        return fill(self.texts.model_dump(exclude={"goals", "algorithms"}), {
            "goal": self.texts.goals[self.behavior], "budget": duration(self.budget_seconds),
            "practice": duration(self.practice_seconds), "episodes": str(self.test_episodes)})

    def debrief(self, algorithm: str) -> dict:
        """The debrief with the participant's algorithm revealed."""
        return fill(self.page_texts()["debrief"], {"algorithm": self.texts.algorithms[algorithm]})
