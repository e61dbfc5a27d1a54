"""Reaching (thesis Fig. 3.7): a virtual force at each active palm through its arm and a share through the
waist, the elbow unfolded toward the target's distance, the forearm kept off the chest and the palm
turned toward the ball."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from . import controllers as ctl
from .body import BodyFacts
from .model import SIDES, Layout

FOREARM_SAMPLES = np.linspace(0.0, 1.0, 5)[:, None]   # where along the forearm, elbow (0) to wrist (1), its
                                                     # clearance from the torso is checked
SAMPLES = FOREARM_SAMPLES[:, 0].tolist()
CLEAR_SLACK = 1e-9   # m, what ``Reaching.surely_clear`` adds to the margin for its own rounding


class Reaching:
    """The arms of one model: ``add_reach`` adds one reaching hand's torques. ``upper_arm``: side -> the
    upper arm body id (its origin is the shoulder)."""

    def __init__(self, model: mujoco.MjModel, layout: Layout, gains: dict, kin: ctl.Kinematics,
                 facts: BodyFacts):
        self.model, self.layout, self.reach, self.kin = model, layout, gains["reach"], kin
        self._vel6 = np.zeros(6)
        self.arm_free = {s: np.array([layout.index(f"shoulder.{s}_x"), layout.index(f"shoulder.{s}_y"),
                                      layout.index(f"elbow.{s}_x")]) for s in SIDES}
        self.upper_arm = {s: layout.model_body(f"upper_arm.{s}") for s in SIDES}
        self.arm_lengths = (facts.upper_arm, facts.lower_arm)                               # m
        self.forearm = {s: layout.model_body(f"forearm.{s}") for s in SIDES}
        self.forearm_radius = float(model.geom_size[model.geom("forearm.L").id, 0])        # m
        self.torso_geom = model.geom("torso").id
        self.torso_body = model.body("torso").id
        self.torso_half = model.geom_size[self.torso_geom].copy()                          # (3,) m
        self.torso_half_list = self.torso_half.tolist()
        self.arm_chain = {s: ctl.hinge_mask(layout, layout.arm[s][:4]) for s in SIDES}   # shoulder and elbow
        waist = ctl.hinge_mask(layout, layout.waist)
        self.hand_mask = {s: ctl.hinge_mask(layout, layout.arm[s]) + self.reach["waist_share"] * waist
                          for s in SIDES}
        self.twist = {s: ctl.hinge_mask(layout, np.setdiff1d(layout.arm[s], self.arm_free[s])) for s in SIDES}

    def add_reach(self, data: mujoco.MjData, side: str, hand, q_des: np.ndarray, tau: np.ndarray) -> None:
        """Add to ``tau`` (31,) N m the torques of one reaching hand (a command.HandTarget): its virtual
        palm force through the arm and a share through the waist, then the palm-turning torque. The hand
        force alone moves the arm's free hinges and the waist (their PD targets in ``q_des`` follow them,
        so the body leans into a far reach instead of its waist spring holding it upright); arm twist and
        wrist keep springs to neutral."""
        kin, L, reach = self.kin, self.layout, self.reach
        free = self.arm_free[side]
        q_des[free] = kin.q[free]
        q_des[free[2]] = self.elbow_for(data, side, hand.pos)
        q_des[L.waist] = kin.q[L.waist]
        palm = data.site_xpos[L.palm[side]]
        mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_SITE, L.palm[side], self._vel6, 0)
        kp, kd = hand.kp, hand.kd
        goal, at = np.asarray(hand.pos, float).tolist(), palm.tolist()
        fx, fy, fz = (kp * (g - p) + kd * (u - v) for g, p, u, v in zip(
            goal, at, np.asarray(hand.vel, float).tolist(), self._vel6[3:].tolist()))   # N, the palm's spring-damper
        fx, fy, fz = self.lift_hanging_arm(data, side, at, goal[2], fx, fy, fz)
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        cap = reach["max_hand_force"] if hand.max_force is None else hand.max_force
        if norm > cap:
            scale = cap / norm
            fx, fy, fz = fx * scale, fy * scale, fz * scale
        tau += (kin.levers(palm) @ np.array([fx, fy, fz])) * self.hand_mask[side]
        if not self.surely_clear(data, side, reach["clear_margin"]):
            tau += self.torso_clearance(data, side)
        if hand.normal is not None:
            tau += (kin.axis @ self.palm_torque(data, side, hand.normal)) * self.twist[side]

    def lift_hanging_arm(self, data: mujoco.MjData, side: str, palm, target_z: float, fx: float, fy: float,
                         fz: float) -> tuple[float, float, float]:
        """The palm force (fx, fy, fz) N of ``side``, its palm at ``palm`` (x, y, z) m, raising a hanging arm
        through the front. Along an arm that hangs straight down, an upward force turns no hinge (a singular
        pose for Jacobian-transpose control): a hand at the hip whose target, at height ``target_z`` m, is
        above the shoulder stays there. People raise such an arm in front of them. So while the target is
        above the shoulder, the arm hangs within [reach] lift_hang (a cosine) of straight down and the force
        points within [reach] lift_cone (a cosine) of the arm toward the shoulder, the force's part toward
        the shoulder is added again along the torso's forward axis made square to the arm, times [reach]
        lift_share and a weight that grows from 0 at that cone to 1 with the force pointing straight at the
        shoulder."""
        reach = self.reach
        sx, sy, sz = data.xpos[self.upper_arm[side]].tolist()
        if target_z <= sz:
            return fx, fy, fz
        px, py, pz = palm
        ax, ay, az = sx - px, sy - py, sz - pz                 # m, from the palm up the arm to the shoulder
        n, f = math.sqrt(ax * ax + ay * ay + az * az), math.sqrt(fx * fx + fy * fy + fz * fz)
        if az < reach["lift_hang"] * n or f < 1e-6:
            return fx, fy, fz
        ax, ay, az = ax / n, ay / n, az / n
        toward = fx * ax + fy * ay + fz * az                   # N, the force's part toward the shoulder
        if toward <= reach["lift_cone"] * f:
            return fx, fy, fz
        r = data.xmat[self.torso_body].tolist()
        ux, uy, uz = -r[1], -r[4], -r[7]                       # the torso's forward axis, its -Y
        d = ux * ax + uy * ay + uz * az
        ux, uy, uz = ux - d * ax, uy - d * ay, uz - d * az
        m = math.sqrt(ux * ux + uy * uy + uz * uz)
        if m < 1e-6:
            return fx, fy, fz
        weight = (toward / f - reach["lift_cone"]) / (1.0 - reach["lift_cone"])
        k = reach["lift_share"] * weight * toward / m
        return fx + k * ux, fy + k * uy, fz + k * uz

    def elbow_for(self, data: mujoco.MjData, side: str, target) -> float:
        """The elbow angle rad (flexion negative) that puts the palm of ``side`` as far from its shoulder as
        ``target`` (3,) m is, by the law of cosines over the upper arm and the forearm-to-palm lengths: the
        elbow's PD target in a reach. The virtual hand force alone folds the arm against its limits when a
        ball comes overhead (a Jacobian-transpose local minimum); this target unfolds it."""
        upper, lower = self.arm_lengths
        shoulder = data.xpos[self.upper_arm[side]].tolist()
        gx, gy, gz = (t - s for t, s in zip(np.asarray(target, float).tolist(), shoulder))
        d = math.sqrt(gx * gx + gy * gy + gz * gz)
        c = min(max((upper * upper + lower * lower - d * d) / (2.0 * upper * lower), -1.0), 1.0)
        return -(math.pi - math.acos(c))

    def torso_clearance(self, data: mujoco.MjData, side: str) -> np.ndarray:
        """Torques (31,) N m on the shoulder and elbow of ``side`` from a virtual force pushing the forearm
        off the chest: where the forearm capsule comes within ``[reach] clear_margin`` m of the torso box
        (its nearest of five points from elbow to wrist), a force of ``clear_kp`` N/m times the shortfall
        pushes that point straight away from the box. The hand force steers only the palm, and a palm
        rising in front of the chest would otherwise swing its elbow in through the torso. Returns 0.0 when
        the forearm is clear (``add_reach`` skips it when ``surely_clear``)."""
        reach = self.reach
        elbow, wrist = data.xpos[self.forearm[side]], data.xpos[self.layout.hand[side]]
        points = elbow + FOREARM_SAMPLES * (wrist - elbow)                             # (5, 3) m
        frame = data.geom_xmat[self.torso_geom].reshape(3, 3)
        local = (points - data.geom_xpos[self.torso_geom]) @ frame                      # (5, 3) m, box frame
        excess = np.abs(local) - self.torso_half
        outside = np.linalg.norm(np.maximum(excess, 0.0), axis=1)
        gap = outside + np.minimum(excess.max(axis=1), 0.0) - self.forearm_radius       # (5,) m, signed
        k = int(np.argmin(gap))
        shortfall = reach["clear_margin"] - gap[k]
        if shortfall <= 0.0:
            return 0.0
        if outside[k] > 0.0:
            away = (local[k] - np.clip(local[k], -self.torso_half, self.torso_half)) / outside[k]
        else:
            away = np.zeros(3)
            axis = int(np.argmax(excess[k]))
            away[axis] = 1.0 if local[k, axis] >= 0.0 else -1.0
        force = reach["clear_kp"] * shortfall * (frame @ away)                          # (3,) N
        return (self.kin.levers(points[k]) @ force) * self.arm_chain[side]

    def surely_clear(self, data: mujoco.MjData, side: str, margin: float) -> bool:
        """Whether the forearm of ``side`` is clear of the torso box by more than ``margin`` m (plus
        CLEAR_SLACK) at all of its FOREARM_SAMPLES points, judged cheaply from below: a point's gap to the
        box is at least its largest per-axis excess in the box frame less the forearm radius. When this is
        True ``torso_clearance`` gives 0.0 (the forearm is clear most of the time)."""
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = data.geom_xmat[self.torso_geom].tolist()    # row-major (3, 3)
        cx, cy, cz = data.geom_xpos[self.torso_geom].tolist()
        ex, ey, ez = data.xpos[self.forearm[side]].tolist()
        wx, wy, wz = data.xpos[self.layout.hand[side]].tolist()
        ex, ey, ez, wx, wy, wz = ex - cx, ey - cy, ez - cz, wx - cx, wy - cy, wz - cz
        e0, e1, e2 = ex * r0 + ey * r3 + ez * r6, ex * r1 + ey * r4 + ez * r7, ex * r2 + ey * r5 + ez * r8
        w0, w1, w2 = wx * r0 + wy * r3 + wz * r6, wx * r1 + wy * r4 + wz * r7, wx * r2 + wy * r5 + wz * r8
        d0, d1, d2 = w0 - e0, w1 - e1, w2 - e2                                     # box frame, m
        h0, h1, h2 = self.torso_half_list
        least = margin + self.forearm_radius + CLEAR_SLACK
        for s in SAMPLES:
            if abs(e0 + s * d0) - h0 <= least and abs(e1 + s * d1) - h1 <= least and abs(e2 + s * d2) - h2 <= least:
                return False
        return True

    def palm_torque(self, data: mujoco.MjData, side: str, normal: np.ndarray) -> np.ndarray:
        """Virtual torque (3,) N m on the hand turning its palm (the hand box's thin axis, either face)
        toward ``normal`` (3,), realised through the arm's twist and wrist hinges as tau_j = w_j . T."""
        body = self.layout.hand[side]
        r = data.xmat[body].tolist()
        ax, ay, az = r[0], r[3], r[6]                      # the hand box's thin axis, world frame
        nx, ny, nz = (float(v) for v in normal)
        if ax * nx + ay * ny + az * nz < 0:
            ax, ay, az = -ax, -ay, -az
        kp, kd = self.reach["palm_kp"], self.reach["palm_kd"]
        wx, wy, wz = data.cvel[body, :3].tolist()
        return np.array([kp * (ay * nz - az * ny) - kd * wx, kp * (az * nx - ax * nz) - kd * wy,
                         kp * (ax * ny - ay * nx) - kd * wz])
