"""A live training session: the TurtleBot scene, a real-time learner and their random streams.

One synchronous, seeded object, without asyncio or a database, that the offline training
(study.robot.experiments.train), the web runner (server/live/), `coachlab replay` and the
scripted trainer over the socket all drive. `tick(events)` applies the events in order,
then, unless paused, takes the next decision:

    close the open step:  learner.learn(presses that arrived during it, now)    (train mode)
    x = camera features;  a ~ pi(x)  (the argmax in test mode);  drive a for dt

A press is applied to the decision the trainer was looking at (the open step, numbered
`step`) and the learner reports what it did with it (`Outcome.credit`). Events at the
same step give the same decisions, so a session is its seed, its learner's settings and
its event log (`docs/live.md`). A session may have a time budget (`limit_step`, its last
decision; simulated time runs only while it decides, so pauses do not count): once spent,
the session pauses itself for good and refuses feedback and resuming ("time is up").
Placing and removing objects is checked (inside the walls, clear of the other bodies);
the offline trainer's own hands (study.robot.scenes) work on `session.env` directly, as a
person's between bouts.
"""

from __future__ import annotations

import math
import pickle
import zlib

import numpy as np

from study.agents.feedback import Credit, Press
from study.live.events import FEEDBACK_VALUES, MODES, Event, Frame, Outcome, Refused
from study.robot import scenes
from study.robot.learners import make_agent
from study.robot.turtlebot import RobotConfig, TurtleBotEnv

__all__ = ["LiveSession", "seed_streams"]

WALL = 0.02  # the walls' half thickness, m

def _finite(v) -> bool:
    """A JSON number that is a finite float (not a bool, a string, NaN or an int too large for a float)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def seed_streams(seed: int) -> tuple[np.random.Generator, np.random.Generator, np.random.Generator]:
    """The scene's, the learner's and a scripted trainer's generators, all from one seed."""
    return tuple(np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3))


