"""The robot study's synthetic crowd: person-like variation, and a small crowd through a real server."""

from __future__ import annotations

import csv
import io

import httpx
import pytest

from server.cli import main
from study.robot_study.crowd import Person, run_crowd
from tests.conftest import ADMIN_TOKEN
from tests.factories import bearer
from tests.server.robot_study.conftest import robot_server  # noqa: F401  (the short-protocol server, both backends)


def test_each_person_gives_feedback_their_own_way_and_the_same_seed_is_the_same_person():
    people = [Person.draw(k) for k in range(12)]
    assert Person.draw(3) == people[3]
    for p in people:
        c = p.trainer
        assert 0.15 <= c.delay[0] < c.delay[1] <= c.delay[0] + 0.7
        assert 0.12 <= c.min_gap <= 0.3 and 1.2 <= c.reminder_seconds <= 3.0 and 0.4 <= c.p_negative <= 0.95
    assert len({p.trainer for p in people}) == 12
    following = [Person.draw(k, "advantage") for k in range(6)]
    assert {p.trainer.model for p in following} == {"advantage"} and len({p.trainer for p in following}) == 6
    assert all(2 <= p.trainer.looks_per_second <= 4 and 2 <= p.trainer.slope <= 6 for p in following)


@pytest.mark.slow
def test_a_small_crowd_takes_the_whole_path_as_synthetic_participants(robot_server):
    result = run_crowd(robot_server.url, 2, concurrency=2, seed=5, budget_seconds=6, practice_seconds=1)
    assert (result.participants, result.completed, result.errors) == (2, 2, ())
    assert result.by_algorithm == {"coach": 1, "tamer": 1}  # the synthetic cohort is balanced on its own
    text = httpx.get(f"{robot_server.url}/api/admin/export/robot_participants.csv", headers=bearer(ADMIN_TOKEN)).text
    mine = [r for r in csv.DictReader(io.StringIO(text)) if r["cohort"] == "synthetic" and r["status"] == "completed"]
    assert len(mine) >= 2 and {float(r["budget_seconds"]) for r in mine} >= {6.006}


def test_the_crowd_command_refuses_bad_flags_in_one_line(capsys):
    assert main(["crowd", "--study", "robot", "--url", "http://127.0.0.1:9", "--participants", "2",
                 "--budget-seconds", "1"]) == 2
    assert capsys.readouterr().err == "coachlab: error: --budget-seconds must be 5-3600, not 1.0\n"
    assert main(["crowd", "--study", "robot", "--url", "http://127.0.0.1:9", "--participants", "1", "--no-progress"]) == 2
    assert capsys.readouterr().err.startswith("coachlab: error: cannot reach http://127.0.0.1:9")
    assert main(["crowd", "--url", "http://127.0.0.1:9", "--participants", "1", "--trainer", "advantage"]) == 2
    assert capsys.readouterr().err == ("coachlab: error: --trainer advantage is not one of the dog study's: "
                                       "policy-dependent, policy-independent\n")
