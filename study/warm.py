"""Compile, once, what the studies compile: the cliff world's loop and the robot's camera, features and sampling.

`make` runs `python -m study.warm` when it builds the environment, so that neither the first
`coachlab cliff` nor the first live session spends seconds in the compiler inside its loop
(the machine code is cached on disk: study/jit.py)."""

from __future__ import annotations

from study.cliff.compiled import warm as warm_cliff
from study.robot.experiments.bench import bench


def warm() -> None:
    """Every compiled specialisation, on tiny runs: the cliff's pairs, then a few robot decisions per learner."""
    warm_cliff()
    for algorithm in ("coach", "tamer"):
        bench(steps=5, algorithm=algorithm)


if __name__ == "__main__":
    warm()
