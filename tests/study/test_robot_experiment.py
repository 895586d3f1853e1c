"""The case-study runner and its command: JSON fields, saved agent, trajectory plot, scoring."""

import json

import gymnasium as gym
import numpy as np
import pytest

import study.envs  # noqa: F401
from server.cli import main
from study.experiments import robot_eval
from study.experiments.robot import RunSettings, load_agent, run
from study.experiments.robot_bench import bench


class Fixed:
    kind = "fixed"

    def __init__(self, action):
        self.action = action

    def act(self, x, greedy=None):
        return self.action


@pytest.mark.slow
def test_scoring_gives_no_credit_to_a_robot_that_does_one_thing():
    for behavior in ("follow", "push-pull", "hide", "cylinder"):
        for action in range(5):
            assert robot_eval.evaluate(Fixed(action), behavior, episodes=1, seed=1)["success"] == 0.0


def test_run_writes_agent_result_and_plot_and_the_agent_rolls_out_in_gymnasium(tmp_path):
    r = run(RunSettings(behavior="follow", algorithm="tamer", seconds=10.0, seed=3, eval_episodes=1), out=tmp_path)
    assert set(r) >= {"behavior", "algorithm", "seed", "success", "learned", "feedback", "sim_seconds", "wall_seconds"}
    assert 0.0 <= r["success"] <= 1.0 and set(r["feedback"]) == {"+1", "+4", "-1"}
    assert json.loads((tmp_path / "result.json").read_text())["seed"] == 3
    assert (tmp_path / "trajectory.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    agent = load_agent(tmp_path / "agent.npz")
    env = gym.make("coachlab/TurtleBot-v0")
    obs, _ = env.reset(seed=0)
    for _ in range(20):
        obs, *_ = env.step(agent.act(obs, greedy=True))
    assert obs.shape == (42,)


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


def test_cli_unlearning_and_bench_json(capsys):
    assert main(["robot", "unlearning", "--algorithm", "tamer", "--format", "json"]) == 0
    u = json.loads(capsys.readouterr().out)
    assert set(u) >= {"algorithm", "before", "after", "unlearned"}
    assert main(["robot", "bench", "--steps", "200", "--format", "json"]) == 0
    b = json.loads(capsys.readouterr().out)
    assert set(b["ms_per_step"]) == {"physics", "camera", "features", "agent", "total"}
    assert b["realtime_factor"] > 0


def test_bench_stages_add_up_to_about_the_total():
    ms = bench(steps=300)["ms_per_step"]
    parts = ms["physics"] + ms["camera"] + ms["features"] + ms["agent"]
    assert 0.5 * ms["total"] < parts < 2.0 * ms["total"]
    assert np.isfinite(list(ms.values())).all()


def test_run_settings_change_the_agent_and_trainer_they_build():
    from study.experiments.robot import train

    r = train(RunSettings(behavior="follow", algorithm="coach", seconds=1.0, agent={"alpha": 0.3, "trace": "replacing"},
                          trainer={"reminder_seconds": 1.0, "delay": (0.2, 0.5)}))
    assert (r.agent.config.alpha, r.agent.config.trace) == (0.3, "replacing")
    assert (r.trainer.config.reminder_seconds, r.trainer.config.delay) == (1.0, (0.2, 0.5))


def test_cli_config_flags_are_checked_and_recorded(capsys):
    bad = [(["table", "--coach-config", "{"], "--coach-config is not JSON"),
           (["table", "--coach-config", "[1]"], "--coach-config must be a JSON object of settings, not a JSON array"),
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
    assert main(["robot", "table", "--seeds", "1", "--seconds", "2", "--behavior", "follow", "--algorithm", "coach",
                 "--workers", "1", "--coach-config", '{"alpha": 0.3}', "--trainer-config", '{"p_negative": 0.5}',
                 "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["agent_configs"] == {"coach": {"alpha": 0.3}} and out["trainer_config"] == {"p_negative": 0.5}
    assert [(r["behavior"], r["algorithm"]) for r in out["runs"]] == [("follow", "coach")]
    assert set(out["ceiling"]) == {"follow"}
