"""The registered TurtleBot environment: Gymnasium API, physics, scene editing, ground truth."""

import math

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

import study.envs  # noqa: F401  (registers the ids)
from study.robot.turtlebot import (
    BACKWARD,
    FORWARD,
    NOTHING,
    ROTATE_CCW,
    ROTATE_CW,
    TurtleBotEnv,
)


def test_check_env_passes_for_features_and_images():
    check_env(TurtleBotEnv(), skip_render_check=True)
    check_env(TurtleBotEnv(observation="image"), skip_render_check=True)


def test_registered_and_renders_the_camera_image():
    env = gym.make("coachlab/TurtleBot-v0", render_mode="rgb_array")
    obs, info = env.reset(seed=3)
    assert obs.shape == (42,) and env.action_space.n == 5
    assert env.render().shape == (60, 80, 3)
    assert env.unwrapped.render_top_down(100).shape == (100, 100, 3)
    assert set(info) >= {"robot", "ball", "cylinder"}


def test_reset_is_seeded():
    a = TurtleBotEnv().reset(seed=7)[1]
    b = TurtleBotEnv().reset(seed=7)[1]
    assert a["robot"] == b["robot"] and a["ball"]["pos"] == b["ball"]["pos"]


def test_actions_move_the_base_as_named():
    env = TurtleBotEnv()
    env.reset(seed=0, options={"robot": (0.0, 0.0, 0.0), "ball": None, "cylinder": None})
    for _ in range(30):
        env.step(FORWARD)
    x, y, h = env.ground_truth()["robot"]
    assert abs(x - 30 * 0.033 * 0.2) < 0.01 and abs(y) < 1e-6
    for _ in range(30):
        env.step(ROTATE_CCW)
    assert abs(env.robot.angle - 30 * 0.033 * 0.5) < 0.01
    for _ in range(60):
        env.step(ROTATE_CW)
    assert env.robot.angle < 0
    before = env.robot.position
    env.step(NOTHING)
    assert env.robot.position == before
    env.step(BACKWARD)
    assert env.robot.position[0] < before[0] + 1e-9


def test_walls_stop_the_robot():
    env = TurtleBotEnv()
    env.reset(seed=0, options={"robot": (1.5, 0.0, 0.0), "ball": None, "cylinder": None})
    for _ in range(200):
        env.step(FORWARD)
    assert env.robot.position[0] < 2.0 - env.ROBOT_RADIUS + 0.03


def test_robot_pushes_the_ball_and_place_ball_relocates_it():
    env = TurtleBotEnv()
    env.reset(seed=0, options={"robot": (0.0, 0.0, 0.0), "ball": (0.4, 0.0), "cylinder": None})
    for _ in range(60):
        env.step(FORWARD)
    assert env.ball.position[0] > 0.45
    env.unwrapped.place_ball(-1.0, 1.0)
    assert env.ground_truth()["ball"]["pos"] == (-1.0, 1.0)
    assert not env.ground_truth()["ball"]["visible"]  # behind and to the left


def test_objects_can_be_removed_and_added():
    env = TurtleBotEnv()
    env.reset(seed=0, options={"robot": (0.0, 0.0, 0.0), "ball": (1.0, 0.0), "cylinder": (1.5, 0.5)})
    assert env.features().reshape(2, 3, 7)[0].max() == 1.0
    env.remove_ball()
    assert env.ground_truth()["ball"] is None and env.features().reshape(2, 3, 7)[0].max() == 0.0
    env.remove_cylinder()
    assert env.features().max() == 0.0
    env.place_cylinder(1.0, 0.0)
    gt = env.ground_truth()["cylinder"]
    assert gt["visible"] and abs(gt["distance"] - 1.0) < 1e-9 and abs(gt["bearing"]) < 1e-9


def test_bearing_is_positive_to_the_left():
    env = TurtleBotEnv()
    env.reset(seed=0, options={"robot": (0.0, 0.0, math.pi / 2), "ball": (-1.0, 1.0), "cylinder": None})
    assert abs(env.ground_truth()["ball"]["bearing"] - math.pi / 4) < 1e-9


def test_with_a_command_period_the_motors_take_a_new_decision_only_every_period():
    from study.robot.turtlebot import RobotConfig

    env = TurtleBotEnv(config=RobotConfig(forward_speed=0.1, command_period=0.2))
    env.reset(seed=0, options={"robot": (0.0, 0.0, 0.0), "ball": None, "cylinder": None})
    decided = [FORWARD] * 7 + [BACKWARD] * 17
    ran = []
    for a in decided:
        ran.append(env.motor_action(a))
        env.step(a)
    # a command reaches the motors at 0, 0.2, 0.4, 0.6 s, in the steps starting at 0, 0.198, 0.396, 0.594:
    # the 7th forward decision (0.198 s) is the last to get through, the first backward one waits until 0.396
    assert ran == [FORWARD] * 12 + [BACKWARD] * 12
    assert abs(env.robot.position[0]) < 0.01   # 0.1 m/s, as long forward as backward
    env.step(FORWARD)                          # the next command goes out at 0.8 s, within this step
    env.stop()                                 # a pause: the stop command goes out at once
    assert env.motor_action(FORWARD) == NOTHING
    assert TurtleBotEnv().motor_action(BACKWARD) == BACKWARD  # without a period: every decision


def test_the_authors_tiles_are_the_observation_when_asked_for():
    from study.robot.turtlebot import RobotConfig

    env = TurtleBotEnv(config=RobotConfig(features="tiles"))
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0, options={"robot": (0.0, 0.0, 0.0), "ball": (1.0, 0.0), "cylinder": None})
    assert obs.shape == (72,) and obs.sum() == 3
    with pytest.raises(ValueError, match="unknown features 'pooled'"):
        RobotConfig(features="pooled")
