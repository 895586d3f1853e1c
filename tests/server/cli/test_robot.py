"""`coachlab robot`: JSON fields, bad input, settings flags."""

import json

import pytest

from server.cli import main


@pytest.mark.slow
def test_cli_train_json_and_bad_input(capsys):
    assert main(["robot", "train", "--behavior", "hide", "--algorithm", "coach", "--seconds", "5",
                 "--episodes", "1", "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["behavior"] == "hide" and out["sim_seconds"] == 5.0 and isinstance(out["learned"], bool)
    for seconds in ("-1", "inf", "nan", "1e300"):
        assert main(["robot", "train", "--behavior", "hide", "--algorithm", "coach", "--seconds", seconds]) == 2
        assert "--seconds must be more than 0 and at most 3600" in capsys.readouterr().err
    for argv, reason in ((["table", "--workers", "0"], "--workers must be 1-1000000, not 0"),
                         (["unlearning", "--algorithm", "tamer", "--seed", "-1"], "--seed must be at least 0, not -1"),
                         (["train", "--behavior", "hide", "--algorithm", "coach", "--seed", "-5"], "--seed must be at least 0, not -5")):
        assert main(["robot", *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and reason in err


@pytest.mark.slow
def test_cli_unlearning_and_bench_json(capsys):
    assert main(["robot", "unlearning", "--algorithm", "tamer", "--format", "json"]) == 0
    u = json.loads(capsys.readouterr().out)
    assert set(u) >= {"algorithm", "before", "after", "unlearned"}
    assert main(["robot", "bench", "--steps", "200", "--format", "json"]) == 0
    b = json.loads(capsys.readouterr().out)
    assert set(b["ms_per_step"]) == {"physics", "camera", "features", "agent", "total"}
    assert b["realtime_factor"] > 0


def test_cli_config_flags_are_checked(capsys):
    bad = [(["table", "--coach-config", "{"], "--coach-config: not JSON"),
           (["table", "--coach-config", "[1]"], "--coach-config: must be a JSON object of settings, not a JSON array"),
           (["table", "--coach-config", '{"alpha": 1, "alpha": 2}'], "--coach-config: setting 'alpha' is given twice"),
           (["table", "--coach-config", '{"alpha": -1}'], "--coach-config: alpha must be 0-10, not -1"),
           (["table", "--algorithm", "tamer", "--coach-config", "{}"], "--coach-config is given but --algorithm leaves coach out"),
           (["table", "--tamer-config", '{"delay_low": 0.5, "delay_high": 0.5}'], "delay_high must be more than 0.5 and at most 10"),
           (["table", "--tamer-config", '{"alhpa": 1}'], "--tamer-config: unknown setting 'alhpa'; known: alpha,"),
           (["table", "--coach-config", '{"alpha": "fast"}'], "--coach-config: alpha must be 0-10, not 'fast'"),
           (["table", "--coach-config", '{"alpha": 1e999}'], "--coach-config: alpha must be 0-10, not inf"),
           (["table", "--coach-config", '{"lambdas": [0.9]}'], "--coach-config: lambdas must be a pair of numbers"),
           (["table", "--coach-config", '{"greedy": 1}'], "--coach-config: greedy must be true or false, not 1"),
           (["table", "--coach-config", '{"update": "bogus"}'], "--coach-config: unknown update 'bogus'"),
           (["table", "--coach-config", '{"delay": -1}'], "delay must be an integer 0-300, not -1"),
           (["table", "--trainer-config", '{"judge": "later"}'], "--trainer-config: unknown judge 'later'"),
           (["table", "--trainer-config", '{"delay": [0.8, 0.2]}'], "delay[1] must be 0.8-10, not 0.2"),
           (["table", "--trainer-config", '{"perf_horizon": 0}'], "perf_horizon must be more than 0 and at most 3600, not 0"),
           (["train", "--behavior", "hide", "--algorithm", "tamer", "--agent-config", '{"at_pause": "x"}'],
            "--agent-config: unknown at_pause 'x'"),
           (["credit", "--trainer-config", '{"judge": "now"}'], "--trainer-config: the credit journal needs judge='events'"),
           (["table", "--first-seed", "-1"], "--first-seed must be at least 0, not -1")]
    for argv, reason in bad:
        assert main(["robot", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and reason in err, (argv, err)


@pytest.mark.slow
def test_cli_table_records_the_settings_it_changed(capsys):
    assert main(["robot", "table", "--seeds", "1", "--seconds", "2", "--behavior", "follow", "--algorithm", "coach",
                 "--workers", "1", "--coach-config", '{"alpha": 0.3}', "--trainer-config", '{"p_negative": 0.5}',
                 "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["agent_configs"] == {"coach": {"alpha": 0.3}} and out["trainer_config"] == {"p_negative": 0.5}
    assert [(r["behavior"], r["algorithm"]) for r in out["runs"]] == [("follow", "coach")]
    assert set(out["ceiling"]) == {"follow"}


def test_train_shows_progress_and_describes_each_behaviour(capsys):
    from server.cli.robot import BEHAVIOR_HELP
    from study.robot.trainers import BEHAVIORS

    assert main(["robot", "train", "--behavior", "follow", "--algorithm", "tamer", "--seconds", "4",
                 "--episodes", "1", "--format", "json"]) == 0
    err = capsys.readouterr().err
    assert "train:" in err and "4/4 simulated s" in err  # tqdm on stderr
    with pytest.raises(SystemExit):
        main(["robot", "train", "--help"])
    helptext = " ".join(capsys.readouterr().out.split())
    assert set(BEHAVIOR_HELP) == set(BEHAVIORS)
    for behavior, description in BEHAVIOR_HELP.items():
        assert f"{behavior}: {description}" in helptext


def test_cli_readings_are_bundles_of_settings_each_piece_switchable(capsys):
    bad = [(["train", "--behavior", "hide", "--algorithm", "coach", "--reading", "authors", "--with", "greedy"],
            "piece 'greedy' is already part of the authors reading"),
           (["table", "--without", "tiles"], "piece 'tiles' is not part of the paper reading"),
           (["table", "--robot-config", '{"features": "pooled"}'], "--robot-config: unknown features 'pooled'"),
           (["table", "--robot-config", '{"command_period": -1}'], "--robot-config: command_period must be 0-10, not -1"),
           (["credit", "--reading", "authors", "--coach-config", '{"trace": "sometimes"}'], "--coach-config: unknown trace"),
           (["table", "--reading", "authors", "--ablation", "--without", "speed"], "--ablation makes every single change")]
    for argv, reason in bad:
        assert main(["robot", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and reason in err, (argv, err)
    assert main(["robot", "train", "--behavior", "follow", "--algorithm", "coach", "--seconds", "2", "--episodes", "1",
                 "--reading", "authors", "--without", "greedy", "--with", "trace-as-coded", "--format", "json"]) == 0
    s = json.loads(capsys.readouterr().out)["settings"]
    assert s["reading"] == "authors" and s["pieces"] == ["tiles", "trace", "delay", "speed", "command", "trace-as-coded"]
    assert s["agent"] == {"trace": "replacing", "lambdas": [1.0, 1.0], "delay": 5}  # the later piece wins
    assert s["robot"] == {"features": "tiles", "forward_speed": 0.1, "command_period": 0.2}
    assert main(["robot", "credit", "--behavior", "follow", "--seeds", "1", "--seconds", "5", "--reading", "authors",
                 "--coach-config", '{"alpha": 0.2}']) == 0
    out = capsys.readouterr().out
    assert 'settings: reading authors (greedy, tiles, trace, delay, speed, command); coach {"greedy": true' in out
    assert '"alpha": 0.2}' in out and 'robot {"features": "tiles"' in out


@pytest.mark.slow
def test_the_live_readings_ablation_switches_its_own_pieces_and_those_left_out(capsys):
    """--ablation on the live reading: the reading, each of its six switches taken out, run, redraw and not-this
    added (the authors' pieces belong to the paper/authors ablation, which keeps its eight rows)."""
    assert main(["robot", "table", "--reading", "live", "--ablation", "--seeds", "1", "--seconds", "2",
                 "--behavior", "follow", "--workers", "1", "--trainer", "rewarder", "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [v["label"] for v in out["variants"]] == ["live", "-hold", "-window", "-advantage", "-normalized",
                                                     "-bias-step", "-rehearse", "+run", "+redraw", "+not-this"]
    assert all(v["summary"]["follow/coach"]["runs"] == 1 for v in out["variants"])
    from study.robot.experiments.table import _toggles

    assert [label for label, _, _ in _toggles("paper")] == ["paper", "+greedy", "+tiles", "+trace", "+delay",
                                                            "+speed", "+command", "+trace-as-coded"]
