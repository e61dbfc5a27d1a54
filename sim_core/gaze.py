"""Gaze: the neck turns the head toward the ball, as people track a ball from the release to the hands.

``Watch.point`` says what a catcher looks at when (the thrower's hand, the ball from the visual reaction
on, the catch point from contact on); ``Gaze.targets(data, look_at)`` gives the neck's two hinge angles
(neck_x, neck_z) rad that point the head's forward axis (its -Y: the catcher faces -Y at rest) from the
eyes at a point, within the joints' ranges (rigs/catcher/joints.toml); ``skills.WholeBody`` makes them
the neck's PD targets, so the head turns by the neck's joint torques only. The neck's servo lags its
target by about kd / kp s (gains.toml [pd] "neck"), so the head aims at where the ball will be that much
later.

The head hangs from the torso by neck_x (about the torso's X) and then neck_z (about the head's Z), so
in the torso frame its forward axis is (sin z, -cos x cos z, -sin x cos z): a direction (dx, dy, dz)
is met by z = asin(dx) and x = atan2(-dz, -dy).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from .model import Layout

EYES = (0.0, -0.09, 0.14)   # m, the eyes in the bundled head body's frame: the front of the head sphere (catcher.xml)
HEAD_RADIUS = 0.1           # m, the bundled head sphere's radius; another body's eyes scale with its head


class Gaze:
    """Neck targets toward a point for one model and one run: ``targets(data, look_at)`` -> (neck_x,
    neck_z) rad; ``lead`` s, how far ahead along its velocity a moving point is aimed at (the neck servo's
    lag); the targets turn at most ``max_speed`` rad/s (a head turns smoothly, and a target that jumps
    would spend the neck's whole torque limit at once and jolt the body)."""

    def __init__(self, model: mujoco.MjModel, layout: Layout, kp: float, kd: float, max_speed: float):
        self.torso = layout.model_body("torso")
        self.head = layout.model_body("head")
        self.eyes = np.array(EYES) * (float(model.geom_size[model.geom("head").id, 0]) / HEAD_RADIUS)
        self.x = layout.index("neck_x")
        self.z = layout.index("neck_z")
        self.x_qpos, self.z_qpos = int(layout.qpos[self.x]), int(layout.qpos[self.z])
        self.x_range = tuple(float(v) for v in model.jnt_range[layout.jnt[self.x]])    # rad
        self.z_range = tuple(float(v) for v in model.jnt_range[layout.jnt[self.z]])
        self.lead = kd / kp
        self.max_speed = max_speed
        self.last = None                  # (t s, neck_x rad, neck_z rad) of the last targets

    def targets(self, data: mujoco.MjData, look_at: np.ndarray, velocity: np.ndarray | None = None
                ) -> tuple[float, float]:
        """(neck_x, neck_z) rad that turn the head's forward axis from its eyes toward ``look_at`` (3,) m,
        moved ``lead`` s along ``velocity`` (3,) m/s when given, clipped to the neck's ranges and to
        ``max_speed`` from the last targets (the first from the neck's present angles)."""
        point = np.asarray(look_at, float)
        if velocity is not None:
            point = point + self.lead * np.asarray(velocity, float)
        head_rot = data.xmat[self.head].reshape(3, 3)
        eyes = data.xpos[self.head] + head_rot @ self.eyes
        sight = data.xmat[self.torso].reshape(3, 3).T @ (point - eyes)       # in the torso frame
        dx, dy, dz = (sight / max(float(np.linalg.norm(sight)), 1e-9)).tolist()
        z = _clip(math.asin(max(-1.0, min(1.0, dx))), self.z_range)
        x = _clip(math.atan2(-dz, -dy), self.x_range)
        t = data.time
        if self.last is None:              # the first target turns from where the neck is
            q = data.qpos
            self.last = (t, float(q[self.x_qpos]), float(q[self.z_qpos]))
        t0, x0, z0 = self.last
        turn = self.max_speed * (t - t0)
        x, z = _clip(x, (x0 - turn, x0 + turn)), _clip(z, (z0 - turn, z0 + turn))
        self.last = (t, x, z)
        return x, z


class Watch:
    """What the head of a catcher looks at over one catch (``point``): the thrower's hand (the release
    point ``release`` (3,) m) until the visual ``reaction`` s, then the ball, and from contact on the point
    where the ball was at the first tick after it. ``layout``: the model's Layout (the ball's qpos)."""

    def __init__(self, release, reaction: float, layout: Layout):
        self.release, self.reaction = np.asarray(release, float), reaction
        self.qpos, self.dof = layout.ball_qpos, layout.ball_dof
        self.caught_at = None                                      # (3,) m, from contact on

    def point(self, data: mujoco.MjData, t: float, contact_time: float | None) -> tuple:
        """(point (3,) m, velocity (3,) m/s or None) to look at at ``t`` s, for ``Gaze.targets``;
        ``contact_time`` s of the catch's first contact or None."""
        if t < self.reaction:
            return self.release, None
        a = self.qpos
        if contact_time is None:
            return data.qpos[a:a + 3], data.qvel[self.dof:self.dof + 3]
        if self.caught_at is None:
            self.caught_at = data.qpos[a:a + 3].copy()
        return self.caught_at, None


def _clip(value: float, bounds: tuple[float, float]) -> float:
    low, high = bounds
    return low if value < low else high if value > high else value
