"""Making, saving and loading the real-time learners (Real-time COACH and TAMER) for the robot."""

from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np

from study.agents.realtime_coach import RealtimeCoach, RealtimeCoachConfig
from study.agents.realtime_tamer import RealtimeTamer, RealtimeTamerConfig
from study.checks import settings_from
from study.features import N_FEATURES

__all__ = ["ALGORITHMS", "make_agent", "save_agent", "load_agent"]

ALGORITHMS = ("coach", "tamer")


def make_agent(algorithm: str, rng: np.random.Generator, **config):
    """A fresh learner on the camera features; `config` overrides fields of its settings class."""
    if algorithm == "coach":
        return RealtimeCoach(N_FEATURES, 5, settings_from(RealtimeCoachConfig, config), rng)
    if algorithm == "tamer":
        return RealtimeTamer(N_FEATURES, 5, settings_from(RealtimeTamerConfig, config), rng)
    raise ValueError(f"unknown algorithm {algorithm!r}; known: {', '.join(ALGORITHMS)}")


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
