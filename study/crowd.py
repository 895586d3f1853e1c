"""What every synthetic crowd shares: the error that stops a whole crowd, a person's questionnaire answers.

A synthetic crowd is simulated participants taking a study through the real HTTP API;
each study's crowd lives in its own home (study.dog.crowd, study.robot_study.crowd).
"""

from __future__ import annotations

import numpy as np


class CrowdError(RuntimeError):
    """The server could not be used at all (unreachable, or not a CoachLab study)."""


def questionnaire_answers(items: tuple[dict, ...], rng: np.random.Generator) -> dict[str, str | int]:
    """A simulated person's answers: a random choice or scale point for each, no free text."""
    answers: dict[str, str | int] = {}
    for item in items:
        if item["kind"] == "choice":
            answers[item["id"]] = item["choices"][int(rng.integers(len(item["choices"])))]
        elif item["kind"] == "scale":
            answers[item["id"]] = int(rng.integers(item["scale_min"], item["scale_max"] + 1))
    return answers
