"""Scripted robot trainers: a simulated person with a clicker, one per behaviour of the paper.

The trainer watches the ground truth (where the ball and cylinder really are), judges
what the robot is doing and presses +1 / -1 (and +4) the way the paper's trainer did:
- it reacts late: each press lands 0.2..0.8 s (uniform) after the moment it judged, and
  it never presses faster than every 0.15 s;
- what it judges is the robot's visible motion, since a 30 Hz sampled policy is seen as
  a blend, not per step: the commanded motion smoothed over 0.25 s reads as turning
  left or right, driving forward or backward, standing still, or shaking in place
  (judged wrong wherever the situation has a right answer: a person sees a robot that
  jitters, or runs a limit cycle faster than the eye follows, as not doing the right
  thing). It reacts when what it sees changes, and again while a motion lasts: about
  every 2 s while it is right, every 0.5 s while it is wrong, since a person keeps
  saying "no" while the wrong thing goes on (judge="events", the default). The first
  event trainer did not judge dithering and reminded every 2 s either way
  (`dithering="ignored"`, `wrong_reminder_seconds=2.0`; docs/robot.md says why it changed).
  It watches the robot's motion, which is the decision unless the motors lag behind it
  (`RobotConfig.command_period`). The first version looked at random
  moments (about 4 per second) and judged the most frequent action of the last 0.4 s
  (judge="now" / "seen"): about three times as many presses, often landing after the
  robot had already changed what it was doing;
- diminishing returns: the chance of a +1 for a right action falls as the robot's
  recent behaviour in that situation (a running share of right actions over about 3 s
  of it, kept per situation, i.e. per right answer) gets right, which restricts the
  trainer's focus to what still needs tuning; -1 for clearly wrong actions stays
  frequent; actions that are neither are left alone;
- training comes in short bouts: between bouts the trainer pauses the robot, moves the
  ball (and the robot, if it has wandered into a wall) and continues.
A curriculum per behaviour lists its phases: the scene, the bouts, the target.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass

import numpy as np

from study.checks import check_choice, check_pair, check_range
from study.robot.turtlebot import BACKWARD, FORWARD, NOTHING, ROTATE_CCW, ROTATE_CW

__all__ = ["TrainerConfig", "Trainer", "Phase", "CURRICULA", "BEHAVIORS", "TARGETS", "DITHER",
           "target_follow", "target_push_pull", "target_hide", "target_approach_turn"]

BEHAVIORS = ("push-pull", "hide", "follow", "alternate", "cylinder")
ALL = {FORWARD, BACKWARD, ROTATE_CW, ROTATE_CCW, NOTHING}
CENTRED = 0.20   # rad: an object this close to the heading counts as dead ahead
NEAR_BALL = 0.6  # m, centre to centre
FAR_BALL = 0.9


DITHER = -1      # the motion seen when no motion is clear (shaking in place, a fast limit cycle)

MOTION = {FORWARD: (1.0, 0.0), BACKWARD: (-1.0, 0.0), ROTATE_CW: (0.0, -1.0), ROTATE_CCW: (0.0, 1.0),
          NOTHING: (0.0, 0.0)}  # (forward, turn) each action commands, in units of full speed


def _toward(bearing: float) -> int:
    return ROTATE_CCW if bearing > 0 else ROTATE_CW


def _away(bearing: float) -> int:
    return ROTATE_CW if bearing > 0 else ROTATE_CCW


def only(action: int) -> tuple[set, set]:
    """One right action; everything else is wrong (the trainer says so when it sees it)."""
    return {action}, ALL - {action}


def _approach(obj: dict) -> tuple[set, set]:
    """Turn towards an object off to the side, drive at it when it is ahead."""
    b = obj["bearing"]
    return only(_toward(b)) if abs(b) > CENTRED else only(FORWARD)


def target_follow(gt: dict) -> tuple[set, set]:
    """Ball following: go to the ball; at the ball, pushing it on or waiting are both fine."""
    ball = gt["ball"]
    if ball is None:
        return set(), set()
    if ball["distance"] < 0.45 and abs(ball["bearing"]) < 0.5:
        return {FORWARD, NOTHING}, {BACKWARD}
    return _approach(ball)


def target_push_pull(gt: dict) -> tuple[set, set]:
    """Push-pull: go to the ball when it is far, back away when it is near."""
    ball = gt["ball"]
    if ball is None:
        return set(), set()
    if ball["distance"] < NEAR_BALL:
        return only(BACKWARD)
    if ball["distance"] > FAR_BALL or abs(ball["bearing"]) > CENTRED:
        return _approach(ball)
    return set(), set()  # the band in between: anything goes


def target_hide(gt: dict) -> tuple[set, set]:
    """Hide: back away from the ball when near, turn away from it when far, then stay hidden.

    Once the ball is out of sight, turning either way is wrong: turning on spins the ball
    back into view as surely as turning back (the first version punished only turning
    back, and the robots learned to spin; docs/notebook/robot.md)."""
    ball = gt["ball"]
    if ball is None:
        return set(), set()
    if ball["distance"] < 0.7:
        return only(BACKWARD)
    if ball["visible"]:
        return only(_away(ball["bearing"]))
    return {NOTHING}, {FORWARD, ROTATE_CW, ROTATE_CCW}


def target_approach_turn(gt: dict) -> tuple[set, set]:
    """Alternate's part: drive at the object when it is ahead and not yet near; otherwise turn ccw.

    One turning direction: a target that turns right towards a far object on the right
    and left away from a near one dithers at the image edge, where a near object
    sliding out looks like a far one (docs/notebook/robot.md).
    """
    obj = gt["ball"] or gt["cylinder"]
    if obj is None:
        return set(), set()
    near = NEAR_BALL if gt["ball"] else 0.65
    if obj["distance"] >= near and obj["visible"] and abs(obj["bearing"]) <= CENTRED:
        return only(FORWARD)
    return only(ROTATE_CCW)


def target_none(gt: dict) -> tuple[set, set]:
    return set(), set()


TARGETS = {"push-pull": target_push_pull, "hide": target_hide, "follow": target_follow,
           "alternate": target_approach_turn, "cylinder": target_follow}


@dataclass(frozen=True)
class TrainerConfig:
    """How the simulated person gives feedback."""

    delay: tuple[float, float] = (0.2, 0.8)
    """Reaction delay range, s (uniform)."""
    looks_per_second: float = 4.0
    """judge="now" / "seen": how often the trainer judges what the robot does."""
    min_gap: float = 0.15
    """Fastest the trainer presses, s."""
    p_negative: float = 0.8
    """Chance a clearly wrong action seen gets a -1."""
    p_positive_floor: float = 0.15
    """Chance of a +1 for a right action once the behaviour is right (diminishing returns)."""
    improvement_below: float = 0.0
    """A right action in a situation still done right less than this share of the time gets two presses."""
    perf_horizon: float = 3.0
    """Seconds of behaviour behind the trainer's sense of how good the robot already is."""
    clear_share: float = 0.0
    """The trainer judges only when one action makes up at least this share of the window."""
    window: int = 12
    """Decisions (0.4 s) blended into what the trainer sees the robot doing."""
    negative_gap: float = 0.0
    """A -1 for an event within this many seconds of the last -1's event is not given: a person
    who says "no" once and waits to see whether the robot changes (the unlearning scenario)."""
    judge: str = "events"
    """"events" (default): see below. "now": at random looks (`looks_per_second`), the most
    frequent action of the last `window` decisions, judged against the situation at the
    moment of looking; "seen": against the situations in which it was done (a turn that has just
    centred the ball counts as right).
    "events": the trainer sees the robot's motion smoothed over `motion_tau` (turning left
    or right, forward, backward, standing still, or dithering, which it does not judge) and
    presses when what it sees changes, then every ~`reminder_seconds` while it lasts,
    instead of looking at random moments, so presses land while the judged motion still
    goes on. How the three compare: docs/notebook/robot.md."""
    motion_tau: float = 0.25
    """judge="events": seconds over which the trainer's eye smooths the robot's motion."""
    reminder_seconds: float = 2.0
    """judge="events": a lasting right (or neutral) motion is judged again about this often (uniform 0.7-1.3x)."""
    wrong_reminder_seconds: float = 0.5
    """judge="events": a lasting wrong motion (or dithering) is judged again about this often; the first
    event trainer used `reminder_seconds` for both."""
    dithering: str = "wrong"
    """judge="events": no clear motion for `dither_seconds`, where the situation has a right answer, is
    "wrong" (a -1 with p_negative, as for any wrong motion) or "ignored" (never judged: the first event trainer)."""
    dither_seconds: float = 0.5
    """judge="events": how long no motion must be clear before it is dithering; shorter stretches are one
    motion changing into another (or starting from rest), and are not judged."""

    def __post_init__(self):
        check_pair("delay", self.delay)
        check_range("delay[0]", self.delay[0], 0.0, 10.0)
        check_range("delay[1]", self.delay[1], self.delay[0], 10.0)
        check_range("looks_per_second", self.looks_per_second, 0.0, above_low=True)
        check_range("min_gap", self.min_gap, 0.0, 60.0)
        for name in ("p_negative", "p_positive_floor", "improvement_below", "clear_share"):
            check_range(name, getattr(self, name), 0.0, 1.0)
        for name in ("perf_horizon", "motion_tau", "reminder_seconds", "wrong_reminder_seconds", "dither_seconds"):
            check_range(name, getattr(self, name), 0.0, 3600.0, above_low=True)
        check_range("negative_gap", self.negative_gap, 0.0, 3600.0)
        check_range("window", self.window, 1, 3000, integer=True)
        check_choice("judge", self.judge, ("events", "now", "seen"))
        check_choice("dithering", self.dithering, ("wrong", "ignored"))


