"""Person-like robot trainers: what a visitor to /live/ sees, and how they press.

The scripted trainer (study.robot.trainers) was tuned beside the learner and reads the
robot's own commands. A `Person` sees only what the page shows: the robot's pose and
the objects (and so what the camera faces), never the sampled action or the policy.
From the poses it judges the robot's *motion* over a short window (a person sees a turn
or an approach, not a 33 ms decision), and it presses the way people do:

- each press lands one reaction time after the moment judged, drawn per press from the
  paper's 0.2-0.8 s (Knox's thesis, which the paper cites);
- it reacts when the motion it sees changes (an onset) and again while it lasts (a
  reminder), at a person's pace: a press that would come sooner than `min_gap` after
  the last is not made (people manage about two deliberate presses a second);
- its balance of +1 and -1 is the profile's: people give more reward than punishment
  (Thomaz and Breazeal 2008, "Teachable robots"; the person-like trainer of issue 28
  pressed +1 more often than -1), so most profiles are reward-heavy, and one mostly punishes;
- diminishing returns, as the paper's trainer used them: the chance of a +1 for a right
  motion falls as the robot's recent motion in that situation is right more often;
- mistakes and lapses: a share of presses with the wrong sign, a share for the wrong
  moment (a longer, late reaction), and moments of inattention in which it judges nothing;
- its hands: between bouts it shows the robot the ball (study.robot.bouts, as the
  scripted trainer does), leads with it for lure training, and after a success (the
  robot at the ball in follow, hidden for a while in hide) moves the ball somewhere
  new in view while the robot runs (`tend`), as the page's drag does.

`PROFILES` names the documented profiles (`coachlab robot table --trainer PROFILE`);
each states its source or reason in `PROFILE_NOTES`.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass, replace

import numpy as np

from study.checks import check_flag, check_pair, check_range
from study.robot import scenes
from study.robot.trainers import DITHER
from study.robot.turtlebot import BACKWARD, FORWARD, NOTHING, ROTATE_CCW, ROTATE_CW

__all__ = ["PersonConfig", "Person", "PROFILES", "PROFILE_NOTES", "TRAINERS", "seen_motion"]

TURNING = 0.2     # rad/s of net turning over the window that reads as a turn (full speed is 0.5)
DRIVING = 0.04    # m/s of net travel along the heading that reads as driving (full speed 0.1-0.2)
ACTIVE = 0.3      # mean speed (|v| / 0.2 m/s + |w| / 0.5 rad/s) above which a robot going nowhere is shaking


def seen_motion(poses) -> int | None:
    """The motion a person reads from (t, x, y, heading) poses over a window: the action that makes it,
    DITHER (busy but going nowhere), or None (too short a window to say).

    Net turning and net travel along the heading over the window decide; if neither is clear, a robot
    whose pose still changes from moment to moment (mean speed above ACTIVE of full speed) is shaking."""
    if len(poses) < 3 or poses[-1][0] - poses[0][0] < 1e-6:
        return None
    t0, x0, y0, h0 = poses[0]
    t1, x1, y1, h1 = poses[-1]
    span = t1 - t0
    w = ((h1 - h0 + math.pi) % (2 * math.pi) - math.pi) / span
    v = ((x1 - x0) * math.cos(h0) + (y1 - y0) * math.sin(h0)) / span
    if abs(w) >= TURNING and abs(w) / 0.5 >= abs(v) / 0.2:
        return ROTATE_CCW if w > 0 else ROTATE_CW
    if abs(v) >= DRIVING:
        return FORWARD if v > 0 else BACKWARD
    busy = 0.0
    for (_, xa, ya, ha), (_, xb, yb, hb) in zip(poses, list(poses)[1:]):
        busy += math.hypot(xb - xa, yb - ya) / 0.2 + abs((hb - ha + math.pi) % (2 * math.pi) - math.pi) / 0.5
    return DITHER if busy / span > ACTIVE else NOTHING


@dataclass(frozen=True)
class PersonConfig:
    """How one kind of person trains the robot (the profiles in PROFILES set these)."""

    delay: tuple[float, float] = (0.2, 0.8)
    """Reaction time per press, s, uniform (the paper's 0.2-0.8 s)."""
    window: float = 0.4
    """Seconds of motion a judgment is made over (the eye's blend of 30 Hz decisions)."""
    min_gap: float = 0.5
    """A press sooner than this after the last one is not made (about two presses a second at most)."""
    p_reward: float = 0.8
    """Chance of a +1 when a right motion starts (before diminishing returns)."""
    p_punish: float = 0.3
    """Chance of a -1 when a wrong motion (or shaking in place where there is a right answer) starts."""
    reminder_seconds: float = 1.5
    """A motion that lasts is judged again about this often (0.7-1.3x at random)."""
    reward_floor: float = 0.15
    """Diminishing returns: the chance of a +1 never falls below p_reward x this."""
    perf_horizon: float = 3.0
    """Seconds of the robot's seen motion the running share of right motion (per situation) spans."""
    wrong_sign: float = 0.05
    """Share of presses made with the wrong sign (a slip of the finger or of judgment)."""
    wrong_moment: float = 0.05
    """Share of presses made for the wrong moment: an extra 0.3-1.0 s of delay."""
    lapse_every: float = 15.0
    """Mean seconds between moments of inattention (0: never)."""
    lapse_seconds: float = 1.0
    """How long a moment of inattention lasts, on average (0.5-1.5x)."""
    moves_ball: bool = True
    """After a success (follow: at the ball for a second; hide: hidden for two) the ball is moved, in view."""

    def __post_init__(self):
        check_pair("delay", self.delay)
        check_range("delay[0]", self.delay[0], 0.0, 10.0)
        check_range("delay[1]", self.delay[1], self.delay[0], 10.0)
        check_range("window", self.window, 0.05, 5.0)
        check_range("min_gap", self.min_gap, 0.0, 60.0)
        for name in ("p_reward", "p_punish", "reward_floor", "wrong_sign", "wrong_moment"):
            check_range(name, getattr(self, name), 0.0, 1.0)
        for name in ("reminder_seconds", "perf_horizon", "lapse_seconds"):
            check_range(name, getattr(self, name), 0.0, 3600.0, above_low=True)
        check_range("lapse_every", self.lapse_every, 0.0, 3600.0)
        check_flag("moves_ball", self.moves_ball)


PROFILES: dict[str, PersonConfig] = {
    "rewarder": PersonConfig(),
    "balanced": PersonConfig(p_reward=0.6, p_punish=0.6),
    "punisher": PersonConfig(p_reward=0.3, p_punish=0.85, reward_floor=0.3),
    "casual": PersonConfig(delay=(0.3, 0.8), min_gap=0.8, p_reward=0.7, p_punish=0.2, reminder_seconds=2.5,
                           wrong_sign=0.1, wrong_moment=0.15, lapse_every=8.0, lapse_seconds=2.0),
}
PROFILE_NOTES: dict[str, str] = {
    "rewarder": "reward-heavy, the common case: people reward more than they punish (Thomaz and Breazeal 2008); "
                "the issue's person-like trainer pressed +1 more often than -1",
    "balanced": "rewards and punishes about equally, as a trainer told to say both does",
    "punisher": "mostly punishes, as the project's scripted trainer did (-1 99 times, +1 37 times on seed 7)",
    "casual": "a first-time visitor: slower reactions and pace, more slips, looks away every few seconds",
}
TRAINERS = ("scripted", *PROFILES)
"""What `--trainer` takes: the scripted trainer (study.robot.trainers) or a person profile."""


class Person:
    """A person-like trainer: `watch` each decision (poses only), `due` returns presses that have landed,
    `tend` moves the ball after a success; the interface of study.robot.trainers.Trainer."""

    def __init__(self, config: PersonConfig = PersonConfig(), rng: np.random.Generator | None = None):
        self.config = config
        self.rng = rng if rng is not None else np.random.default_rng()
        self.queue: list[tuple[float, float]] = []
        self.counts = Counter()
        self.poses: deque = deque()
        self.perf: dict = {}
        self.last_press = -math.inf
        self.seen, self.last_look, self.look_factor = None, -math.inf, 1.0
        self.lapse_until = -math.inf
        self.success_since = None
        self.behavior = None

    # ------------------------------------------------------------------ presses
    def press(self, t: float, value: float) -> None:
        """Schedule a press landing at t (reaction included)."""
        self.last_press = t
        self.queue.append((t, value))
        self.queue.sort()

    def react(self, t_event: float, value: float) -> None:
        """Press `value` one reaction time after a moment seen at t_event, slips and pace included."""
        cfg = self.config
        delay = self.rng.uniform(*cfg.delay)
        if self.rng.random() < cfg.wrong_moment:
            delay += self.rng.uniform(0.3, 1.0)
        if abs(value) == 1.0 and self.rng.random() < cfg.wrong_sign:
            value = -value
        t = t_event + delay
        if abs(value) == 1.0 and t < self.last_press + cfg.min_gap:
            return  # too soon after the last press: a person does not manage it
        self.press(t, value)

    def due(self, now: float) -> list[tuple[float, float]]:
        """Presses with time <= now, removed from the queue and counted."""
        out = [p for p in self.queue if p[0] <= now]
        if out:
            self.queue = self.queue[len(out):]
            for _, v in out:
                self.counts[v] += 1
        return out

    def pause(self) -> None:
        """Between bouts: presses still in flight reach a paused robot and are dropped; the eye starts afresh."""
        self.queue.clear()
        self.poses.clear()
        self.seen, self.last_look = None, -math.inf
        self.success_since = None

    # ------------------------------------------------------------------ the eye
    def watch(self, gt: dict, action: int, t_start: float, dt: float, target, motion: int | None = None) -> bool | None:
        """See the scene at t_start (poses and what is in view), judge the motion seen, maybe press.

        `action` and `motion` are not looked at for the presses (a person does not see them); the return
        value, whether the decision was right (None: no right answer), is the experimenter's learning curve."""
        cfg = self.config
        good, bad = target(gt)
        right = (action in good) if good else None
        self.poses.append((t_start, *gt["robot"]))
        while self.poses and self.poses[0][0] < t_start - cfg.window - 1e-9:
            self.poses.popleft()
        if cfg.lapse_every > 0 and t_start >= self.lapse_until and self.rng.random() < dt / cfg.lapse_every:
            self.lapse_until = t_start + cfg.lapse_seconds * self.rng.uniform(0.5, 1.5)
        if t_start < self.lapse_until:
            return right
        if self.poses[-1][0] - self.poses[0][0] < cfg.window * 0.75:
            return right  # not yet seen enough of this bout to judge a motion
        seen = seen_motion(self.poses)
        if seen is None:
            return right
        key = frozenset(good)
        perf = self.perf.get(key, 0.0)
        if good:
            perf = self.perf[key] = perf + dt / cfg.perf_horizon * (float(seen in good) - perf)
        changed, self.seen = seen != self.seen, seen
        if not changed and t_start < self.last_look + self.look_factor * cfg.reminder_seconds:
            return right
        self.last_look, self.look_factor = t_start, self.rng.uniform(0.7, 1.3)
        moment = t_start - cfg.window / 2  # the middle of the motion seen
        if seen in good:
            if self.rng.random() < cfg.p_reward * max(cfg.reward_floor, 1.0 - perf):
                self.react(moment, 1.0)
        elif (seen in bad or (seen == DITHER and good)) and self.rng.random() < cfg.p_punish:
            self.react(moment, -1.0)
        return right

    # ------------------------------------------------------------------ the hands
    def tend(self, hands, t: float, behavior: str) -> None:
        """While the robot runs: after a success, move the ball somewhere new in view (the page's drag)."""
        if not self.config.moves_ball or behavior not in ("follow", "hide"):
            return
        gt = hands.ground_truth()
        ball = gt["ball"]
        if ball is None or gt["cylinder"] is not None:
            return
        ok = (ball["distance"] < 0.45 and abs(ball["bearing"]) < 0.5) if behavior == "follow" else not ball["visible"]
        if not ok:
            self.success_since = None
            return
        if self.success_since is None:
            self.success_since = t
        if t - self.success_since >= (1.0 if behavior == "follow" else 2.0):
            self.success_since = None
            scenes.place_in_view(hands, self.rng, "ball", (0.9, 1.8) if behavior == "follow" else (1.0, 1.6),
                                 bearing=0.45)
            self.poses.clear()


def person(profile: str, overrides: dict | None = None, rng: np.random.Generator | None = None) -> Person:
    """The named profile's Person, with `overrides` (PersonConfig fields) on top."""
    if profile not in PROFILES:
        raise ValueError(f"unknown trainer profile {profile!r}; known: {', '.join(TRAINERS)}")
    return Person(replace(PROFILES[profile], **(overrides or {})), rng)
