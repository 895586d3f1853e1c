"""A headless TurtleBot in a walled arena with a pink ball and an orange-topped cylinder.

The paper's robot case study as a Gymnasium environment. pymunk simulates a round
differential-drive base (0.35 m wide) that can push a ball (relocatable by a caller at
any moment, as the trainer did by hand) and bumps into a static cylinder and the walls.
Five actions, one decision every 33 ms of simulated time with physics substeps inside.
`RobotConfig` holds what the two readings of the robot change (docs/robot.md, "Two
readings"): the speeds (by default turning at the authors' robot code's 0.5 rad/s and
driving at 0.2 m/s, twice theirs, so a two-minute session holds enough approaches across
the 4 m arena), how often a new velocity command reaches the motors (by default at every
decision; the authors' robot republished the latest command every 0.2 s), and which
camera features the learner sees: the paper's 42 (study.robot.features) or the authors' 72
tiles (study.robot.tiles), both of the simulated camera (study.robot.camera). The
observation is those features, or the raw image with observation="image"; `render()`
returns the camera image and
`render_top_down()` a map for pages and debugging. The episode never ends by itself:
the learner lives in one long stream, and time limits come from the registration.
Ground truth (poses, distances, bearings, visibility) is in `info`, for trainers and
scorers only; the learners never read it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pymunk

from study.checks import check_choice, check_range
from study.robot import features as feat
from study.robot import tiles
from study.robot.camera import (
    BALL,
    CYL_BODY,
    CYL_TOP,
    PALETTE,
    Ball,
    Camera,
    CameraSpec,
    Cylinder,
)
from study.robot.topdown import top_down

__all__ = ["TurtleBotEnv", "RobotConfig", "FEATURES", "ACTIONS", "FORWARD", "BACKWARD", "ROTATE_CW", "ROTATE_CCW", "NOTHING"]

FORWARD, BACKWARD, ROTATE_CW, ROTATE_CCW, NOTHING = range(5)
ACTIONS = ("forward", "backward", "rotate_cw", "rotate_ccw", "nothing")
DT = 0.033  # simulated seconds per decision, the paper's 33 ms
FEATURES = {"paper": (feat.features_of_labels, feat.N_FEATURES), "tiles": (tiles.features_of_labels, tiles.N_TILE_FEATURES)}
"""Each reading's features of the camera's label map (with its palette: the same numbers as of its image) and their count."""


@dataclass(frozen=True)
class RobotConfig:
    """The simulated robot: its speeds, how often its motors take a new command, what its learner sees."""

    forward_speed: float = 0.2
    """Driving speed forward and backward, m/s (the authors' robot: 0.1)."""
    turn_speed: float = 0.5
    """Turning speed, rad/s (the authors' robot: 0.5)."""
    command_period: float = 0.0
    """Seconds between velocity commands reaching the motors; 0: every decision. The authors'
    robot code republished the latest decision's command every 0.2 s, so the base ran each
    command for 0.2 s whatever was decided in between (`motor_action`)."""
    features: str = "paper"
    """The learner's observation: "paper" (the paper's 42 features, study.robot.features) or "tiles"
    (the authors' 72 binary tiles, study.robot.tiles)."""

    def __post_init__(self):
        check_range("forward_speed", self.forward_speed, 0.0, 2.0, above_low=True)
        check_range("turn_speed", self.turn_speed, 0.0, 10.0, above_low=True)
        check_range("command_period", self.command_period, 0.0, 10.0)
        check_choice("features", self.features, tuple(FEATURES))


class TurtleBotEnv(gym.Env):
    """Walled square arena; robot, optional ball, optional cylinder. See module docstring."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    ARENA = 4.0          # side of the square arena, m
    ROBOT_RADIUS = 0.175
    BALL_RADIUS = 0.10
    CYL_RADIUS = 0.12
    CYL_HEIGHT = 0.50
    CYL_TOP_FROM = 0.40  # orange from here up (a 10 cm band)

    def __init__(self, render_mode: str | None = None, *, ball: bool = True, cylinder: bool = True,
                 observation: str = "features", dt: float = DT, substeps: int = 3,
                 config: RobotConfig = RobotConfig(), camera: CameraSpec = CameraSpec()):
        if observation not in ("features", "image"):
            raise ValueError(f"observation must be 'features' or 'image', not {observation!r}")
        self.render_mode = render_mode
        self.with_ball, self.with_cylinder = ball, cylinder
        self.observation = observation
        self.dt, self.substeps = dt, substeps
        self.config = config
        v, w = config.forward_speed, config.turn_speed
        self.speeds = {FORWARD: (v, 0.0), BACKWARD: (-v, 0.0), ROTATE_CW: (0.0, -w), ROTATE_CCW: (0.0, w),
                       NOTHING: (0.0, 0.0)}
        self.n_features = FEATURES[config.features][1]
        self.camera = Camera(camera)
        self.action_space = gym.spaces.Discrete(5)
        if observation == "features":
            self.observation_space = gym.spaces.Box(0.0, 1.0, (self.n_features,), np.float32)
        else:
            self.observation_space = gym.spaces.Box(0, 255, (camera.height, camera.width, 3), np.uint8)
        self._build_space()
        self.time = 0.0
        self.command, self.next_command = NOTHING, 0.0
        self.labels = None

    # ----------------------------------------------------------------- physics
    def _build_space(self) -> None:
        self.space = space = pymunk.Space()
        h = self.ARENA / 2
        corners = [(-h, -h), (h, -h), (h, h), (-h, h)]
        for a, b in zip(corners, corners[1:] + corners[:1]):
            wall = pymunk.Segment(space.static_body, a, b, 0.02)
            wall.friction = 0.5
            space.add(wall)
        self.robot = pymunk.Body(6.0, pymunk.moment_for_circle(6.0, 0, self.ROBOT_RADIUS))
        robot_shape = pymunk.Circle(self.robot, self.ROBOT_RADIUS)
        robot_shape.friction = 0.3
        # velocity control through force-limited joints to a kinematic "control" body (pymunk's
        # top-down tank recipe): the base tracks the commanded twist, but walls and the cylinder win
        self.control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        pivot = pymunk.PivotJoint(self.control, self.robot, (0, 0), (0, 0))
        pivot.max_bias, pivot.max_force = 0.0, 400.0
        gear = pymunk.GearJoint(self.control, self.robot, 0.0, 1.0)
        gear.error_bias, gear.max_bias, gear.max_force = 0.0, 0.0, 60.0
        space.add(self.robot, robot_shape, self.control, pivot, gear)
        self.ball = pymunk.Body(0.3, pymunk.moment_for_circle(0.3, 0, self.BALL_RADIUS))
        self.ball_shape = pymunk.Circle(self.ball, self.BALL_RADIUS)
        self.ball_shape.friction = 0.3
        self.ball_shape.elasticity = 0.2
        self.cyl_body = pymunk.Body(body_type=pymunk.Body.STATIC)
        self.cyl_shape = pymunk.Circle(self.cyl_body, self.CYL_RADIUS)
        self.ball_present = self.cylinder_present = False

    def place_ball(self, x: float, y: float) -> None:
        """Put the ball (at rest) at (x, y), adding it to the scene if it was absent."""
        self.ball.position = (float(x), float(y))
        self.ball.velocity = (0.0, 0.0)
        if not self.ball_present:
            self.space.add(self.ball, self.ball_shape)
            self.ball_present = True
        self.observe()

    def remove_ball(self) -> None:
        if self.ball_present:
            self.space.remove(self.ball, self.ball_shape)
            self.ball_present = False
        self.observe()

    def place_cylinder(self, x: float, y: float) -> None:
        """Put the (static) cylinder at (x, y), adding it if absent."""
        if self.cylinder_present:
            self.space.remove(self.cyl_body, self.cyl_shape)
        self.cyl_body.position = (float(x), float(y))
        self.space.add(self.cyl_body, self.cyl_shape)
        self.cylinder_present = True
        self.observe()

    def remove_cylinder(self) -> None:
        if self.cylinder_present:
            self.space.remove(self.cyl_body, self.cyl_shape)
            self.cylinder_present = False
        self.observe()

    def place_robot(self, x: float, y: float, heading: float) -> None:
        self.robot.position = (float(x), float(y))
        self.robot.angle = float(heading)
        self.robot.velocity = (0.0, 0.0)
        self.robot.angular_velocity = 0.0
        self.observe()

    def motor_action(self, action: int) -> int:
        """The action the motors run over the next decision period if `action` is decided now.

        With a command period, a decision reaches the motors only if the next publishing
        moment falls within the coming step; otherwise the base keeps running the last
        published command (the step is the unit: a publish is never split inside one)."""
        if self.config.command_period <= 0 or self.next_command < self.time + self.dt - 1e-9:
            return int(action)
        return self.command

    def stop(self) -> None:
        """Publish the stop command at once (the authors' env did so whenever training paused)."""
        self.command = NOTHING

    def simulate(self, action: int) -> None:
        """Drive the base with the action's twist (or, with a command period, `motor_action`'s) for dt."""
        self.command = self.motor_action(action)
        while self.config.command_period > 0 and self.next_command < self.time + self.dt - 1e-9:
            self.next_command += self.config.command_period
        v, w = self.speeds[self.command]
        h = self.dt / self.substeps
        robot, ball = self.robot, self.ball
        for _ in range(self.substeps):
            a = robot.angle
            self.control.velocity = (v * math.cos(a), v * math.sin(a))
            self.control.angular_velocity = w
            self.space.step(h)
            if self.ball_present:  # rolling friction: a pushed ball stops within ~0.1 s
                bv = ball.velocity
                ball.velocity = (bv[0] * 0.9, bv[1] * 0.9)
        self.time += self.dt

    # --------------------------------------------------------------- sensing
    def observe(self) -> None:
        """Re-render the camera's label map (and drop the cached features) after the scene changed.

        The map is a new array each time, so one handed out earlier keeps showing its moment."""
        x, y = self.robot.position
        balls = (Ball(*self.ball.position, self.BALL_RADIUS),) if self.ball_present else ()
        cyls = ((Cylinder(*self.cyl_body.position, self.CYL_RADIUS, self.CYL_HEIGHT, self.CYL_TOP_FROM),)
                if self.cylinder_present else ())
        self.labels = self.camera.render_labels(x, y, self.robot.angle, self.ARENA / 2, balls, cyls)
        self._features = None

    @property
    def image(self) -> np.ndarray | None:
        """The camera's RGB image (H, W, 3) uint8, coloured from the label map on each read: the learner
        reads the labels, so the image is made only for whoever looks at it (a page, a test)."""
        return None if self.labels is None else self.camera.render(self.labels)

    def features(self) -> np.ndarray:
        """The camera features of the current image, as `config.features` names (cached until the scene changes)."""
        if self._features is None:  # looked up, not stored: a snapshot's env then works with the code that loads it
            self._features = FEATURES[self.config.features][0](self.labels, PALETTE)
        return self._features

    def _obs(self):
        return self.features() if self.observation == "features" else self.image

    def _relative(self, pos) -> tuple[float, float]:
        """Centre distance and bearing (radians, + = to the robot's left) of a point."""
        rx, ry = pos[0] - self.robot.position[0], pos[1] - self.robot.position[1]
        bearing = math.atan2(ry, rx) - self.robot.angle
        return math.hypot(rx, ry), (bearing + math.pi) % (2 * math.pi) - math.pi

    def ground_truth(self) -> dict:
        """Poses, distances, bearings and what the camera shows: for trainers and scoring only."""
        info = {"time": self.time, "robot": (*self.robot.position, self.robot.angle),
                "ball": None, "cylinder": None}
        if self.ball_present:
            d, b = self._relative(self.ball.position)
            info["ball"] = {"pos": tuple(self.ball.position), "distance": d, "bearing": b,
                            "visible": bool((self.labels == BALL).any())}
        if self.cylinder_present:
            d, b = self._relative(self.cyl_body.position)
            seen = (self.labels == CYL_TOP) | (self.labels == CYL_BODY)
            info["cylinder"] = {"pos": tuple(self.cyl_body.position), "distance": d, "bearing": b,
                                "visible": bool(seen.any())}
        return info

    # ------------------------------------------------------------------ gym API
    def _free_spot(self, taken: list, margin: float, clearance: float) -> tuple[float, float]:
        h = self.ARENA / 2 - margin
        for _ in range(100):
            p = self.np_random.uniform(-h, h, size=2)
            if all(math.hypot(p[0] - q[0], p[1] - q[1]) > clearance for q in taken):
                return float(p[0]), float(p[1])
        return float(p[0]), float(p[1])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Random scene, or options {"robot": (x, y, heading), "ball": (x, y) | None, "cylinder": ...}."""
        super().reset(seed=seed)
        options = options or {}
        self._build_space()
        self.time = 0.0
        self.command, self.next_command = NOTHING, 0.0
        taken = []
        robot = options.get("robot")
        if robot is None:
            robot = (*self._free_spot(taken, 0.5, 0.0), float(self.np_random.uniform(-math.pi, math.pi)))
        taken.append(robot[:2])
        self.place_robot(*robot)
        for name, present, place, margin in (("cylinder", self.with_cylinder, self.place_cylinder, 0.4),
                                             ("ball", self.with_ball, self.place_ball, 0.3)):
            if name in options:
                pos = options[name]
            else:
                pos = self._free_spot(taken, margin, 0.7) if present else None
            if pos is not None:
                place(*pos)
                taken.append(pos)
        self.observe()
        return self._obs(), self.ground_truth()

    def advance(self, action: int) -> None:
        """One decision: drive for dt, then look (step() without the Gymnasium tuple)."""
        self.simulate(action)
        self.observe()

    def step(self, action):
        self.advance(action)
        return self._obs(), 0.0, False, False, self.ground_truth()

    def render(self):
        if self.render_mode == "rgb_array":
            return self.image
        return None

    def render_top_down(self, size: int = 200, trail=None) -> np.ndarray:
        """A (size, size, 3) uint8 map of the arena, optionally with a robot trail [(x, y), ...]."""
        return top_down(self, size, trail)
