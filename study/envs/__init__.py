"""Environments of the three studies, registered with Gymnasium on import.

`gymnasium.make("coachlab/CliffWorld-v0")`, `"coachlab/DogWorld-v0"` (the dog study's
6x3 grid, from the same code) and `"coachlab/TurtleBot-v0"` (the pymunk robot scene).
Entry points are strings, so importing this package stays cheap.
"""

from gymnasium.envs.registration import register, registry

_ENVS = {
    "coachlab/CliffWorld-v0": dict(entry_point="study.envs.grid:GridWorldEnv", kwargs={"layout": "cliff"}, max_episode_steps=1000),
    "coachlab/DogWorld-v0": dict(entry_point="study.envs.grid:GridWorldEnv", kwargs={"layout": "dog"}, max_episode_steps=1000),
    "coachlab/TurtleBot-v0": dict(entry_point="study.robot.turtlebot:TurtleBotEnv", max_episode_steps=1800),  # 60 s
}

for _id, _spec in _ENVS.items():
    if _id not in registry:
        register(id=_id, **_spec)
