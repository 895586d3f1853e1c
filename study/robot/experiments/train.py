"""The robot case study: train a learner with a scripted trainer, then score it.

`train(behavior, algorithm, seconds, seed)` runs the behaviour's curriculum
(study.robot.trainers.CURRICULA) in simulated time on a live session (study.live): every
33 ms decision the agent acts, physics and camera advance, the trainer watches the ground
truth and its presses land after a reaction delay; the agent learns from what landed in
the step.
Then `evaluate` (study.robot.scoring) scores the greedy policy on fresh
placements. Everything is seeded from one integer.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from study.checks import settings_from
from study.live import Event, LiveSession
from study.robot.bouts import Lure, setup_bout
from study.robot.learners import agent_config, save_agent
from study.robot.people import person
from study.robot.trainers import (
    BEHAVIORS,
    CURRICULA,
    TARGETS,
    Trainer,
    TrainerConfig,
    target_none,
)
from study.robot.turtlebot import RobotConfig, TurtleBotEnv

__all__ = ["RunSettings", "TrainResult", "settings_changed", "settings_label", "train", "run", "format_train"]

THRESHOLD = 0.5  # success share at or above which a behaviour counts as learned
PAUSE, RESUME = Event("pause"), Event("resume")


@dataclass(frozen=True)
class RunSettings:
    """One training run."""

    behavior: str = "follow"
    """One of push-pull, hide, follow, alternate, cylinder."""
    algorithm: str = "coach"
    """coach or tamer."""
    seconds: float = 120.0
    """Simulated training time, s (the paper: under two minutes per behaviour)."""
    seed: int = 0
    """Seeds the scene, the agent, the trainer and the evaluation."""
    eval_episodes: int = 8
    """Greedy evaluation episodes on fresh placements."""
    curve_every: float = 10.0
    """Width of a learning-curve bin, s."""
    agent: dict = field(default_factory=dict)
    """Overrides of the learner's settings (fields of RealtimeCoachConfig or RealtimeTamerConfig)."""
    trainer: dict = field(default_factory=dict)
    """Overrides of the scripted trainer's settings (fields of TrainerConfig)."""
    robot: dict = field(default_factory=dict)
    """Overrides of the robot's settings (fields of RobotConfig: speeds, command period, features)."""
    reading: str = "paper"
    """For the record: the reading (study.robot.readings) the overrides were built from; the overrides count."""
    pieces: tuple = ()
    """For the record: that reading's pieces, after any --with / --without."""
    person: str = "scripted"
    """Who trains: "scripted" (study.robot.trainers, `trainer` overriding TrainerConfig) or a person profile
    (study.robot.people.PROFILES, `trainer` overriding PersonConfig)."""

    def robot_config(self) -> RobotConfig:
        return settings_from(RobotConfig, self.robot)


@dataclass
class TrainResult:
    settings: RunSettings
    agent: object
    feedback: dict
    curve: list = field(default_factory=list)
    trail: list = field(default_factory=list)
    trainer: Trainer | None = None



def settings_changed(configs: dict) -> str:
    """'coach {"alpha": 0.3}; trainer {...}' for {who: overrides}, or 'none' when all are empty."""
    return "; ".join(f"{who} {json.dumps(c)}" for who, c in configs.items() if c) or "none"


def settings_label(reading: str, names, configs: dict) -> str:
    """'reading authors (greedy, tiles, ...); coach {...}; robot {...}': the reading, then every override."""
    head = f"reading {reading}" + (f" ({', '.join(names)})" if names else "")
    changed = settings_changed(configs)
    return head if changed == "none" else f"{head}; {changed}"


