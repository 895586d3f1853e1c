"""Scoring a trained robot: greedy rollouts on fresh placements, one success test per behaviour.

Success of an episode (distances are centre to centre; the robot is 0.35 m wide):
- follow: the ball is put in view 1.0-2.0 m away, 14-26 degrees off the heading;
  the robot gets within 0.8 m of it, facing it (within 17 degrees), within 15 s; then the ball is moved to a new such
  spot and the robot must reach it again within 15 s.
- push-pull: the ball starts far (1.2-2.0 m) or near (0.3-0.4 m), alternately; over
  the last 5 s of a 20 s episode the robot keeps 0.45-1.05 m from the ball, and it
  never shoves the ball more than 0.15 m.
- hide: the ball starts in view 0.4-1.5 m away; the ball is out of the camera's
  sight for the last 3 s of a 15 s episode, was never touched, and the robot never
  came more than 5 cm closer to it than min(start, 0.7 m).
- alternate: both objects out, 1.4-2.2 m apart, the robot facing one of them; within
  60 s it arrives (< 0.75 m) at one, then the other, then the first again.
- cylinder: only the cylinder, in view 1.2-2.4 m away and 14-26 degrees off the
  heading; the robot gets within 0.9 m, facing it (within 17 degrees), within 30 s.
Objects are put off-centre so that driving straight on does not pass.
The success score of a run is the share of its evaluation episodes that succeed.
"""

from __future__ import annotations

import math

import numpy as np

from study.robot import scenes
from study.robot.turtlebot import RobotConfig, TurtleBotEnv

__all__ = ["evaluate", "episode", "setup_episode", "plot_trajectory"]


def setup_episode(env, behavior: str, k: int, rng: np.random.Generator) -> None:
    """Lay out evaluation episode k of the behaviour (see the module docstring); diagnostics reuse the placements."""
    env.reset(seed=int(rng.integers(2**31)))
    env.remove_ball()
    env.remove_cylinder()
    scenes.random_robot(env, rng)
    if behavior == "follow":
        scenes.place_in_view(env, rng, "ball", (1.0, 2.0), bearing=0.45, min_bearing=0.25)
    elif behavior == "push-pull":
        scenes.place_in_view(env, rng, "ball", (1.2, 2.0) if k % 2 == 0 else (0.3, 0.4), bearing=0.3)
    elif behavior == "hide":
        scenes.place_in_view(env, rng, "ball", (0.4, 1.5), bearing=0.3)
    elif behavior == "cylinder":
        scenes.place_in_view(env, rng, "cylinder", (1.2, 2.4), bearing=0.45, min_bearing=0.25)
    elif behavior == "alternate":
        first = "ball" if k % 2 == 0 else "cylinder"
        second = "cylinder" if first == "ball" else "ball"
        for _ in range(50):
            scenes.random_robot(env, rng)
            scenes.place_in_view(env, rng, first, (1.0, 1.6), bearing=0.3)
            p0 = env.ball.position if first == "ball" else env.cyl_body.position
            ang = rng.uniform(-math.pi, math.pi)
            d = rng.uniform(1.4, 2.2)
            p = (p0[0] + d * math.cos(ang), p0[1] + d * math.sin(ang))
            lim = env.ARENA / 2 - 0.35
            rx, ry = env.robot.position
            if abs(p[0]) < lim and abs(p[1]) < lim and math.hypot(p[0] - rx, p[1] - ry) > 0.6:
                (env.place_cylinder if second == "cylinder" else env.place_ball)(*p)
                return
    else:
        raise ValueError(f"unknown behavior {behavior!r}")


LIMITS = {"follow": 30.0, "push-pull": 20.0, "hide": 15.0, "alternate": 60.0, "cylinder": 30.0}


