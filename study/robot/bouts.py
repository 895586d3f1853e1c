"""What the scripted robot trainer does by hand: lay out the scene between bouts, lead with the lure.

`env` is whatever the trainer's hands reach: the TurtleBotEnv itself offline (`coachlab
robot train`), or a live session's scene over the socket (study.live.socket_trainer), which turns
each move into the message the page would send.
"""

from __future__ import annotations

from study.robot import scenes

__all__ = ["setup_bout", "Lure"]


def setup_bout(env, phase, rng) -> None:
    """What the trainer does by hand between bouts: move the robot if stuck, lay out the objects."""
    scenes.carry_robot_if_stuck(env, rng)
    near = rng.random() < phase.near_starts
    if phase.objects in ("ball", "both"):
        if phase.objects == "ball":
            env.remove_cylinder()
        dist = (0.35, 0.55) if near else (0.9, 2.0)
        scenes.place_in_view(env, rng, "ball", dist, bearing=0.45)
    if phase.objects in ("cylinder", "both"):
        if phase.objects == "cylinder":
            env.remove_ball()
        dist = (0.45, 0.6) if near else (0.9, 2.0)
        scenes.place_in_view(env, rng, "cylinder", dist, bearing=0.45)
    if phase.objects == "lure":
        env.remove_ball()
        scenes.place_in_view(env, rng, "cylinder", (1.4, 2.4), bearing=1.2)
        env.place_ball(*scenes.lure_point(env))


class Lure:
    """Lure training within one bout: the trainer moves the ball ahead every 0.5 s until the
    robot reaches the cylinder, then gives +4 and ends the bout once the press has landed."""

    def __init__(self, t: float):
        self.next_move = t + 0.5
        self.arrived_at = None

    def bout_over(self, env, trainer, t: float) -> bool:
        if self.arrived_at is None:
            if t >= self.next_move:
                self.next_move = t + 0.5
                env.place_ball(*scenes.lure_point(env))
            if env.ground_truth()["cylinder"]["distance"] < 0.9:
                self.arrived_at = t
                trainer.react(t, 4.0)
        return self.arrived_at is not None and t > self.arrived_at + 0.9
