"""A top-down map of the TurtleBot arena as a numpy image, for pages and debugging.

Plain numpy rasterising (no pygame): floor, walls, the cylinder (orange), the ball
(pink), the robot (blue disc, white heading tick), its field of view and an optional
trail of past positions.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["top_down"]


def top_down(env, size: int = 200, trail=None) -> np.ndarray:
    """(size, size, 3) uint8 map of `env` (a TurtleBotEnv); +y is up, +x right."""
    half = env.ARENA / 2
    scale = size / env.ARENA
    c = (np.arange(size) + 0.5) / scale - half
    xs, ys = np.meshgrid(c, -c)  # row 0 is the top of the map (largest y)
    img = np.empty((size, size, 3), dtype=np.uint8)
    img[:] = (225, 225, 220)
    border = max(2, size // 100)
    img[:border], img[-border:], img[:, :border], img[:, -border:] = 90, 90, 90, 90

    def disc(x, y, r, colour):
        img[(xs - x) ** 2 + (ys - y) ** 2 <= r * r] = colour

    rx, ry = env.robot.position
    heading = env.robot.angle
    fov = math.radians(env.camera.spec.hfov_deg) / 2
    for side in (-fov, fov):  # field of view edges, 3 m long
        for t in np.linspace(0.0, 3.0, 4 * size):
            px, py = rx + t * math.cos(heading + side), ry + t * math.sin(heading + side)
            i, j = int((half - py) * scale), int((px + half) * scale)
            if 0 <= i < size and 0 <= j < size:
                img[i, j] = (160, 170, 200)
    if trail is not None:
        for px, py in trail:
            i, j = int((half - py) * scale), int((px + half) * scale)
            if 0 <= i < size and 0 <= j < size:
                img[i, j] = (40, 90, 200)
    if env.cylinder_present:
        disc(*env.cyl_body.position, env.CYL_RADIUS, (255, 130, 0))
    if env.ball_present:
        disc(*env.ball.position, env.BALL_RADIUS, (255, 60, 170))
    disc(rx, ry, env.ROBOT_RADIUS, (30, 60, 160))
    for t in np.linspace(0.0, env.ROBOT_RADIUS, size // 10 + 2):
        i = int((half - (ry + t * math.sin(heading))) * scale)
        j = int((rx + t * math.cos(heading) + half) * scale)
        if 0 <= i < size and 0 <= j < size:
            img[i, j] = (255, 255, 255)
    return img
