"""A simulated trainer on a live session in-process, its every move an event: a log that replays.

`coachlab robot train` lets the trainer's hands move the scene directly, which is quick but
leaves no log; `study.live.socket_trainer.drive` goes through a server's socket in real time. `drive`
here does what the socket driver does, in simulated time and without a server: the
behaviour's curriculum in bouts, the session paused between them while the hands lay out
the scene (study.robot.bouts), each hand's move and each press applied to the session
as the event the page would send (feedback without a time of its own, as the server takes
it). The applied outcomes, in order, are the session's log as a server would store it, so
the session replays from its seed (study.live.replay) exactly as a stored one does.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field

from study.live import Event, LiveSession, Outcome
from study.robot.bouts import Lure, setup_bout
from study.robot.trainers import CURRICULA, TARGETS, target_none

__all__ = ["LocalHands", "OfflineRun", "drive"]

PAUSE, RESUME = Event("pause"), Event("resume")


class LocalHands:
    """The session's scene as the trainer's hands reach it: reading goes to the scene, moving
    applies the page's message to the session (and notes the outcome in the log)."""

    def __init__(self, session: LiveSession, log: list[Outcome]):
        self._session, self._log = session, log

    def __getattr__(self, name):  # poses, sizes, ground truth
        return getattr(self._session.env, name)

    def _apply(self, event: Event) -> None:
        self._log.extend(o for o in self._session.apply([event]) if o.status == "applied")

    def place_ball(self, x: float, y: float) -> None:
        self._apply(Event("place_ball", x=float(x), y=float(y)))

    def place_cylinder(self, x: float, y: float) -> None:
        self._apply(Event("place_cylinder", x=float(x), y=float(y)))

    def remove_ball(self) -> None:
        self._apply(Event("remove_ball"))

    def remove_cylinder(self) -> None:
        self._apply(Event("remove_cylinder"))

    def place_robot(self, x: float, y: float, heading: float) -> None:
        """A person cannot set a pose through the page: "reset robot" carries it somewhere free instead."""
        self._apply(Event("reset_robot"))


@dataclass
class OfflineRun:
    session: LiveSession
    log: list[Outcome] = field(default_factory=list)
    """Every applied event's outcome, in order (a press's credit filled in by the decision that closes its step)."""
    actions: list[int] = field(default_factory=list)
    """The action of every decision: the session's action log."""


def drive(session: LiveSession, behavior: str, seconds: float, trainer, hands_rng) -> OfflineRun:
    """Train `behavior` on `session` for `seconds` of the robot's time (see the module docstring).

    `trainer` is a study.robot.trainers.Trainer (or one with its interface); its `watch` gets the
    decision's policy as `probs` when it takes them (study.robot.press_judging.ModelTrainer)."""
    run = OfflineRun(session)
    hands = LocalHands(session, run.log)
    env = session.env
    takes_probs = "probs" in inspect.signature(trainer.watch).parameters
    tend = getattr(trainer, "tend", None)  # a person's hands while the robot runs (study.robot.people)

    def tick(events):
        before = session.step
        frame = session.tick(events)
        run.log.extend(o for o in frame.outcomes if o.status == "applied")
        if session.step > before:
            run.actions.append(frame.action)
        return frame

    phases = CURRICULA[behavior]
    total = sum(p.seconds for p in phases)
    t, phase_end, landed = 0.0, 0.0, []
    for phase in phases:
        phase_end += seconds * phase.seconds / total
        target = TARGETS[phase.target] if phase.target != "none" else target_none
        while t < phase_end - 1e-9 and not session.finished:
            tick([*landed, PAUSE])
            setup_bout(hands, phase, hands_rng)
            trainer.pause()
            landed = [RESUME]
            bout_end = min(phase_end, t + phase.bout)
            lure = Lure(t) if phase.objects == "lure" else None
            while t < bout_end - 1e-9 and not session.finished:
                gt = env.ground_truth()
                frame = tick(landed)
                extra = {"probs": frame.probs} if takes_probs else {}
                trainer.watch(gt, frame.action, t, env.dt, target, motion=env.command, **extra)
                t += env.dt
                over = lure is not None and lure.bout_over(hands, trainer, t)
                if tend is not None:
                    tend(hands, t, behavior)
                landed = [Event("feedback", value) for _, value in trainer.due(t)]
                if over:
                    break
    tick([*landed, PAUSE] if not session.finished else [])
    return run
