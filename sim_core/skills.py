"""High-level skills of thesis sections 3.4-3.5: standing and reaching, built from controllers.py.

``WholeBody.step(data, command)`` turns a ``Command`` (where the COM and each hand should be) into
actuator controls. Standing (Fig. 3.6): joint PD toward a standing pose, a virtual COM force through
both legs with the feet as the base, and a virtual pelvis torque distributed to the hips. Reaching
(Fig. 3.7): a virtual force at each active palm through its arm (and a share through the waist).
Anti-gravity runs on every segment.
"""

from __future__ import annotations

import functools
import tomllib
from dataclasses import dataclass, field

import mujoco
import numpy as np

from . import controllers as ctl
from .model import RIGS, SIDES, Layout

GAINS_TOML = RIGS / "catcher" / "gains.toml"


@functools.lru_cache(maxsize=4)
def load_gains(path: str = str(GAINS_TOML)) -> dict:
    """The gains table (see rigs/catcher/gains.toml)."""
    with open(path, "rb") as f:
        return tomllib.load(f)


def joint_of(hinge: str) -> str:
    """'hip.L_x' -> 'hip.L': the joint a hinge belongs to."""
    return hinge.rsplit("_", 1)[0]


@dataclass
class HandTarget:
    """Where one palm should be: pos (3,) m, vel (3,) m/s, and the virtual spring kp N/m, kd N s/m."""

    pos: np.ndarray
    vel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    kp: float = 300.0
    kd: float = 30.0


@dataclass
class Command:
    """What the skills should achieve this tick.

    com: (3,) m target COM (None: over the middle of the feet at standing height). com_kp, com_kd:
    None for the standing gains. hands: side -> HandTarget for the hands that reach; others rest.
    """

    com: np.ndarray | None = None
    com_kp: float | None = None
    com_kd: float | None = None
    hands: dict = field(default_factory=dict)


class WholeBody:
    """Standing and reaching for the catcher, as joint PD targets plus feed-forward torques."""

    def __init__(self, model: mujoco.MjModel, layout: Layout, gains: dict | None = None):
        self.model, self.layout = model, layout
        self.gains = gains or load_gains()
        self.kin = ctl.Kinematics(model, layout)
        self.servo = ctl.Servo(model, layout)
        pd = self.gains["pd"]
        kp = np.array([pd[joint_of(h)][0] for h in layout.hinges])
        kd = np.array([pd[joint_of(h)][1] for h in layout.hinges])
        self.servo.set_gains(kp, kd)
        self.q_stand = standing_pose(layout, self.gains["stand"]["knee_bend_deg"])
        self.pelvis_upright = np.array([1.0, 0.0, 0.0, 0.0])
        self.standing_com_height = None   # measured after settling, see settle()
        self._vel6 = np.zeros(6)

    def feet_centre(self, data: mujoco.MjData) -> np.ndarray:
        """Middle of the two feet's soles (3,) m, z = 0."""
        L = self.layout
        mid = 0.5 * (data.geom_xpos[L.foot_geom["L"]] + data.geom_xpos[L.foot_geom["R"]])
        return np.array([mid[0], mid[1], 0.0])

    def weight_support(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """The body's weight shared between the legs (left, right), each force (3,) N along the line
        from its ankle to the COM, so carrying the weight needs no ankle torque; the shares are those
        whose sideways parts cancel (the COM's position between the ankles)."""
        L, com = self.layout, self.kin.com
        rel = [com - data.xpos[L.foot[s]] for s in SIDES]
        lever = [r[0] / max(r[2], 0.3) for r in rel]          # sideways lean of each leg line
        span = lever[1] - lever[0]
        share_left = float(np.clip(lever[1] / span, 0.0, 1.0)) if abs(span) > 1e-6 else 0.5
        weight = L.mass * 9.81
        return tuple(share * weight * r / max(r[2], 0.3) for share, r in zip((share_left, 1 - share_left), rel))

    def step(self, data: mujoco.MjData, command: Command) -> np.ndarray:
        """Compute and write actuator controls for this tick; returns the feed-forward torques (29,) N m."""
        kin = self.kin.update(data)
        L, g = self.layout, self.gains
        stand = g["stand"]
        tau = ctl.anti_gravity(kin)

        # Standing balance: a COM force through both legs (each foot carries half), pelvis kept upright.
        target = self.feet_centre(data) if command.com is None else np.asarray(command.com, float)
        if command.com is None or not np.isfinite(target[2]):
            target = np.array([target[0], target[1], self.standing_com_height or kin.com[2]])
        kp = stand["com_kp"] if command.com_kp is None else command.com_kp
        kd = stand["com_kd"] if command.com_kd is None else command.com_kd
        force = ctl.pd_force(kp, kd, target, kin.com, np.zeros(3), kin.com_vel)
        for side, support in zip(SIDES, self.weight_support(data)):
            tau += ctl.com_force(kin, 0.5 * force + support, L.leg[side])
        pelvis_quat = data.xquat[L.pelvis]
        pelvis_omega = data.cvel[L.pelvis, :3]
        t_pelvis = (stand["pelvis_kp"] * ctl.orientation_error(self.pelvis_upright, pelvis_quat)
                    - stand["pelvis_kd"] * pelvis_omega)
        for side in SIDES:
            tau += ctl.world_torque(kin, -0.5 * t_pelvis, L.hip[side])

        # Reaching: a virtual force at each active palm, through its arm and a share through the waist.
        reach = g["reach"]
        q_des = self.q_stand.copy()
        for side, hand in command.hands.items():
            q_des[L.arm[side]] = kin.q[L.arm[side]]      # a reaching arm is moved by its hand force alone
            palm = data.site_xpos[L.palm[side]]
            mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_SITE, L.palm[side], self._vel6, 0)
            vel = self._vel6[3:]
            f = ctl.pd_force(hand.kp, hand.kd, hand.pos, palm, hand.vel, vel)
            norm = np.linalg.norm(f)
            if norm > reach["max_hand_force"]:
                f *= reach["max_hand_force"] / norm
            tau += ctl.point_force(kin, palm, f, L.arm[side])
            tau += reach["waist_share"] * ctl.point_force(kin, palm, f, L.waist)

        self.servo.command(data, q_des, tau)
        return tau


def standing_pose(layout: Layout, knee_bend_deg: float) -> np.ndarray:
    """Hinge angles (29,) rad of the standing pose: upright, knees slightly bent, feet flat, arms down."""
    q = np.zeros(len(layout.hinges))
    a = np.radians(knee_bend_deg)
    for side in SIDES:
        q[layout.index(f"hip.{side}_x")] = -a
        q[layout.index(f"knee.{side}_x")] = 2 * a
        q[layout.index(f"ankle.{side}_x")] = -a
        q[layout.index(f"elbow.{side}_x")] = -0.3
    return q

