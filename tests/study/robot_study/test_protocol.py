"""The robot study's protocol and texts: defaults, placeholders filled, and the refusals of unrunnable files."""

from __future__ import annotations

import json

import pytest

from study.dog.protocol import ProtocolError, load_protocol
from study.robot_study.protocol import RobotProtocol, duration, steps


def test_the_defaults_teach_follow_for_three_minutes_and_explain_the_keys_in_plain_words():
    p = load_protocol(None, RobotProtocol)
    assert (p.behavior, p.algorithms, p.budget_seconds, p.practice_seconds) == ("follow", ["coach", "tamer"], 180.0, 30.0)
    assert p.budget_step * 0.033 >= 180.0 > (p.budget_step - 1) * 0.033
    assert (p.test_episodes, p.objects) == (8, ["ball"])
    words = " ".join(p.page_texts()["instructions"]["paragraphs"])
    for said in ("+1", "+4", "-1", "differential feedback", "diminishing returns", "3 minutes", "30 seconds",
                 "follow the pink ball"):
        assert said in words
    assert "{" not in words and "}" not in words
    assert "{algorithm}" in p.page_texts()["debrief"]["paragraphs"][0]  # revealed only at the end
    assert p.debrief("coach")["paragraphs"][0].startswith("Your robot learned with COACH")
    assert RobotProtocol(behavior="cylinder").objects == ["ball", "cylinder"]


def test_budgets_in_words_and_steps():
    assert [duration(s) for s in (180, 90, 45, 60, 61)] == ["3 minutes", "1 minute 30 seconds", "45 seconds",
                                                          "1 minute", "1 minute 1 second"]
    assert steps(0.033) == 1 and steps(1.0) == 31 and steps(0.001) == 1


def write(tmp_path, data) -> str:
    path = tmp_path / "robot.json"
    path.write_text(json.dumps(data))
    return str(path)


@pytest.mark.parametrize("data, reason", [
    ({"behavior": "hide"}, "behavior: Input should be 'follow', 'push-pull' or 'cylinder'"),
    ({"algorithms": ["coach", "coach"]}, "algorithms repeat"),
    ({"algorithms": []}, "algorithms: List should have at least 1 item"),
    ({"budget_seconds": 1}, "budget_seconds: Input should be greater than or equal to 5"),
    ({"probe_seed": 3, "test_seed": 3}, "the probe set and the test set need different seeds"),
    ({"texts": {"practice": {"heading": "P", "paragraphs": ["for {minutes}"]}}},
     "texts: practice.paragraphs.0: unknown placeholder {minutes}"),
    ({"texts": {"training": {"heading": "T", "paragraphs": ["with {algorithm}"]}}},
     "texts: training.paragraphs.0: unknown placeholder {algorithm}"),
    ({"texts": {"title": "<b>Robot</b>"}}, "texts.title: must be plain text, not HTML"),
    ({"texts": {"algorithms": {"coach": "COACH"}}}, "texts.algorithms has no description of 'tamer'"),
    ({"speed": 2}, "speed: Extra inputs are not permitted"),
])
def test_a_file_that_cannot_run_is_refused_in_one_line(tmp_path, data, reason):
    with pytest.raises(ProtocolError) as refused:
        load_protocol(write(tmp_path, data), RobotProtocol)
    assert reason in str(refused.value) and "\n" not in str(refused.value)


def test_a_file_changes_what_it_names_and_keeps_the_rest(tmp_path):
    p = load_protocol(write(tmp_path, {"behavior": "push-pull", "budget_seconds": 120,
                                       "texts": {"title": "Teach Robbie"}}), RobotProtocol)
    assert (p.behavior, p.budget_seconds, p.practice_seconds, p.texts.title) == ("push-pull", 120, 30.0, "Teach Robbie")
    assert "keep its distance from the pink ball" in p.page_texts()["instructions"]["paragraphs"][0]
    assert "2 minutes" in p.page_texts()["training"]["paragraphs"][0]
