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