def train(settings: RunSettings, agent=None, env: TurtleBotEnv | None = None, record_trail: bool = False,
          trainer_class=Trainer, progress=None) -> TrainResult:
    """Train an agent on the behaviour's curriculum for settings.seconds of simulated time.

    A LiveSession (study.live) takes the decisions; the scripted trainer watches each
    one, pauses the session between bouts to lay out the scene by hand, and its presses
    reach the session as feedback events. The agent (unless given) and the trainer are
    built with the settings' overrides; `trainer_class(config, rng)` builds the trainer
    (a journalling one for diagnostics); `progress(seconds)` (optional) hears of each
    bout's simulated seconds as it ends."""
    if settings.behavior not in BEHAVIORS:
        raise ValueError(f"unknown behavior {settings.behavior!r}; known: {', '.join(BEHAVIORS)}")
    config = None if agent is not None else agent_config(settings.algorithm, **settings.agent)
    env = env if env is not None else TurtleBotEnv(config=settings.robot_config())
    session = LiveSession(settings.algorithm, settings.seed, config, agent=agent, env=env)
    if settings.person == "scripted":
        trainer = trainer_class(settings_from(TrainerConfig, settings.trainer), session.trainer_rng)
    else:
        trainer = person(settings.person, settings.trainer, session.trainer_rng)
    tend = getattr(trainer, "tend", None)
    phases = CURRICULA[settings.behavior]
    total = sum(p.seconds for p in phases)
    curve, trail = [], []
    bin_right = bin_n = 0
    bin_end = settings.curve_every
    t = reported = 0.0
    landed: list[Event] = []  # presses that landed during the step just run
    for phase in phases:
        phase_end = t + settings.seconds * phase.seconds / total
        target = TARGETS[phase.target] if phase.target != "none" else target_none
        while t < phase_end - 1e-9:
            if progress is not None:
                progress(t - reported)
                reported = t
            session.tick([*landed, PAUSE])  # the bout's last presses land, then the robot stops
            setup_bout(env, phase, session.rng)
            trainer.pause()
            landed = [RESUME]
            bout_end = min(phase_end, t + phase.bout)
            lure = Lure(t) if phase.objects == "lure" else None
            while t < bout_end - 1e-9:
                gt = env.ground_truth()
                frame = session.tick(landed)
                right = trainer.watch(gt, frame.action, t, env.dt, target, motion=env.command)  # what the motors ran
                if right is not None:  # the curve counts only decisions with a right answer
                    bin_right += right
                    bin_n += 1
                t += env.dt
                over = lure is not None and lure.bout_over(env, trainer, t)
                if tend is not None:
                    tend(env, t, settings.behavior)
                landed = [Event("feedback", value, t=when) for when, value in trainer.due(t)]
                if over:
                    break
                if record_trail:
                    trail.append(tuple(env.robot.position))
                if t >= bin_end:
                    curve.append({"t": round(bin_end, 3), "right": bin_right / bin_n if bin_n else None,
                                  "feedback": sum(trainer.counts.values())})
                    bin_end += settings.curve_every
                    bin_right = bin_n = 0
    session.tick([*landed, PAUSE])
    if progress is not None:
        progress(t - reported)
    feedback = {"+1": trainer.counts.get(1.0, 0), "+4": trainer.counts.get(4.0, 0), "-1": trainer.counts.get(-1.0, 0)}
    return TrainResult(settings, session.agent, feedback, curve, trail, trainer)


def run(settings: RunSettings, out: Path | None = None, progress=None) -> dict:
    """Train, evaluate, and (with `out`) save the agent, the result JSON and a trajectory plot."""
    from study.robot import scoring

    t0 = time.perf_counter()
    result = train(settings, progress=progress)
    robot = settings.robot_config()
    score = scoring.evaluate(result.agent, settings.behavior, settings.eval_episodes, seed=settings.seed + 10_000,
                             robot=robot)
    report = {"behavior": settings.behavior, "algorithm": settings.algorithm, "seed": settings.seed,
              "success": score["success"], "learned": score["success"] >= THRESHOLD,
              "feedback": result.feedback, "sim_seconds": settings.seconds,
              "wall_seconds": round(time.perf_counter() - t0, 3),
              "episodes": score["episodes"], "curve": result.curve, "settings": asdict(settings)}
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        save_agent(result.agent, out / "agent.npz")
        (out / "result.json").write_text(json.dumps(report, indent=2))
        scoring.plot_trajectory(result.agent, settings.behavior, out / "trajectory.png", seed=settings.seed + 20_000,
                                robot=robot)
    return report


def format_train(r: dict, changed: str, out: Path | None = None) -> str:
    """Markdown for one `run` result: feedback, success and the learning curve."""
    fb = r["feedback"]
    ok = sum(r["episodes"])
    lines = [f"# robot train: {r['behavior']} with {r['algorithm']} (seed {r['seed']})\n",
             f"- simulated training: {r['sim_seconds']:g} s; wall time {r['wall_seconds']:.2f} s",
             f"- feedback given: +1 x{fb['+1']}, +4 x{fb['+4']}, -1 x{fb['-1']}",
             f"- settings changed: {changed}",
             f"- success: {r['success']:.2f} ({ok}/{len(r['episodes'])} greedy evaluation episodes); "
             f"learned: {'yes' if r['learned'] else 'no'}",
             "\nLearning curve (share of decisions the trainer counted right; presses so far):\n",
             "| t (s) | right | presses |\n|---|---|---|"]
    for c in r["curve"]:
        right = "-" if c["right"] is None else f"{c['right']:.2f}"
        lines.append(f"| {c['t']:g} | {right} | {c['feedback']} |")
    if out is not None:
        lines.append(f"\nSaved {out / 'agent.npz'}, {out / 'result.json'}, {out / 'trajectory.png'}")
    return "\n".join(lines)