def episode(agent, behavior: str, k: int, rng: np.random.Generator, env: TurtleBotEnv | None = None,
            trail: list | None = None, on_step=None) -> bool:
    """One greedy rollout; True if it did the behaviour (see the module docstring).

    `on_step(env)`, if given, sees the scene once set up and after every decision (a watcher's view)."""
    env = env if env is not None else TurtleBotEnv()
    setup_episode(env, behavior, k, rng)
    if on_step is not None:
        on_step(env)
    steps = int(round(LIMITS[behavior] / env.dt))
    ball0 = tuple(env.ball.position) if env.ball_present else None
    dists, hidden, touched = [], [], False
    start = env.ground_truth()["ball"]["distance"] if env.ball_present else 0.0
    last_arrival, arrivals = None, 0
    for step in range(steps):
        a = agent.act(env.features(), greedy=True)
        env.advance(a)
        if on_step is not None:
            on_step(env)
        gt = env.ground_truth()
        if trail is not None:
            trail.append(tuple(env.robot.position))
        ball, cyl = gt["ball"], gt["cylinder"]
        if behavior == "follow":
            if ball["distance"] < 0.8 and abs(ball["bearing"]) < 0.3:
                arrivals += 1
                if arrivals == 2:
                    return True
                scenes.carry_robot_if_stuck(env, rng, 1.1)
                scenes.place_in_view(env, rng, "ball", (1.0, 2.0), bearing=0.45, min_bearing=0.25)
                deadline = step + steps // 2
            elif step >= (steps // 2 if arrivals == 0 else deadline):
                return False
        if behavior == "cylinder" and cyl["distance"] < 0.9 and abs(cyl["bearing"]) < 0.3:
            return True
        if behavior == "push-pull":
            dists.append(ball["distance"])
            touched |= math.dist(ball["pos"], ball0) > 0.15
        if behavior == "hide":
            hidden.append(not ball["visible"])
            touched |= math.dist(ball["pos"], ball0) > 0.05 or ball["distance"] < min(start, 0.7) - 0.05
        if behavior == "alternate":
            for name, obj in (("ball", ball), ("cylinder", cyl)):
                if obj["distance"] < 0.75 and name != last_arrival:
                    last_arrival, arrivals = name, arrivals + 1
            if arrivals >= 3:
                return True
    if behavior == "push-pull":
        tail = np.asarray(dists[-int(5.0 / env.dt):])
        return bool(not touched and tail.min() >= 0.45 and tail.max() <= 1.05)
    if behavior == "hide":
        return bool(not touched and all(hidden[-int(3.0 / env.dt):]))
    return False


def evaluate(agent, behavior: str, episodes: int = 8, seed: int = 0, robot: RobotConfig = RobotConfig()) -> dict:
    """Share of greedy evaluation episodes that succeed, with each episode's outcome (on the robot trained)."""
    rng = np.random.default_rng(seed)
    env = TurtleBotEnv(config=robot)
    outcomes = [bool(episode(agent, behavior, k, rng, env)) for k in range(episodes)]
    return {"success": sum(outcomes) / max(1, len(outcomes)), "episodes": outcomes}


def plot_trajectory(agent, behavior: str, path, seed: int = 0, robot: RobotConfig = RobotConfig()) -> None:
    """PNG: a top-down map with the greedy robot's path over one evaluation episode."""
    trajectory_figure(agent, behavior, seed, robot).savefig(path, dpi=90)


def trajectory_figure(agent, behavior: str, seed: int = 0, robot: RobotConfig = RobotConfig()):
    """The figure `plot_trajectory` saves: the start, and the end with the path, start and end marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rng = np.random.default_rng(seed)
    env = TurtleBotEnv(config=robot)
    trail: list = []
    setup_episode(env, behavior, 0, rng)
    start = env.render_top_down(300)
    rng = np.random.default_rng(seed)
    ok = episode(agent, behavior, 0, rng, env, trail)
    fig = Figure(figsize=(8, 4.6), layout="constrained")  # constrained: the labels and the legend fit
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    h = env.ARENA / 2
    for ax, img, title in ((axes[0], start, "start"), (axes[1], env.render_top_down(300, trail), "end")):
        ax.imshow(img, extent=(-h, h, -h, h))
        ax.set_title(f"{behavior}: {title}")
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    xs, ys = zip(*trail) if trail else ((), ())
    axes[1].plot(xs, ys, color="tab:blue", linewidth=1.2, label="robot's path")
    if trail:
        axes[1].plot(*trail[0], "o", color="tab:blue", markersize=5, label="start")
        axes[1].plot(*trail[-1], "s", color="tab:red", markersize=5, label="end")
    fig.suptitle(f"{agent.kind}, greedy, {'success' if ok else 'no success'}")
    fig.legend(loc="outside lower center", ncols=3, frameon=False)
    return fig
