"""The case-study runner: saved agent, trajectory plot, scoring, settings overrides."""

import json

import gymnasium as gym
import pytest

import study.envs  # noqa: F401
from study.robot import scoring
from study.robot.experiments.train import RunSettings, run
from study.robot.learners import load_agent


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
            assert scoring.evaluate(Fixed(action), behavior, episodes=1, seed=1)["success"] == 0.0


@pytest.mark.slow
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


def test_run_settings_change_the_agent_and_trainer_they_build():
    from study.robot.experiments.train import train

    r = train(RunSettings(behavior="follow", algorithm="coach", seconds=1.0, agent={"alpha": 0.3, "trace": "replacing"},
                          trainer={"reminder_seconds": 1.0, "delay": (0.2, 0.5)}))
    assert (r.agent.config.alpha, r.agent.config.trace) == (0.3, "replacing")
    assert (r.trainer.config.reminder_seconds, r.trainer.config.delay) == (1.0, (0.2, 0.5))
