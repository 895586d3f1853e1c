"""The `paper` and `authors` readings stay bit for bit what they were before the `live` reading existed.

tests/study/robot/golden/readings.json was written by this module (`python
tests/study/robot/test_readings_unchanged.py --write`) on main at 46037a9, before the
`live` reading's settings were added to Real-time COACH: every run's evaluation, press
counts, learning curve and a SHA-256 of the trained weights. The runs cover both
readings, the lure's +4 (the long trace) and TAMER.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

GOLDEN = Path(__file__).with_name("golden") / "readings.json"
RUNS = [("follow", "coach", "paper", 3), ("push-pull", "coach", "authors", 2), ("cylinder", "coach", "paper", 1),
        ("hide", "coach", "authors", 4), ("follow", "tamer", "paper", 0)]
SECONDS = 40.0


def outcome(behavior: str, algorithm: str, reading: str, seed: int) -> dict:
    """One run under a reading, as the golden file stores it."""
    from study.robot import scoring
    from study.robot.experiments.train import RunSettings, train
    from study.robot.readings import pieces, settings_of

    s = settings_of(pieces(reading))
    settings = RunSettings(behavior=behavior, algorithm=algorithm, seed=seed, seconds=SECONDS, agent=s[algorithm],
                           robot=s["robot"], reading=reading)
    result = train(settings)
    score = scoring.evaluate(result.agent, behavior, 4, seed=seed + 10_000, robot=settings.robot_config())
    weights = np.concatenate([result.agent.model.W.ravel(), result.agent.model.theta.ravel()])
    return {"run": [behavior, algorithm, reading, seed], "episodes": score["episodes"], "feedback": result.feedback,
            "curve": result.curve, "weights_sha256": hashlib.sha256(weights.tobytes()).hexdigest()}


@pytest.mark.slow
@pytest.mark.parametrize("run", RUNS, ids=["-".join(map(str, r)) for r in RUNS])
def test_reading_unchanged(run):
    expected = {tuple(g["run"]): g for g in json.loads(GOLDEN.read_text())}[tuple(run)]
    assert outcome(*run) == expected


if __name__ == "__main__" and sys.argv[1:] == ["--write"]:
    GOLDEN.write_text(json.dumps([outcome(*r) for r in RUNS], indent=1) + "\n")
