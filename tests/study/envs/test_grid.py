"""The grid layouts and the Gymnasium grid-world environment."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import study.envs  # noqa: F401  (registers the environments)
from study.envs.grid import ACTIONS, LAYOUTS, GridLayout, GridWorldEnv, get_layout

CLIFF, DOG = LAYOUTS["cliff"], LAYOUTS["dog"]


def test_layouts_are_the_papers_grids():
    assert (CLIFF.width, CLIFF.height, CLIFF.start, CLIFF.goal) == (8, 5, (0, 0), (7, 0))
    assert set(CLIFF.avoid) == {(x, 0) for x in range(1, 7)}
    assert (DOG.width, DOG.height, DOG.start, DOG.goal) == (6, 3, (1, 0), (5, 0))
    assert set(DOG.avoid) == {(2, 0), (3, 0), (4, 0)}
    assert ACTIONS == ("up", "down", "left", "right")


def test_step_moves_and_walls_keep_the_agent_in_place():
    assert CLIFF.step((0, 0), "up") == (0, 1)
    assert CLIFF.step((0, 0), "right") == (1, 0)
    assert CLIFF.step((0, 0), "left") == (0, 0)
    assert CLIFF.step((0, 0), "down") == (0, 0)
    assert CLIFF.step((7, 4), "up") == (7, 4)
    assert CLIFF.step((3, 2), 2) == (2, 2)  # action by index
    assert DOG.in_bounds((5, 2)) and not DOG.in_bounds((6, 0)) and not DOG.in_bounds((0, -1))


def test_safe_distances_avoid_the_green_cells():
    cliff = CLIFF.safe_distances()
    assert cliff[CLIFF.start] == 9  # up, 7 x right, down
    assert cliff[CLIFF.goal] == 0 and cliff[(7, 1)] == 1 and cliff[(0, 4)] == 11
    assert not set(CLIFF.avoid) & set(cliff)
    dog = DOG.safe_distances()
    assert dog[DOG.start] == 6 and dog[(0, 0)] == 7


def test_shortest_safe_path_tells_the_dog_studys_behaviours_apart():
    good = [(1, 0), (1, 1), (2, 1), (3, 1), (4, 1), (5, 1), (5, 0)]
    alright = [(1, 0), (0, 0), (0, 1), (1, 1), (2, 1), (3, 1), (4, 1), (5, 1), (5, 0)]
    bad = [(1, 0), (2, 0), (3, 0), (4, 0), (5, 0)]
    assert DOG.is_shortest_safe_path(good)
    assert not DOG.is_shortest_safe_path(alright)  # safe but two moves longer
    assert not DOG.is_shortest_safe_path(bad)  # through green
    assert not DOG.is_shortest_safe_path([(1, 0), (1, 1), (3, 1), (4, 1), (5, 1), (5, 0)])  # a jump
    assert not DOG.is_shortest_safe_path(good[:-1])  # does not reach the goal


def test_tables_match_step_and_rewards():
    for i, cell in enumerate(CLIFF.cells()):
        assert CLIFF.index(cell) == i and CLIFF.cell_at(i) == cell
        for a, name in enumerate(ACTIONS):
            assert CLIFF.next_state[i, a] == CLIFF.index(CLIFF.step(cell, name))
    assert CLIFF.state_reward[CLIFF.index((7, 0))] == 5.0
    assert CLIFF.state_reward[CLIFF.index((3, 0))] == -1.0
    assert CLIFF.state_reward.sum() == 5.0 - 6.0
    assert CLIFF.terminal.sum() == 1 and CLIFF.terminal[CLIFF.index(CLIFF.goal)]
    with pytest.raises(ValueError):
        CLIFF.next_state[0, 0] = 3  # read-only


def test_get_layout_and_custom_layouts():
    assert get_layout("dog") is DOG
    custom = GridLayout("line", 3, 1, start=(0, 0), goal=(2, 0), avoid=())
    assert get_layout(custom) is custom and custom.safe_distances()[(0, 0)] == 2
    with pytest.raises(ValueError, match="unknown grid layout"):
        get_layout("maze")
    from_json = GridLayout("json", 6, 3, start=[1, 0], goal=[5, 0], avoid=[[2, 0], [3, 0], [4, 0]])
    assert from_json.start == (1, 0) and from_json.avoid == DOG.avoid
    assert from_json.safe_distances() == DOG.safe_distances()
    with pytest.raises(ValueError, match="outside"):
        GridLayout("bad", 2, 2, start=(0, 0), goal=(2, 0), avoid=())


@pytest.mark.parametrize("env_id", ["coachlab/CliffWorld-v0", "coachlab/DogWorld-v0"])
def test_registered_envs_pass_the_gymnasium_checker(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped)
    assert env.spec.max_episode_steps == 1000
    obs, info = env.reset(seed=3)
    assert info["cell"] == env.unwrapped.layout.start and obs == env.unwrapped.layout.index(info["cell"])


def test_cliff_episode_rewards_and_termination():
    env = GridWorldEnv("cliff")
    env.reset(seed=0)
    _, r, term, trunc, info = env.step(ACTIONS.index("right"))
    assert (r, term, trunc, info["cell"]) == (-1.0, False, False, (1, 0))  # the cliff does not end it
    env.reset()
    total = 0.0
    for name in ["up"] + ["right"] * 7 + ["down"]:
        _, r, term, _, _ = env.step(ACTIONS.index(name))
        total += r
    assert term and total == 5.0


def test_time_limit_from_registration_truncates_at_1000():
    env = gym.make("coachlab/CliffWorld-v0")
    env.reset(seed=0)
    for t in range(1000):
        _, _, term, trunc, _ = env.step(ACTIONS.index("left"))  # into the wall, forever
        assert not term
    assert trunc


def test_ansi_render_shows_the_agent():
    env = GridWorldEnv("dog", render_mode="ansi")
    env.reset()
    rows = env.render().splitlines()
    assert rows[-1] == ".Axxx" + "G" and len(rows) == 3
    assert np.all([len(r) == 6 for r in rows])
