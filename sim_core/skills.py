"""High-level skills of thesis sections 3.4-3.5: standing, stepping and reaching, built from controllers.py.

``WholeBody.step(data, command)`` turns a ``Command`` (where the COM and each hand should be) into
actuator controls. It coordinates three parts, each owning its state: ``balance.Balance`` (standing,
Fig. 3.6: joint PD toward a standing pose, a virtual COM force through both legs with the feet as the
base, and a virtual pelvis torque distributed to the hips), ``stepping.Stepping`` (when and where to step,
the swing and stance legs while walking) and ``reaching.Reaching`` (Fig. 3.7: a virtual force at each
active palm through its arm and a share through the waist); ``feet.Feet`` holds the feet's geometry.
Anti-gravity runs on every segment; ``gaze.Gaze`` turns the neck's PD targets toward what the head looks at.
"""

from __future__ import annotations

import functools
import tomllib

import mujoco
import numpy as np

from . import controllers as ctl
from .balance import Balance
from .body import body_facts
from .bodyspec import BodySpec, scaled_gains
from .command import Command
from .feet import Feet
from .gaze import Gaze
from .model import RIGS, SIDES, Layout
from .reaching import Reaching
from .stepping import Stepping

GAINS_TOML = RIGS / "catcher" / "gains.toml"


@functools.lru_cache(maxsize=4)
def load_gains(path: str = str(GAINS_TOML)) -> dict:
    """The gains table (see rigs/catcher/gains.toml)."""
    with open(path, "rb") as f:
        return tomllib.load(f)


def joint_of(hinge: str) -> str:
    """'hip.L_x' -> 'hip.L': the joint a hinge belongs to."""
    return hinge.rsplit("_", 1)[0]


class WholeBody:
    """Standing, stepping, walking and reaching for the catcher, as joint PD targets plus feed-forward
    torques; ``step(data, command)`` once per controller tick. ``ready``: stand in the catcher's ready
    stance, feet apart (gains.toml [stand] ready_abduction_deg), instead of the plain standing pose.
    Parts: ``feet``, ``balance``, ``stepping`` (its ``stepper`` machine also as ``stepper``),
    ``reaching`` and ``gaze``; ``facts`` the model's body.BodyFacts. ``body``: the bodyspec.BodySpec the
    model was written for; ``gains`` are already scaled for it (None: the gains file's, scaled here)."""

    def __init__(self, model: mujoco.MjModel, layout: Layout, gains: dict | None = None, ready: bool = False,
                 body: BodySpec = BodySpec.bundled()):
        self.model, self.layout = model, layout
        self.gains = gains or scaled_gains(load_gains(), body)
        self.facts = body_facts(model, body)
        self.kin = ctl.Kinematics(model, layout)
        self.servo = ctl.Servo(model, layout)
        pd = self.gains["pd"]
        kp = np.array([pd[joint_of(h)][0] for h in layout.hinges])
        kd = np.array([pd[joint_of(h)][1] for h in layout.hinges])
        self.servo.set_gains(kp, kd)
        stand = self.gains["stand"]
        self.q_stand = standing_pose(layout, stand["knee_bend_deg"], stand["ready_abduction_deg"] if ready else 0.0)
        self.feet = Feet(model, layout)
        self.balance = Balance(layout, self.gains, self.kin, self.feet, self.facts.g)
        self.stepping = Stepping(layout, self.gains, self.kin, self.servo, self.feet, self.balance, self.facts)
        self.reaching = Reaching(model, layout, self.gains, self.kin, self.facts)
        self.gaze = Gaze(model, layout, *pd["neck"], self.gains["gaze"]["max_speed"])
        self.stepper = self.stepping.stepper

    @property
    def standing_com_height(self) -> float | None:
        """m, the settled standing pose's COM height (set by the simulation)."""
        return self.balance.standing_com_height

    @standing_com_height.setter
    def standing_com_height(self, height: float | None) -> None:
        self.balance.standing_com_height = height

    @property
    def upper_arm(self) -> dict:
        """side -> upper arm body id (its origin is the shoulder)."""
        return self.reaching.upper_arm

    def capture_point(self) -> tuple[float, float]:
        """(x, y) m where the COM would come to rest over a point foot (``Balance.capture_point``)."""
        return self.balance.capture_point()

    def yaw(self, data: mujoco.MjData) -> float:
        """Heading rad of the pelvis (``Balance.yaw``)."""
        return self.balance.yaw(data)

    def track_slip(self, data: mujoco.MjData, planted: dict, slips: list) -> None:
        """Stance-foot slip of the step under way into ``slips`` (``Feet.track_slip``)."""
        self.feet.track_slip(data, self.stepper, planted, slips)

    def step(self, data: mujoco.MjData, command: Command) -> np.ndarray:
        """Compute and write actuator controls for this tick; returns the feed-forward torques (31,) N m.

        The same torques as summing controllers.anti_gravity, com_force, world_torque and point_force
        over the legs, hips and arms (tests check this), batched into a few matrix products.
        """
        kin = self.kin.update(data)
        stepping = self.stepping
        stepping.use_gait(command.hurry)
        self.feet.begin_tick(data)                  # the feet's box and the pelvis heading, read once
        self.balance.begin_tick(data)
        try:
            tau = ctl.anti_gravity(kin)
            q_des = self.q_stand.copy()
            walking = stepping.walk_state(data, command)
            if self.stepper.state == "double":
                tau += self.balance.double_stance(data, command, stepping.target_yaw, stepping.lunge_height,
                                                  stepping.gait)
                if stepping.lunge_legs is not None:
                    q_des[stepping.legs] = stepping.lunge_legs
            else:
                tau += stepping.single_stance(data, walking, q_des)
            for side, hand in command.hands.items():
                self.reaching.add_reach(data, side, hand, q_des, tau)
            if command.look_at is not None:
                q_des[self.gaze.x], q_des[self.gaze.z] = self.gaze.targets(data, *command.look_at)
        finally:
            self.feet.end_tick()
            self.balance.end_tick()
        self.servo.command(data, q_des, tau)
        return tau


def standing_pose(layout: Layout, knee_bend_deg: float, abduction_deg: float = 0.0) -> np.ndarray:
    """Hinge angles (31,) rad of the standing pose: upright, knees slightly bent, feet flat, arms down;
    each hip abducted by ``abduction_deg`` (the feet apart, a wider, readier stance)."""
    q = np.zeros(len(layout.hinges))
    a = np.radians(knee_bend_deg)
    b = np.radians(abduction_deg)
    for side in SIDES:
        out = -b if side == "L" else b          # _y positive tips a downward segment to the right (-X)
        q[layout.index(f"hip.{side}_x")] = -a
        q[layout.index(f"hip.{side}_y")] = out
        q[layout.index(f"ankle.{side}_y")] = -out
        q[layout.index(f"knee.{side}_x")] = 2 * a
        q[layout.index(f"ankle.{side}_x")] = -a
        q[layout.index(f"elbow.{side}_x")] = -0.3
    return q

