"""What every synthetic crowd shares: the error that stops a whole crowd, a person's questionnaire answers.

A synthetic crowd is simulated participants taking a study through the real HTTP API;
each study's crowd lives in its own home (study.dog.crowd, study.robot_study.crowd).
"""

from __future__ import annotations

import httpx
import numpy as np


class CrowdError(RuntimeError):
    """The server could not be used at all (unreachable, or not a CoachLab study)."""


DEFAULT_PATHS = {"dog": ("/api/study", "/api/participants/eligibility", "/api/participants"),
                 "robot": ("/api/robot-study", "/api/participants/eligibility", "/api/robot-study/participants")}
"""The default studies' page, eligibility and registration URLs (their slugs are their kinds' names)."""


def study_paths(kind: str, slug: str | None = None) -> tuple[str, str, str]:
    """A study's page, eligibility and registration URLs: the default study's of the kind when `slug` is None
    or the kind's name, else the study's own (/api/studies/{slug}...)."""
    if slug is None or slug == kind:
        return DEFAULT_PATHS[kind]
    return f"/api/studies/{slug}", f"/api/studies/{slug}/eligibility", f"/api/studies/{slug}/participants"


def study_kind(url: str, slug: str) -> str:
    """The kind of the server's study `slug` (GET /api/studies/{slug}); CrowdError if it has none or is unreachable."""
    if slug in DEFAULT_PATHS:
        return slug
    try:
        reply = httpx.get(f"{url}/api/studies/{slug}", timeout=30)
    except httpx.TransportError as exc:
        raise CrowdError(f"cannot reach {url}: {exc or type(exc).__name__}") from None
    if reply.status_code != 200:
        detail = reply.json().get("detail") if reply.headers.get("content-type", "").startswith("application/json") else ""
        raise CrowdError(f"{url}/api/studies/{slug} answered HTTP {reply.status_code}: {detail}")
    return reply.json()["kind"]


def questionnaire_answers(items: tuple[dict, ...], rng: np.random.Generator) -> dict[str, str | int]:
    """A simulated person's answers: a random choice or scale point for each, no free text."""
    answers: dict[str, str | int] = {}
    for item in items:
        if item["kind"] == "choice":
            answers[item["id"]] = item["choices"][int(rng.integers(len(item["choices"])))]
        elif item["kind"] == "scale":
            answers[item["id"]] = int(rng.integers(item["scale_min"], item["scale_max"] + 1))
    return answers
