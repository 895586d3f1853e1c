"""Making, saving and loading the real-time learners (Real-time COACH and TAMER) for the robot."""

from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np

from study.agents.realtime_coach import RealtimeCoach, RealtimeCoachConfig
from study.agents.realtime_tamer import RealtimeTamer, RealtimeTamerConfig
from study.checks import settings_from
from study.robot.features import N_FEATURES

__all__ = ["ALGORITHMS", "agent_config", "make_agent", "save_agent", "load_agent"]

ALGORITHMS = ("coach", "tamer")
CLASSES = {"coach": (RealtimeCoach, RealtimeCoachConfig), "tamer": (RealtimeTamer, RealtimeTamerConfig)}


def agent_config(algorithm: str, **overrides):
    """The learner's settings (RealtimeCoachConfig or RealtimeTamerConfig) with `overrides` changed."""
    if algorithm not in CLASSES:
        raise ValueError(f"unknown algorithm {algorithm!r}; known: {', '.join(ALGORITHMS)}")
    return settings_from(CLASSES[algorithm][1], overrides)


def make_agent(algorithm: str, rng: np.random.Generator, n_features: int = N_FEATURES, config=None, **overrides):
    """A fresh learner on `n_features` camera features (by default the paper's), with `config` (its
    settings object) or its defaults with `overrides` changed."""
    config = agent_config(algorithm, **overrides) if config is None else config
    cls, config_class = CLASSES[algorithm]
    if not isinstance(config, config_class):
        raise ValueError(f"{algorithm} takes a {config_class.__name__}, not a {type(config).__name__}")
    return cls(n_features, 5, config, rng)


def save_agent(agent, path) -> None:
    """One .npz: the linear model (W, theta) and the agent's kind and config as JSON."""
    meta = json.dumps({"kind": agent.kind, "config": asdict(agent.config)})
    np.savez(path, W=agent.model.W, theta=agent.model.theta, meta=np.array(meta))


def load_agent(path):
    """A saved RealtimeCoach or RealtimeTamer from its .npz."""
    with np.load(path) as data:
        meta = json.loads(str(data["meta"]))
        cls = RealtimeCoach if meta["kind"] == "coach" else RealtimeTamer
        return cls.from_arrays(data["W"], data["theta"], meta["config"])