class Trainer:
    """A scripted person: `watch` each decision, `due` returns presses that have landed."""

    def __init__(self, config: TrainerConfig = TrainerConfig(), rng: np.random.Generator | None = None):
        self.config = config
        self.rng = rng if rng is not None else np.random.default_rng()
        self.queue: list[tuple[float, float]] = []
        self.recent: deque = deque(maxlen=config.window)
        self.situations: deque = deque(maxlen=config.window)  # (good, bad) of each recent decision
        self.perf: dict = {}
        self.last_press = -math.inf
        self.last_negative = -math.inf
        self.counts = Counter()
        self.motion = (0.0, 0.0)   # judge="events": smoothed (forward, turn) in units of full speed
        self.seen_motion = None
        self.last_look, self.look_factor = -math.inf, 1.0
        self.clear_until = None  # judge="events": when a motion was last clear (or the bout began)

    def press(self, t: float, value: float) -> None:
        """Schedule a press landing at time t (already includes the reaction delay)."""
        t = max(t, self.last_press + self.config.min_gap)
        self.last_press = t
        self.queue.append((t, value))
        self.queue.sort()

    def react(self, t_event: float, value: float) -> None:
        """Press `value` one reaction delay after an event seen at t_event."""
        if value < 0:
            if t_event < self.last_negative + self.config.negative_gap:
                return
            self.last_negative = t_event
        self.press(t_event + self.rng.uniform(*self.config.delay), value)

    def watch(self, gt: dict, action: int, t_start: float, dt: float, target, motion: int | None = None) -> bool | None:
        """Judge the decision that just started at t_start; `motion` is what the robot does meanwhile
        (the env's `motor_action`; by default the decision itself).

        Returns whether the decision was right, or None where the situation has no right answer."""
        cfg = self.config
        motion = action if motion is None else motion
        self.recent.append(motion)
        good, bad = target(gt)
        self.situations.append((good, bad))
        right = (action in good) if good else None
        key = frozenset(good)
        perf = self.perf.get(key, 0.0)
        if good:
            perf = self.perf[key] = perf + dt / cfg.perf_horizon * (float(motion in good) - perf)
        if cfg.judge == "events":
            seen = self._visible_motion(motion, t_start, dt, good, bad)
            if seen is None:
                return right
        else:
            if self.rng.random() >= cfg.looks_per_second * dt:
                return right
            seen, n = Counter(self.recent).most_common(1)[0]
            if n < cfg.clear_share * len(self.recent):
                return right  # no clear motion to judge: the robot is dithering
            if cfg.judge == "seen":
                good, bad = self._judged(seen)
        if seen in good:
            if self.rng.random() < max(cfg.p_positive_floor, 1.0 - perf):
                self.react(t_start, 1.0)
                if perf < cfg.improvement_below:  # differential feedback: a new right thing gets two
                    self.press(self.last_press, 1.0)
        elif self._wrong(seen, good, bad) and self.rng.random() < cfg.p_negative:
            self.react(t_start, -1.0)
        return right

    @staticmethod
    def _wrong(seen: int, good: set, bad: set) -> bool:
        return seen in bad or (seen == DITHER and bool(good))

    def _visible_motion(self, action: int, t: float, dt: float, good: set, bad: set) -> int | None:
        """judge="events": the motion to judge now (as the action that makes it, or DITHER), or None.

        None while a motion already judged simply goes on (until its next reminder, sooner
        if it is wrong), and while the robot dithers if dithering is ignored."""
        cfg = self.config
        k = min(1.0, dt / cfg.motion_tau)
        dv, dw = MOTION[action]
        v, w = self.motion
        v, w = v + k * (dv - v), w + k * (dw - w)
        self.motion = (v, w)
        if self.clear_until is None:  # the bout's first decision
            self.clear_until = t
        if abs(w) > 0.4 and abs(w) >= abs(v):
            seen = ROTATE_CCW if w > 0 else ROTATE_CW
        elif abs(v) > 0.4:
            seen = FORWARD if v > 0 else BACKWARD
        elif self.recent.count(NOTHING) >= 0.5 * len(self.recent):
            seen = NOTHING
        else:  # shaking in place, or alternating faster than the eye's smoothing
            seen = DITHER if cfg.dithering == "wrong" and t - self.clear_until >= cfg.dither_seconds else None
        if seen not in (DITHER, None):
            self.clear_until = t
        changed, self.seen_motion = seen != self.seen_motion, seen
        if seen is None:
            return None
        gap = cfg.wrong_reminder_seconds if self._wrong(seen, good, bad) else cfg.reminder_seconds
        if not changed and t < self.last_look + self.look_factor * gap:
            return None
        self.last_look, self.look_factor = t, self.rng.uniform(0.7, 1.3)
        return seen

    def _judged(self, seen: int) -> tuple[set, set]:
        """Right / wrong for the seen action, by the situations in which it was done (majority)."""
        done_in = [gb for a, gb in zip(reversed(self.recent), reversed(self.situations)) if a == seen]
        right = sum(seen in g for g, _ in done_in)
        wrong = sum(seen in b for _, b in done_in)
        half = len(done_in) / 2
        return ({seen} if right > half else set()), ({seen} if wrong > half else set())

    def due(self, now: float) -> list[tuple[float, float]]:
        """Presses with time <= now, removed from the queue and counted."""
        out = [p for p in self.queue if p[0] <= now]
        if out:
            self.queue = self.queue[len(out):]
            for _, v in out:
                self.counts[v] += 1
        return out

    def pause(self) -> None:
        """Between bouts: presses still in flight reach a paused robot and are dropped."""
        self.queue.clear()
        self.recent.clear()
        self.situations.clear()
        self.motion, self.seen_motion = (0.0, 0.0), None
        self.last_look, self.look_factor = -math.inf, 1.0
        self.clear_until = None


