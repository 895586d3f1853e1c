"""The dog study protocol: the paper's defaults, and the refusals of unrunnable files."""

from __future__ import annotations

import json

import pytest

from study.dog.protocol import Protocol, ProtocolError, load_protocol


def test_the_seed_default():
    p = Protocol()
    assert p.path("bad") == [(1, 0), (2, 0), (3, 0), (4, 0), (5, 0)]
    assert p.path("alright")[:3] == [(1, 0), (0, 0), (0, 1)]
    assert p.final_episode == 3
    finals = {c: [t for t in p.trials(c) if t.episode == 3] for c in p.conditions}
    assert finals["improving"] == finals["steady"] == finals["degrading"]
    assert [t.action for t in finals["steady"]] == ["left", "up"] + ["right"] * 5 + ["down"]
    improving = p.trials("improving")
    assert [t.phase for t in improving[:3]] == ["tutorial"] * 3 and improving[3].episode == 1
    assert sum(t.enters_green for t in improving if t.episode == 1) == 3
    assert [t.reaches_goal for t in improving].count(True) == 3
    assert {c: p.conditions[c].prior_label for c in p.conditions} == {"improving": "bad", "steady": "alright", "degrading": "good"}


def write(tmp_path, data) -> str:
    path = tmp_path / "protocol.json"
    path.write_text(json.dumps(data))
    return str(path)


def test_a_researcher_layout_loads(tmp_path):
    data = {"layout": {"width": 4, "height": 2, "start": [0, 0], "goal": [3, 0], "green": [[1, 0], [2, 0]]},
            "behaviours": {"bad": ["right"] * 3, "good": ["up", "right", "right", "right", "down"],
                           "alright": ["up", "right", "right", "right", "down"]},
            "tutorial": ["up"],
            "conditions": {"improving": {"prior_label": "bad", "episodes": ["bad", "alright"]},
                           "steady": {"prior_label": "alright", "episodes": ["alright", "alright"]}}}
    p = load_protocol(write(tmp_path, data))
    assert p.final_episode == 2 and set(p.conditions) == {"improving", "steady"}


@pytest.mark.parametrize("change, message", [
    ({"behaviours": {"bad": ["right"] * 4, "good": ["up", "right", "right", "right", "right", "down"],
                     "alright": ["down", "right"]}}, "behaviour 'alright' leaves the grid at step 0 (down to [1, -1])"),
    ({"behaviours": {"bad": ["right"] * 4, "good": ["up", "up", "right", "right", "right", "right", "down", "down"],
                     "alright": ["left", "up"] + ["right"] * 5 + ["down"]}}, "'good' is not a shortest path"),
    ({"behaviours": {"bad": ["right"] * 4, "good": ["right"] * 4, "alright": ["right"] * 4}}, "'good' is not a shortest path"),
    ({"conditions": {"a": {"prior_label": "bad", "episodes": ["bad", "bad"]},
                     "b": {"prior_label": "good", "episodes": ["good", "good", "bad"]}}}, "identical final episode"),
    ({"conditions": {"a": {"prior_label": "bad", "episodes": ["bad", "fetch"]}}}, "unknown behaviour 'fetch'"),
    ({"behaviours": {"bad": ["right"] * 3, "good": ["up", "right", "right", "right", "right", "down"],
                     "alright": ["left", "up"] + ["right"] * 5 + ["down"]}}, "does not end at the goal"),
    ({"tutorial": ["left", "left"]}, "the tutorial leaves the grid"),
])
def test_unrunnable_protocols_are_refused_with_a_reason(tmp_path, change, message):
    with pytest.raises(ProtocolError) as err:
        load_protocol(write(tmp_path, change))
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_unreadable_files(tmp_path):
    with pytest.raises(ProtocolError, match="cannot read protocol"):
        load_protocol(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{oops")
    with pytest.raises(ProtocolError, match="is not JSON"):
        load_protocol(tmp_path / "bad.json")
