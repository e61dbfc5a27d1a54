"""Balance of the standing catcher (thesis Fig. 3.6): the COM force through both legs, each leg's share of
the weight, the pelvis kept upright, and the COM's capture point."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from . import controllers as ctl
from .feet import Feet
from .model import SIDES, Layout


class Balance:
    """Standing and its measures for one model: ``double_stance`` gives the legs' torques with both feet
    down. ``standing_com_height`` m is the settled standing pose's COM height (set by the simulation; None
    until then). Within a tick (``begin_tick`` .. ``end_tick``) the pelvis heading is read once."""

    def __init__(self, layout: Layout, gains: dict, kin: ctl.Kinematics, feet: Feet, g: float):
        self.layout, self.stand, self.kin, self.feet, self.g = layout, gains["stand"], kin, feet, g
        self.standing_com_height = None   # m
        self.thighs = np.array([layout.model_body(f"thigh.{s}") for s in SIDES])
        self.ankle = {s: (layout.index(f"ankle.{s}_x"), layout.index(f"ankle.{s}_y")) for s in SIDES}
        self.legs = ctl.hinge_mask(layout, np.concatenate([layout.leg["L"], layout.leg["R"]]))
        self.hips = ctl.hinge_mask(layout, np.concatenate([layout.hip["L"], layout.hip["R"]]))
        # per hinge: which leg it belongs to (0 left, 1 right, 2 neither) and that leg's hip (thigh body)
        self.leg_of = np.full(len(layout.hinges), 2)
        for i, side in enumerate(SIDES):
            self.leg_of[layout.leg[side]] = i
        self.hip_xy = ctl.rows6(self.thighs[np.minimum(self.leg_of, 1)])[:2]     # see Kinematics.lever_z
        self._yaw = None                   # the pelvis heading of this tick (rad)
        self._upright = np.zeros(4)        # the pelvis's target orientation (wxyz), rewritten per call

    def begin_tick(self, data: mujoco.MjData) -> None:
        """Read this tick's pelvis heading once."""
        self._yaw = self.yaw(data)

    def end_tick(self) -> None:
        self._yaw = None

    def heading(self, data: mujoco.MjData) -> float:
        """The pelvis heading rad (``yaw``), within a tick the one read at its start."""
        return self._yaw if self._yaw is not None else self.yaw(data)

    def weight_shares(self, data: mujoco.MjData, point=None) -> tuple[float, float]:
        """How the body's weight is shared between the legs (left, right), from where ``point`` (2,) m
        (default the COM) lies between the two hips along the line joining them (each leg carries its
        share straight up at its hip). The line, not the world X axis: a turned body has its hips apart
        along any direction."""
        (lx, ly, _), (rx, ry, _) = data.xpos[self.thighs[0]].tolist(), data.xpos[self.thighs[1]].tolist()
        cx, cy = self.kin.com.tolist()[:2] if point is None else (float(point[0]), float(point[1]))
        sx, sy = lx - rx, ly - ry
        span2 = sx * sx + sy * sy
        left = ((cx - rx) * sx + (cy - ry) * sy) / span2 if span2 > 1e-12 else 0.5
        left = min(max(left, 0.0), 1.0)
        return left, 1.0 - left

    def capture_point(self) -> tuple[float, float]:
        """(x, y) m where the COM would come to rest over a point foot: COM + velocity * sqrt(h / g)."""
        (cx, cy, cz), (vx, vy, _) = self.kin.com.tolist(), self.kin.com_vel.tolist()
        lead_time = math.sqrt(max(cz, 0.5) / self.g)
        return cx + vx * lead_time, cy + vy * lead_time

    def yaw(self, data: mujoco.MjData) -> float:
        """Heading rad of the pelvis about +Z (0 faces -Y; positive turns the face toward +X): the pelvis's
        forward axis R (0, -1, 0) is (-R01, -R11, -R21)."""
        r = data.xmat[self.layout.pelvis]
        return math.atan2(-float(r[1]), float(r[4]))

    def pelvis_torque(self, data: mujoco.MjData, yaw: float, kp: float, kd: float,
                      yaw_scale: float = 1.0) -> np.ndarray:
        """Virtual pelvis torque (3,) N m toward upright at heading ``yaw`` (the torque distribution's input);
        its vertical (turning) part is scaled by ``yaw_scale`` so a stance foot is not spun on the floor."""
        half = 0.5 * yaw
        target = self._upright
        target[0], target[3] = math.cos(half), math.sin(half)
        ex, ey, ez = ctl.orientation_error(target, data.xquat[self.layout.pelvis]).tolist()
        wx, wy, wz = data.cvel[self.layout.pelvis, :3].tolist()
        return np.array([kp * ex - kd * wx, kp * ey - kd * wy, (kp * ez - kd * wz) * yaw_scale])

    def clip_ankle(self, tau: np.ndarray, side: str, load: float) -> None:
        """Keep the ankle torques of ``side`` in ``tau`` (31,) N m within what a sole carrying ``load`` N
        can give: the centre of pressure stays under the foot."""
        for j, reach in zip(self.ankle[side], self.feet.sole_reach):
            tau[j] = min(max(float(tau[j]), -load * reach), load * reach)

    def com_target(self, data: mujoco.MjData, command, height: float | None) -> tuple[float, float, float]:
        """Where (3,) m the standing COM force pulls: ``command.com`` if it lies over the feet, else the
        middle of the soles (leaning over to a walk's target within reach), at ``height`` m (None: the
        standing height)."""
        kin, L, margin = self.kin, self.layout, self.stand["lean_margin"]
        (lx, ly, _), (rx, ry, _) = data.geom_xpos[L.foot_geom["L"]].tolist(), data.geom_xpos[L.foot_geom["R"]].tolist()
        mid = (0.5 * (lx + rx), 0.5 * (ly + ry))              # m, between the soles
        if command.com is None:
            goal = mid
            if command.walk_to is not None and self.feet.over(data, command.walk_to, margin=margin):
                goal = tuple(float(v) for v in command.walk_to)    # lean the COM over to the walk's target
            return (goal[0], goal[1], height or self.standing_com_height or float(kin.com[2]))
        target = tuple(float(v) for v in command.com)
        if not self.feet.inside(data, target, margin=margin):
            target = (*mid, target[2])         # a COM target outside the feet would topple the catcher
        return target

    def double_stance(self, data: mujoco.MjData, command, facing: float | None, height: float | None,
                      gait) -> np.ndarray:
        """Leg torques (31,) of standing (thesis Fig. 3.6): a COM force through both legs, half each, with
        the foot as the base of each chain; each leg carries its share of the weight straight up at its
        hip; the pelvis kept upright, facing ``facing`` rad (None: 0), by a virtual torque the hips share
        (torque distribution, Eq. 3.8). The horizontal COM force is capped so the feet do not slide on the
        floor. ``height``: m the COM holds (None: standing height); ``gait`` (locomotion.Gait) gives the
        COM gains of standing between the steps of a walk."""
        kin, L, stand = self.kin, self.layout, self.stand
        target = self.com_target(data, command, height)
        yaw = facing if facing is not None else 0.0
        kp, kd = command.com_gains or (stand["com_kp"], stand["com_kd"])
        walk = command.walk_to is not None or command.heading is not None
        if walk:
            # standing between steps of a walk: face where the feet face (twisting the pelvis against
            # them spins the feet on the floor), with the walk's own COM gains for coming to rest
            yaw, kp, kd = self.feet.yaw(data), gait.rest_com_kp, gait.rest_com_kd
        fx, fy, fz = (kp * (g - c) - kd * v for g, c, v in zip(target, kin.com.tolist(), kin.com_vel.tolist()))
        limit = stand["max_shift_force"] * L.mass * self.g        # feet that would slide cannot move the COM
        horizontal = math.hypot(fx, fy)
        if horizontal > limit:
            scale = limit / horizontal
            fx, fy = fx * scale, fy * scale
        force = np.array([fx * 0.5, fy * 0.5, fz * 0.5])
        tau = (kin.sub_share * (kin.lever_sub @ force) - kin.lever_com @ force) * self.legs
        # each leg's share of the weight straight up at its hip: w_j . ((p - a_j) x z) for a vertical force
        weight = L.mass * self.g
        # during a walk the legs share the weight by where the capture point lies, not the COM: the
        # centre of pressure then sits ahead of a moving COM and brings it to rest
        left, right = self.weight_shares(data, self.capture_point() if walk else None)
        support = np.array([left * weight, right * weight, 0.0]).take(self.leg_of)      # N per hinge
        tau -= kin.lever_z(data.xpos.ravel().take(self.hip_xy)) * support
        t_pelvis = self.pelvis_torque(data, yaw, stand["pelvis_kp"], stand["pelvis_kd"])
        tau -= 0.5 * (kin.axis @ t_pelvis) * self.hips
        if walk:   # each ankle can only push as far as its sole reaches under its share of the weight
            for side, share in zip(SIDES, (left, right)):
                self.clip_ankle(tau, side, share * weight)
        return tau
