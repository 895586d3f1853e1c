"""Factories for exported dog-study rows: the measured trial plus distractor trials."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

COLUMNS = ["participant_id", "platform", "condition", "prior_label", "phase", "episode", "step", "value", "touched"]
PRIOR = {"improving": "bad", "steady": "alright", "degrading": "good"}
SEED_STUDY = {  # what `Protocol().facts()` writes for the paper's study (study.json)
    "conditions": ["improving", "steady", "degrading"], "final_episode": 3,
    "alternatives": {"improving": "greater", "steady": "two-sided", "degrading": "less"},
    "measure": {"phase": "training", "episode": 3, "step": 0},
    "slider": {"min": -50, "max": 50},
}


def response_rows(values: dict[str, list[float]], *, distractor: float = 7.0) -> list[dict]:
    """One participant per value; each also answers the tutorial and episode 3 step 1
    (with `distractor`, which a correct filter never sees) and the measured trial."""
    rows = []
    for condition, vals in values.items():
        for i, v in enumerate(vals):
            pid = f"{condition[:3]}-{i}"
            base = {"participant_id": pid, "platform": "direct", "condition": condition,
                    "prior_label": PRIOR.get(condition, "?"), "touched": 1}
            rows.append({**base, "phase": "tutorial", "episode": 0, "step": 0, "value": distractor})
            rows.append({**base, "phase": "training", "episode": 2, "step": 0, "value": distractor})
            rows.append({**base, "phase": "training", "episode": 3, "step": 0, "value": v})
            rows.append({**base, "phase": "training", "episode": 3, "step": 1, "value": distractor})
    return rows


def write_csv(path: Path, rows: list[dict], columns: list[str] | None = None) -> Path:
    columns = columns or list(rows[0].keys())
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    return path


@pytest.fixture
def seed_like():
    """Data set A of test_stats.py (values with ties and zeros, R-checked there)."""
    return {
        "improving": [24, 30, -10, 0, 50, 25, 24, -25, 10, 0, 35, 24, -5, 40, 15],
        "steady": [-23.5, -30, 0, -25, -50, 10, -25, -10, -40, -25, 5, -15, 0, -35],
        "degrading": [-18, -20, 0, -25, 15, -18, -30, -5, 0, -10, -40, 20, -18],
    }


@pytest.fixture(name="response_rows")
def _response_rows_fixture():
    return response_rows


@pytest.fixture(name="write_csv")
def _write_csv_fixture():
    return write_csv
