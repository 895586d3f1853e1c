"""The paper's unlearning scenario: does one small reward for staying make the robot move?

1. Ball alone in view: the trainer rewards staying (do nothing) with many rapid
   presses (it watches every decision and presses as fast as it can, every 0.15 s,
   while the robot stays: a large aggregated signal) and punishes moving; 20 s in
   2.5 s bouts, the robot put back at its spot before each bout.
2. Cylinder alone in view: +1 (single presses) for driving forward, -1 otherwise; 20 s, same bouts.
   Here the trainer says "no" (-1) at most once a second and waits to see whether the
   robot changes: TAMER only acts on a press 0.8 s later, so a trainer pressing -1 at its
   usual rate lands three or four on the same stay before TAMER can react, and the stay
   estimate is punished far below the level the scenario is about.
3. Both in view, robot at its spot: `before` is the greedy action. The robot runs on;
   at the first moment the trainer sees it staying it gives one single +1. One second
   later (past TAMER's 0.8 s credit window) `after` is the greedy action at the spot.
The paper: TAMER then moves forward (the +1 was less than its model expected for
staying), COACH keeps staying (any positive feedback strengthens the rewarded action).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from study.robot.learners import make_agent
from study.robot.trainers import ALL, Trainer, TrainerConfig, only
from study.robot.turtlebot import ACTIONS, FORWARD, NOTHING, RobotConfig, TurtleBotEnv

__all__ = ["unlearning", "ROBOT", "BALL", "CYLINDER"]

ROBOT = (-1.2, 0.0, 0.0)
BALL = (-0.45, 0.25)       # 0.8 m ahead, a little to the left
CYLINDER = (0.35, -0.45)   # 1.6 m ahead, a little to the right


def _stay_target(gt):
    return {NOTHING}, ALL - {NOTHING}


def _forward_target(gt):
    return only(FORWARD)


def _bout(env, agent, trainer, target, seconds, t, rapid: bool = False) -> float:
    """One bout; rapid=True: every decision seen staying earns a press, at most one per 0.15 s."""
    env.place_robot(*ROBOT)
    agent.reset_traces()
    trainer.pause()
    last_event = -1.0
    for _ in range(int(round(seconds / env.dt))):
        a = agent.act(env.features())
        seen = env.motor_action(a)  # what the robot does (the decision, unless its motors lag)
        if not rapid:
            trainer.watch(env.ground_truth(), a, t, env.dt, target, motion=seen)
        elif t - last_event >= trainer.config.min_gap:
            good, bad = target(env.ground_truth())
            if seen in good or (seen in bad and trainer.rng.random() < trainer.config.p_negative * 0.2):
                trainer.react(t, 1.0 if seen in good else -1.0)
                last_event = t
        env.advance(a)
        t += env.dt
        agent.learn(trainer.due(t), t)
    return t


def _greedy_at_spot(env, agent) -> tuple[int, float]:
    """The greedy action at the spot, and how far staying leads the best other action.

    The margin is in the agent's own units: predicted reward for TAMER, preference for COACH.
    """
    env.place_robot(*ROBOT)
    x = env.features()
    values = agent.model.values(x)
    margin = float(values[NOTHING] - np.delete(values, NOTHING).max())
    return int(agent.act(x, greedy=True)), margin


def unlearning(algorithm: str = "tamer", seed: int = 0, stay_seconds: float = 20.0,
               forward_seconds: float = 20.0, agent_config: dict | None = None,
               robot: RobotConfig = RobotConfig()) -> dict:
    """Run the scenario; returns {"algorithm", "seed", "before", "after", "unlearned", "stay_margin", "feedback"}.

    `agent_config` overrides the learner's settings, `robot` the robot's; the scenario's trainer is its own."""
    seeds = np.random.SeedSequence(seed).spawn(2)
    env = TurtleBotEnv(config=robot)
    agent = make_agent(algorithm, np.random.default_rng(seeds[0]), env.n_features, **(agent_config or {}))
    # judge="now": this scenario's results were measured with the trainer's first version
    trainer = Trainer(TrainerConfig(judge="now"), np.random.default_rng(seeds[1]))
    env.reset(seed=seed, options={"robot": ROBOT, "ball": BALL, "cylinder": None})
    t = 0.0
    for _ in range(int(stay_seconds / 2.5)):
        t = _bout(env, agent, trainer, _stay_target, 2.5, t, rapid=True)
    env.remove_ball()
    env.place_cylinder(*CYLINDER)
    trainer.config = replace(trainer.config, negative_gap=1.0)
    for _ in range(int(forward_seconds / 2.5)):
        t = _bout(env, agent, trainer, _forward_target, 2.5, t)
    env.place_ball(*BALL)
    agent.reset_traces()
    trainer.pause()
    before, margin_before = _greedy_at_spot(env, agent)
    given, end = False, None
    for _ in range(int(round(6.0 / env.dt))):
        a = agent.act(env.features())
        if not given and env.motor_action(a) == NOTHING:
            trainer.react(t, 1.0)  # the single reward for staying
            given = True
        env.advance(a)
        t += env.dt
        landed = trainer.due(t)
        agent.learn(landed, t)
        if landed and end is None:
            end = t + 1.0
        if end is not None and t >= end:
            break
        env.place_robot(*ROBOT)  # keep the view the same while waiting
    after, margin_after = _greedy_at_spot(env, agent)
    counts = trainer.counts
    return {"algorithm": algorithm, "seed": seed, "before": ACTIONS[before], "after": ACTIONS[after],
            "unlearned": before == NOTHING and after != NOTHING, "single_reward_given": given,
            "stay_margin": {"before": round(margin_before, 4), "after": round(margin_after, 4)},
            "feedback": {"+1": counts.get(1.0, 0), "-1": counts.get(-1.0, 0)}}


def format_unlearning(r: dict) -> str:
    """One paragraph: did the single +1 for staying make the learner stop staying?"""
    if not r["single_reward_given"]:
        return (f"{r['algorithm']}: with both objects in view the robot chose {r['before']!r} and never stayed, "
                f"so the single +1 for staying was not given")
    m = r["stay_margin"]
    effect = "the reward made staying less preferred" if m["after"] < m["before"] else "the reward strengthened staying"
    units = "predicted reward" if r["algorithm"] == "tamer" else "preference"
    return (f"{r['algorithm']}: with both objects in view the robot chose {r['before']!r}; after one +1 for "
            f"staying it chooses {r['after']!r} -> {'unlearned' if r['unlearned'] else 'kept its behaviour'}\n"
            f"stay leads the best other action by {m['before']:+.4g} before and {m['after']:+.4g} after "
            f"({effect}; {units} units)")
