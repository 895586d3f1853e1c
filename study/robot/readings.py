"""The robot case study's readings: the paper's text, the authors' public robot code, and `live`.

`live` is not a reading of the paper's text but the configuration of COACH that people
can teach in a few minutes (issue 28): still COACH, a softmax policy moved along its own
gradient by the presses alone, with six changes (its pieces, below) measured one by one
in docs/results.md.

A reading is a named bundle of settings that exist anyway: fields of RealtimeCoachConfig
("coach"), RealtimeTamerConfig ("tamer") and RobotConfig ("robot"). "paper" changes
nothing (the defaults are the paper's text where it speaks). "authors" is what
`TurtlebotDiscreteTrain` and the code it runs (jmacglashan/feedback_advantage, and the
camera script in jmacglashan/turtlebot) do instead; each difference is one piece, which
can be added to or taken from either reading alone (`pieces`), so that a table can say
which one matters. The scripted trainer is the same in both. What each piece is, with
the line of their code it comes from: docs/robot.md, "Two readings".
"""

from __future__ import annotations

__all__ = ["PIECES", "READINGS", "ABLATED", "pieces", "settings_of", "configs_of"]

PIECES: dict[str, dict] = {
    # GreedyProbPolicy around the ParametricBoltzmann: the most probable action, not a sample
    "greedy": {"coach": {"greedy": True}},
    # TileCodedVision(3) over the camera script's depth scales (study.robot.tiles)
    "tiles": {"robot": {"features": "tiles"}},
    # one FullReplaceParametricControlTrace(0.95) (ConstantSelector(0)), its decay applied
    "trace": {"coach": {"trace": "replacing", "lambdas": (0.95, 0.95)}},
    # CoachActor(..., 6, ...) polls its queue once it holds 6 outcomes: the one 5 steps back
    "delay": {"coach": {"delay": 5}},
    # TurtleChannelsEnv's twists: 0.1 m/s (0.5 rad/s, as here)
    "speed": {"robot": {"forward_speed": 0.1}},
    # PeriodicPublisher(..., 200): the latest command reaches the base every 0.2 s
    "command": {"robot": {"command_period": 0.2}},
    # the trace as coded: the decay is computed and never stored, so nothing decays
    "trace-as-coded": {"coach": {"trace": "replacing", "lambdas": (1.0, 1.0)}},
    # the live reading's changes (study.agents.realtime_coach's docstring says why each):
    # each sampled action held for 30 decisions (1 s), so a person sees the motion the policy chose
    "hold": {"coach": {"hold": 30}},
    # a +1 / -1 spread evenly over the decisions 0.2-0.5 s before it lands
    "window": {"coach": {"credit": "window", "window": (6, 15)}},
    # grad log pi: a press landing on an action drawn from pi moves it by zero in expectation
    "advantage": {"coach": {"update": "policy_gradient"}},
    # each gradient over 1 + |x|^2, so a step of about alpha = 1 per press is stable
    "normalized": {"coach": {"step": "normalized", "alpha": 1.0}},
    # the state-free biases step at a twentieth of the rate, so they cannot outgrow the features' weights
    "bias-step": {"coach": {"bias_step": 0.05}},
    # the fourth round's: the last 200 presses kept, and all stepped again (at 5 % of their step) after each press
    "rehearse": {"coach": {"rehearse": 200, "rehearse_step": 0.05, "rehearse_punish": "bounded"}},
    # tried for live and left out (docs/notebook/robot.md): the held action's whole run is credited ...
    "run": {"coach": {"credit": "run", "window": (9, 45)}},
    # ... a -1 ends the hold at once ...
    "redraw": {"coach": {"redraw": True}},
    # ... and a -1 lowers only the credited action's preference ("not this", issue 28's second round);
    # the third round's: a -1 steps half as far as a +1, and the number an action was drawn with is held, not it
    "not-this": {"coach": {"punish": "preference"}},
    "punish-step": {"coach": {"punish_step": 0.5}},
    "held-noise": {"coach": {"held": "noise"}},
}

READINGS: dict[str, tuple[str, ...]] = {
    "paper": (),
    "authors": ("greedy", "tiles", "trace", "delay", "speed", "command"),
    "live": ("hold", "window", "advantage", "normalized", "bias-step", "rehearse"),
}


ABLATED: dict[str, tuple[str, ...]] = {
    "paper": ("greedy", "tiles", "trace", "delay", "speed", "command", "trace-as-coded"),
    "authors": ("greedy", "tiles", "trace", "delay", "speed", "command", "trace-as-coded"),
    "live": ("hold", "window", "advantage", "normalized", "bias-step", "rehearse", "run", "redraw", "not-this"),
}
"""The pieces an ablation (`robot table --ablation`) takes from or adds to each reading, one at a time: the
paper and the authors' code are compared piece by piece, the live reading by its own switches and those
tried for it and left out in the first two rounds (the third round's, `punish-step` and `held-noise`, were
measured per profile on seeds 0-9 and 200-209: docs/notebook/robot.md)."""


def pieces(reading: str = "paper", with_=(), without=()) -> tuple[str, ...]:
    """The reading's pieces, plus `with_` and minus `without` (ValueError naming what does not fit)."""
    if reading not in READINGS:
        raise ValueError(f"unknown reading {reading!r}; known: {', '.join(READINGS)}")
    out = list(READINGS[reading])
    for name in (*with_, *without):
        if name not in PIECES:
            raise ValueError(f"unknown piece {name!r}; known: {', '.join(PIECES)}")
    for name in without:
        if name not in out:
            raise ValueError(f"piece {name!r} is not part of the {reading} reading")
        out.remove(name)
    for name in with_:
        if name in out:
            raise ValueError(f"piece {name!r} is already part of the {reading} reading")
        out.append(name)
    return tuple(out)


def settings_of(names, overrides: dict | None = None) -> dict[str, dict]:
    """{"coach": {...}, "tamer": {...}, "robot": {...}}: the pieces' settings (a later piece winning),
    then `overrides` ({who: {field: value}}, e.g. a command's --coach-config) on top."""
    out: dict[str, dict] = {"coach": {}, "tamer": {}, "robot": {}}
    for name in names:
        for who, values in PIECES[name].items():
            out[who].update(values)
    for who, values in (overrides or {}).items():
        out[who].update(values)
    return out


def configs_of(reading: str, algorithm: str, agent_overrides: dict | None = None):
    """(the learner's settings object, RobotConfig) under a reading, `agent_overrides` on top of the
    learner's part: what a live session (study.live, server/live/) is built with."""
    from study.checks import settings_from
    from study.robot.learners import agent_config
    from study.robot.turtlebot import RobotConfig

    s = settings_of(pieces(reading), {algorithm: dict(agent_overrides or {})})
    return agent_config(algorithm, **s[algorithm]), settings_from(RobotConfig, s["robot"])
