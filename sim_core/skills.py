"""High-level skills of thesis sections 3.4-3.5: standing and reaching, built from controllers.py.

``WholeBody.step(data, command)`` turns a ``Command`` (where the COM and each hand should be) into
actuator controls. Standing (Fig. 3.6): joint PD toward a standing pose, a virtual COM force through
both legs with the feet as the base, and a virtual pelvis torque distributed to the hips. Reaching
(Fig. 3.7): a virtual force at each active palm through its arm (and a share through the waist).
Anti-gravity runs on every segment.
"""

from __future__ import annotations

import functools
import math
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
        self.arm_free = {s: np.array([layout.index(f"shoulder.{s}_x"), layout.index(f"shoulder.{s}_y"),
                                      layout.index(f"elbow.{s}_x")]) for s in SIDES}
        self.thighs = np.array([layout.model_body(f"thigh.{s}") for s in SIDES])
        self.mask = {name: _mask(layout, idx) for name, idx in (
            ("leg.L", layout.leg["L"]), ("leg.R", layout.leg["R"]), ("arm.L", layout.arm["L"]),
            ("arm.R", layout.arm["R"]), ("waist", layout.waist),
            ("hips", np.concatenate([layout.hip["L"], layout.hip["R"]])),
            ("legs", np.concatenate([layout.leg["L"], layout.leg["R"]])))}

    def weight_shares(self, data: mujoco.MjData) -> tuple[float, float]:
        """How the body's weight is shared between the legs (left, right), from where the COM lies
        between the two hips (each leg carries its share straight up at its hip)."""
        x = data.xpos[self.thighs, 0]
        span = x[0] - x[1]
        left = (self.kin.com[0] - x[1]) / span if abs(span) > 1e-6 else 0.5
        left = min(max(left, 0.0), 1.0)
        return left, 1.0 - left

    def step(self, data: mujoco.MjData, command: Command) -> np.ndarray:
        """Compute and write actuator controls for this tick; returns the feed-forward torques (29,) N m.

        The same torques as summing controllers.anti_gravity, com_force, world_torque and point_force
        over the legs, hips and arms (tests check this), batched into a few matrix products.
        """
        kin = self.kin.update(data)
        L, stand = self.layout, self.gains["stand"]
        tau = ctl.anti_gravity(kin)

        # Standing balance (thesis Fig. 3.6): a COM force through both legs, half each, with the foot as the
        # base of each chain; each leg carries its share of the weight straight up at its hip; the pelvis
        # is kept upright by a virtual torque that the hips share (torque distribution, Eq. 3.8).
        if command.com is None:
            mid = 0.5 * (data.geom_xpos[L.foot_geom["L"]] + data.geom_xpos[L.foot_geom["R"]])
            target = np.array([mid[0], mid[1], self.standing_com_height or kin.com[2]])
        else:
            target = np.asarray(command.com, float)
        kp = stand["com_kp"] if command.com_kp is None else command.com_kp
        kd = stand["com_kd"] if command.com_kd is None else command.com_kd
        force = 0.5 * (kp * (target - kin.com) - kd * kin.com_vel)
        tau += (kin.sub_share * (kin.lever_sub @ force) - kin.lever_com @ force) * self.mask["legs"]
        weight = L.mass * 9.81
        for side, share, thigh in zip(SIDES, self.weight_shares(data), self.thighs):
            lever = ctl.cross_rows(kin.axis, data.xpos[thigh] - kin.anchor)
            tau -= lever[:, 2] * (share * weight) * self.mask[f"leg.{side}"]
        t_pelvis = (stand["pelvis_kp"] * ctl.orientation_error(self.pelvis_upright, data.xquat[L.pelvis])
                    - stand["pelvis_kd"] * data.cvel[L.pelvis, :3])
        tau -= 0.5 * (kin.axis @ t_pelvis) * self.mask["hips"]

        # Reaching: a virtual force at each active palm, through its arm and a share through the waist.
        reach = self.gains["reach"]
        q_des = self.q_stand.copy()
        for side, hand in command.hands.items():
            free = self.arm_free[side]                      # the hand force alone moves these hinges;
            q_des[free] = kin.q[free]                       # arm twist and wrist keep springs to neutral
            palm = data.site_xpos[L.palm[side]]
            mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_SITE, L.palm[side], self._vel6, 0)
            f = hand.kp * (hand.pos - palm) + hand.kd * (hand.vel - self._vel6[3:])
            norm = math.sqrt(f @ f)
            if norm > reach["max_hand_force"]:
                f *= reach["max_hand_force"] / norm
            lever = ctl.cross_rows(kin.axis, palm - kin.anchor)
            tau += (lever @ f) * (self.mask[f"arm.{side}"] + reach["waist_share"] * self.mask["waist"])

        self.servo.command(data, q_des, tau)
        return tau


def _mask(layout: Layout, hinges: np.ndarray) -> np.ndarray:
    """1.0 on ``hinges``, 0.0 elsewhere: (29,)."""
    m = np.zeros(len(layout.hinges))
    m[hinges] = 1.0
    return m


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

