"""Arranging the TurtleBot scene: what the trainer (or the scorer) does by hand between bouts.

Objects are put where the robot can see them (a distance and a bearing from its
heading), kept inside the arena; a robot that has wandered next to a wall is carried
back to the middle, as a person would.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["in_view", "place_in_view", "carry_robot_if_stuck", "random_robot", "lure_point"]


def in_view(env, distance: float, bearing: float, margin: float = 0.3) -> tuple[float, float] | None:
    """The point `distance` ahead at `bearing` (rad, + = left) of the robot, or None if outside the arena."""
    x, y = env.robot.position
    a = env.robot.angle + bearing
    px, py = x + distance * math.cos(a), y + distance * math.sin(a)
    lim = env.ARENA / 2 - margin
    return (px, py) if abs(px) <= lim and abs(py) <= lim else None


def random_robot(env, rng: np.random.Generator, margin: float = 0.9) -> None:
    lim = env.ARENA / 2 - margin
    env.place_robot(rng.uniform(-lim, lim), rng.uniform(-lim, lim), rng.uniform(-math.pi, math.pi))


def carry_robot_if_stuck(env, rng: np.random.Generator, clearance: float = 0.7) -> None:
    """Move the robot back to the middle if it is closer than `clearance` to a wall."""
    x, y = env.robot.position
    if env.ARENA / 2 - max(abs(x), abs(y)) < clearance:
        random_robot(env, rng)


def place_in_view(env, rng: np.random.Generator, what: str, dist: tuple[float, float],
                  bearing: float = 0.4, other_clear: float = 0.45, min_bearing: float = 0.0) -> None:
    """Put the ball or cylinder somewhere visible, |bearing| in [min_bearing, bearing]; moves the robot if no such spot is free."""
    place = env.place_ball if what == "ball" else env.place_cylinder
    for attempt in range(60):
        if attempt and attempt % 15 == 0:
            random_robot(env, rng)
        b = rng.uniform(min_bearing, bearing) * rng.choice((-1.0, 1.0))
        p = in_view(env, rng.uniform(*dist), b)
        if p is None:
            continue
        other = (env.cyl_body.position if what == "ball" and env.cylinder_present else
                 env.ball.position if what == "cylinder" and env.ball_present else None)
        if other is not None and math.dist(p, other) < other_clear:
            continue
        place(*p)
        return
    place(0.0, 0.0)  # pathological: give up politely


def lure_point(env, lead: float = 0.8, max_bearing: float = 0.35) -> tuple[float, float]:
    """Where the trainer holds the lure: ahead of the robot, swung towards the cylinder.

    The ball stays in view (at most `max_bearing` off the heading) on the side of the
    cylinder, and ends just in front of the cylinder once the robot is close.
    """
    rx, ry = env.robot.position
    cx, cy = env.cyl_body.position
    to_cyl = math.atan2(cy - ry, cx - rx)
    rel = (to_cyl - env.robot.angle + math.pi) % (2 * math.pi) - math.pi
    d_cyl = math.hypot(cx - rx, cy - ry)
    if abs(rel) < max_bearing:
        d = min(lead, d_cyl - (env.CYL_RADIUS + env.BALL_RADIUS + 0.01))
        return rx + d * math.cos(to_cyl), ry + d * math.sin(to_cyl)
    a = env.robot.angle + math.copysign(max_bearing, rel)
    return rx + lead * math.cos(a), ry + lead * math.sin(a)
