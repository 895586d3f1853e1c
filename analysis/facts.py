"""The facts of a study that an analysis needs: its conditions, measured trial, slider range and planned tests.

They come from the export's `study.json` (or the same JSON the server keeps in its database),
written from the protocol that was served, so any protocol can be analysed. An export
without it (made before study.json existed) gets facts inferred from its rows: the
conditions seen, the last training episode's first step, the paper's slider range, and
the paper's planned alternatives for conditions of the paper's names (two-sided otherwise).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

ALTERNATIVES = ("two-sided", "greater", "less")
PAPER_ALTERNATIVES = {"improving": "greater", "steady": "two-sided", "degrading": "less"}
"""The paper's planned tests, used only when an export carries no study.json."""
PAPER_SLIDER = (-50.0, 50.0)


class DataError(ValueError):
    """Input that cannot be analysed; the message is one line naming the cause."""


@dataclass(frozen=True)
class StudyFacts:
    """What the analysis takes from the study rather than from the responses."""

    conditions: tuple[str, ...]
    """In the protocol's order (tables and figures follow it)."""
    final_episode: int
    first_step: int = 0
    """The measured trial: this step of the final training episode."""
    slider_min: float = PAPER_SLIDER[0]
    slider_max: float = PAPER_SLIDER[1]
    alternatives: Mapping[str, str] = field(default_factory=dict)
    """The planned signed-rank alternative per condition."""
    source: str = "study.json"

    def alternative(self, condition: str) -> str:
        return self.alternatives.get(condition, "two-sided")


def facts_from(data: Any, source: str = "study.json") -> StudyFacts:
    """Facts from the JSON `Protocol.facts()` writes; anything malformed is a DataError."""
    try:
        conditions = tuple(str(c) for c in data["conditions"])
        measure, slider = data["measure"], data["slider"]
        facts = StudyFacts(conditions=conditions, final_episode=int(measure["episode"]), first_step=int(measure["step"]),
                           slider_min=float(slider["min"]), slider_max=float(slider["max"]),
                           alternatives={str(k): str(v) for k, v in data.get("alternatives", {}).items()}, source=source)
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise DataError(f"{source}: not a study's facts ({type(exc).__name__}: {exc})") from None
    if not conditions or len(set(conditions)) != len(conditions):
        raise DataError(f"{source}: conditions must be a non-empty list of distinct names")
    if not (math.isfinite(facts.slider_min) and math.isfinite(facts.slider_max) and facts.slider_min < facts.slider_max):
        raise DataError(f"{source}: the slider range must run upwards")
    bad = {c: a for c, a in facts.alternatives.items() if a not in ALTERNATIVES or c not in conditions}
    if bad:
        raise DataError(f"{source}: bad alternative {next(iter(bad.items()))} (expected a condition and one of {', '.join(ALTERNATIVES)})")
    return facts


def read_facts(path: str | Path) -> StudyFacts:
    path = Path(path)
    try:
        return facts_from(json.loads(path.read_text(encoding="utf-8")), path.name)
    except FileNotFoundError:
        raise DataError(f"{path}: no such file") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DataError(f"{path.name}: not JSON ({exc})") from None


def infer_facts(rows: list[Mapping[str, Any]], text, integer) -> StudyFacts:
    """Facts from the responses alone (an export without study.json); `text`/`integer` read cells."""
    seen: list[str] = []
    final = None
    for i, row in enumerate(rows):
        condition = text(row.get("condition"))
        if condition and condition not in seen:
            seen.append(condition)
        if text(row.get("phase")) == "training":
            episode = integer(row.get("episode"), "episode", f"row {i + 1}")
            final = episode if final is None else max(final, episode)
    if final is None:
        raise DataError("no training responses to analyse")
    order = [c for c in PAPER_ALTERNATIVES if c in seen] + [c for c in seen if c not in PAPER_ALTERNATIVES]
    return StudyFacts(conditions=tuple(order), final_episode=final,
                      alternatives={c: a for c, a in PAPER_ALTERNATIVES.items() if c in seen},
                      source="inferred from the responses (no study.json)")