@dataclass(frozen=True)
class Phase:
    """A stretch of training: which objects are out, how long, bouts of what length, the target."""

    objects: str          # "ball", "cylinder", "both" or "lure"
    seconds: float        # share of the training time (fractions are scaled to --seconds)
    bout: float           # seconds per bout (the scene is rearranged between bouts)
    target: str           # key of TARGETS, or "none"
    near_starts: float = 0.0  # share of bouts that start with the object close


CURRICULA: dict[str, tuple[Phase, ...]] = {
    "push-pull": (Phase("ball", 1.0, 12.0, "push-pull", near_starts=0.4),),
    "hide": (Phase("ball", 1.0, 10.0, "hide", near_starts=0.4),),
    "follow": (Phase("ball", 1.0, 8.0, "follow"),),
    # compositional: ball alone, then the cylinder alone; tested with both present
    "alternate": (Phase("ball", 0.5, 12.0, "alternate", near_starts=0.3),
                  Phase("cylinder", 0.5, 12.0, "alternate", near_starts=0.3)),
    # lure training: ball following first, then the ball leads the robot to the cylinder
    # (still rewarding following the lure) and +4 on arrival
    "cylinder": (Phase("ball", 0.55, 12.0, "follow"),
                 Phase("lure", 0.45, 15.0, "follow")),
}
