"""What the paper's representation can do at best: the policy fitted straight to the trainer's answers.

A diagnostic, not a learner: random scenes with one object in view (a few just out of
it), the trainer's right action for each as a label, and a softmax policy on the same
features (the reading's: the paper's 42 or the authors' 72 tiles) plus the tanh biases, all fitted by full-batch logistic regression, then scored
with the same greedy test as the trained robots. The biases are fitted mostly from the
labels' frequencies, since only about 2 % of the scenes have nothing in view. A
behaviour this cannot pass is beyond this fit on these features (with this trainer's
targets), whatever the feedback.
"""

from __future__ import annotations

import numpy as np

from study.agents.softmax import softmax
from study.robot import scenes, scoring
from study.robot import trainers as T
from study.robot.learners import make_agent
from study.robot.turtlebot import RobotConfig, TurtleBotEnv

__all__ = ["ceiling", "CEILING_TASKS"]

CEILING_TASKS = {"push-pull": (("ball",), T.target_push_pull), "hide": (("ball",), T.target_hide),
                 "follow": (("ball",), T.target_follow), "alternate": (("ball", "cylinder"), T.target_approach_turn),
                 "cylinder": (("cylinder",), T.target_follow)}


def ceiling(behavior: str, scenes_n: int = 3000, episodes: int = 16, seed: int = 0,
            robot: RobotConfig = RobotConfig()) -> float:
    """Greedy success of the linear softmax policy fitted to the trainer's targets (on `robot`)."""
    objs, target = CEILING_TASKS[behavior]
    rng = np.random.default_rng(seed)
    env = TurtleBotEnv(config=robot)
    env.reset(seed=seed)
    X, Y = [], []
    for i in range(scenes_n):
        scenes.random_robot(env, rng)
        env.remove_ball()
        env.remove_cylinder()
        what = objs[i % len(objs)]
        scenes.place_in_view(env, rng, what, (0.3, 2.2), bearing=0.6)
        gt = env.ground_truth()
        if behavior == "cylinder":  # cylinder navigation = following, with the cylinder as the object
            gt = {"ball": gt["cylinder"], "cylinder": None}
        good, _ = target(gt)
        if good:
            X.append(env.features())
            Y.append(min(good))
    X, Y = np.asarray(X, dtype=float), np.asarray(Y)
    agent = make_agent("coach", np.random.default_rng(seed), env.n_features)
    model = agent.model
    for _ in range(3000):
        G = softmax(X @ model.W.T + np.tanh(model.theta))
        G[np.arange(len(Y)), Y] -= 1.0
        model.W -= 0.5 * (G.T @ X) / len(Y)
        model.theta -= 0.5 * G.mean(axis=0) * model.bias_grad()
    return scoring.evaluate(agent, behavior, episodes, seed=seed + 3, robot=robot)["success"]