class LiveSession:
    """A TurtleBot and a learner, one decision per `tick`; see the module docstring."""

    def __init__(self, algorithm: str = "coach", seed: int = 0, agent_config=None, *, agent=None,
                 env: TurtleBotEnv | None = None, limit_step: int | None = None, robot_config: RobotConfig | None = None):
        """`agent_config`: the learner's settings (RealtimeCoachConfig / RealtimeTamerConfig; None: defaults);
        `robot_config`: the robot's (speeds, command period, features; None: defaults; a reading's:
        study.robot.readings.configs_of); `agent` and `env` replace the learner and the scene outright (diagnostics);
        `limit_step`: the session's last decision (a time budget): after it the session pauses itself for good."""
        if limit_step is not None and limit_step < 1:
            raise ValueError("limit_step must be at least 1")
        self.seed = seed
        self.limit_step = limit_step
        self.rng, agent_rng, self.trainer_rng = seed_streams(seed)
        self.env = env if env is not None else TurtleBotEnv(config=robot_config or RobotConfig())
        if agent is None:
            agent = make_agent(algorithm, agent_rng, self.env.observation_space.shape[0], config=agent_config)
        self.agent = agent
        self.algorithm = agent.kind
        self.env.reset(seed=int(self.rng.integers(2**31)))
        self.step = 0
        self.paused = False
        self.mode = "train"
        self.action: int | None = None
        self.probs: tuple[float, ...] = tuple(self.agent.probs(self.env.features()).tolist())
        self.counts = dict.fromkeys(FEEDBACK_VALUES, 0)
        self.version = 0  # bumped whenever the camera image changes
        self._open = False  # a decision awaits its learning step
        self._presses: list[Press] = []
        self._waiting: list[Outcome] = []

    @property
    def t(self) -> float:
        return self.env.time

    @property
    def finished(self) -> bool:
        """The time budget is used up: no more decisions, feedback or resuming."""
        return self.limit_step is not None and self.step >= self.limit_step

    # ----------------------------------------------------------------- driving
    def tick(self, events=()) -> Frame:
        """Apply `events` in order, then (unless paused) take one decision; the frame after it."""
        outcomes = self.apply(events)
        decided = not self.paused
        if decided:
            self._decide()
        return self.frame(outcomes, decided)

    def apply(self, events) -> list[Outcome]:
        """Apply events in order without deciding; each one's Outcome."""
        outcomes = []
        for event in events:
            outcome = Outcome(event, self.step)
            try:
                changed = self._apply(event, outcome)
                outcome.status = "applied" if changed else "ignored"
            except Refused as exc:
                outcome.status, outcome.detail = "refused", str(exc)
            outcomes.append(outcome)
        return outcomes

    def frame(self, outcomes=(), decided: bool = False) -> Frame:
        """The session now; `decided`: a decision was just taken (its action is shown even if the
        session then paused itself at the end of its budget)."""
        e = self.env
        x, y = e.robot.position
        heading = (e.robot.angle + math.pi) % (2 * math.pi) - math.pi
        idle = self.paused and not decided
        return Frame(step=self.step, t=e.time, robot=(x, y, heading),
                     ball=tuple(e.ball.position) if e.ball_present else None,
                     cylinder=tuple(e.cyl_body.position) if e.cylinder_present else None,
                     action=None if idle else self.action,
                     probs=tuple(self.agent.probs(e.features()).tolist()) if idle else self.probs,
                     paused=self.paused, mode=self.mode, outcomes=tuple(outcomes))

    def _decide(self) -> None:
        if self._open:
            self._close()
        x = self.env.features()
        probs = self.agent.probs(x)
        self.probs = tuple(probs.tolist())
        self.action = self.agent.act(x, greedy=True if self.mode == "test" else None, probs=probs)
        self.env.advance(self.action)
        self.step += 1
        self.version += 1
        self._open = self.mode == "train"
        if self.finished:  # the budget's last decision: learn from it as from a pause, and stop
            self._new_bout()
            self.paused = True

    def _close(self) -> None:
        """The open step's learning update, with the presses that arrived during it."""
        credit = self.agent.learn(self._presses, self.env.time)
        for outcome in self._waiting:
            outcome.credit = credit
        self._presses, self._waiting, self._open = [], [], False

    def _new_bout(self) -> None:
        """Pause, mode change: the open step is learned from, then the traces are forgotten."""
        if self._open:
            self._close()
        self.agent.reset_traces(now=self.env.time)

    # ------------------------------------------------------------------ events
    def _apply(self, event: Event, outcome: Outcome) -> bool:
        kind = event.kind
        if kind == "feedback":
            return self._feedback(event, outcome)
        if kind == "pause" or kind == "resume":
            if self.paused == (kind == "pause"):
                return False
            if self.finished:
                raise Refused("time is up")
            if kind == "pause":
                self._new_bout()
                self.env.stop()  # the motors get the stop command at once (matters with a command period)
            self.paused = kind == "pause"
            return True
        if kind == "mode":
            if event.mode not in MODES:
                raise Refused("mode must be train or test")
            if event.mode == self.mode:
                return False
            self._new_bout()
            self.mode = event.mode
            return True
        if kind in ("place_ball", "place_cylinder"):
            self._place(kind.removeprefix("place_"), event.x, event.y)
            return True
        if kind in ("remove_ball", "remove_cylinder"):
            what = kind.removeprefix("remove_")
            if not (self.env.ball_present if what == "ball" else self.env.cylinder_present):
                return False
            self.env.remove_ball() if what == "ball" else self.env.remove_cylinder()
            self.version += 1
            return True
        if kind == "reset_robot":
            outcome.pose = self._reset_robot()
            return True
        raise Refused("unknown message type")

    def _feedback(self, event: Event, outcome: Outcome) -> bool:
        if not _finite(event.value) or float(event.value) not in FEEDBACK_VALUES:
            raise Refused("feedback value must be 1, 4 or -1")
        if self.finished:
            raise Refused("time is up")
        if self.paused:
            raise Refused("session is paused")
        if self.mode == "test":
            raise Refused("learning is off in test mode")
        value = float(event.value)
        self.counts[value] += 1
        if not self._open:  # just started or resumed: no decision to credit yet
            outcome.credit = Credit(value, None, None)
            return True
        self._presses.append(Press(self.env.time if event.t is None else event.t, value))
        self._waiting.append(outcome)
        return True

    def bodies(self, leave_out: str) -> list[tuple[tuple[float, float], float]]:
        """(centre, radius) of the robot and the objects present, but `leave_out`."""
        e = self.env
        out = [] if leave_out == "robot" else [(tuple(e.robot.position), e.ROBOT_RADIUS)]
        if e.ball_present and leave_out != "ball":
            out.append((tuple(e.ball.position), e.BALL_RADIUS))
        if e.cylinder_present and leave_out != "cylinder":
            out.append((tuple(e.cyl_body.position), e.CYL_RADIUS))
        return out

    def _place(self, what: str, x, y) -> None:
        if not (_finite(x) and _finite(y)):
            raise Refused("x and y must be numbers")
        x, y, e = float(x), float(y), self.env
        radius = e.BALL_RADIUS if what == "ball" else e.CYL_RADIUS
        limit = e.ARENA / 2 - WALL - radius
        if abs(x) > limit or abs(y) > limit:
            raise Refused("outside the arena")
        if any(math.dist((x, y), c) < radius + r for c, r in self.bodies(leave_out=what)):
            raise Refused("inside another body")
        (e.place_ball if what == "ball" else e.place_cylinder)(x, y)
        self.version += 1

    def _reset_robot(self) -> tuple[float, float, float]:
        """Carry the robot to a random spot in the middle, clear of the objects (the scene's stream)."""
        e = self.env
        for _ in range(100):
            scenes.random_robot(e, self.rng)
            if all(math.dist(tuple(e.robot.position), c) >= e.ROBOT_RADIUS + r + 0.05
                   for c, r in self.bodies(leave_out="robot")):
                break
        self.version += 1
        return (*e.robot.position, e.robot.angle)

    # ------------------------------------------------------------ snapshots
    def snapshot(self) -> bytes:
        """The whole session (scene, learner, generators, log position) as bytes; `restore` continues it exactly."""
        return zlib.compress(pickle.dumps(self, protocol=pickle.HIGHEST_PROTOCOL), 6)

    @staticmethod
    def restore(blob: bytes) -> "LiveSession":
        """A session from `snapshot` bytes. Pickle: load only snapshots this code wrote."""
        session = pickle.loads(zlib.decompress(blob))
        if not isinstance(session, LiveSession):
            raise ValueError("not a live-session snapshot")
        return session

