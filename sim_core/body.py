"""Facts of the catcher's body, read from its loaded MJCF in one place.

``body_facts(model)`` measures a model of the catcher (rigs/catcher/catcher.xml, or any MJCF with the same
body, site and geom names): shoulder positions, arm and leg segment lengths, palm half thickness, ankle
height, pelvis height and gravity (the character's mass is model.Layout.mass). ``body_facts_of(spec)``
holds those of the model of a ``bodyspec.BodySpec`` (cached per spec); ``catcher_body()`` those of the
bundled model. A body of other proportions changes the planner's reach, the controllers' arm and leg
lengths and the standing pose's height without edits elsewhere. The arms are alike and so are the
legs: the left ones are measured.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .bodyspec import BodySpec
from .model import SIDES, load_model

FLOOR_CLEARANCE = 0.002    # m, the standing pose starts this far above the floor and settles onto it
# m, the COM the planner plans with for the settled standing pose. The settled ready stance has its COM
# at about (0.0, -0.09, 0.986) m (simulation.standing_state); the planner plans before any simulation and
# the lunge holds its COM at this height, so the rounded value is kept as tuned.
STANDING_COM = np.array([0.0, -0.09, 0.99])
BUNDLED_PELVIS_HEIGHT = 0.93   # m, the bundled catcher's pelvis (hip joints) above the floor at rest


@dataclass(frozen=True)
class BodyFacts:
    """What the controllers and the planner need to know of the body, in metres unless said.

    shoulder: side -> (3,) shoulder joint centre in the rest pose (upright, the pelvis over the origin);
    upper_arm: shoulder to elbow; lower_arm: elbow to the palm's centre; palm_half_thickness: half the
    hand box's thin side; thigh: hip to knee; shin: knee to ankle; ankle_height: ankle above the sole;
    pelvis_height: the pelvis above the floor in the rest pose; gravity: (3,) m/s^2; spec: the
    bodyspec.BodySpec the model was written for; standing_com: (3,) m, the COM the planner plans with
    for the settled standing pose (STANDING_COM, its height by the pelvis height's ratio to the bundled
    one's and its forward part by the length ratio).
    """

    shoulder: dict
    upper_arm: float
    lower_arm: float
    palm_half_thickness: float
    thigh: float
    shin: float
    ankle_height: float
    pelvis_height: float
    gravity: np.ndarray
    spec: BodySpec = BodySpec.bundled()
    standing_com: np.ndarray = field(default_factory=STANDING_COM.copy)

    @property
    def scale(self) -> float:
        """l, the body's length ratio to the bundled one (height / 1.75 m; exactly 1.0 for it)."""
        return self.spec.scale

    @property
    def arm_reach(self) -> float:
        """Shoulder to palm with the arm straight (m)."""
        return self.upper_arm + self.lower_arm

    @property
    def leg_length(self) -> float:
        """Hip to ankle with the leg straight (m)."""
        return self.thigh + self.shin

    @property
    def g(self) -> float:
        """Gravity's magnitude downwards (m/s^2)."""
        return -float(self.gravity[2])

    def standing_pelvis_height(self, knee_bend_deg: float) -> float:
        """Pelvis height m to start the standing pose from: the rest height lowered by legs whose hips and
        ankles bend ``knee_bend_deg`` each (the knee twice that), plus FLOOR_CLEARANCE."""
        bend = np.radians(knee_bend_deg)
        return self.pelvis_height - self.leg_length * (1.0 - math.cos(bend)) + FLOOR_CLEARANCE


def body_facts(model: mujoco.MjModel, spec: BodySpec = BodySpec.bundled()) -> BodyFacts:
    """The BodyFacts of a model of the catcher written for ``spec``."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)

    def length(body: str) -> float:      # m, from the parent body's origin to this one's
        return float(np.linalg.norm(model.body_pos[model.body(body).id]))

    hand, foot = model.geom("hand.L").id, model.geom("foot.L").id
    pelvis_height = float(model.body_pos[model.body("pelvis").id, 2])
    standing_com = STANDING_COM * np.array([1.0, spec.scale, pelvis_height / BUNDLED_PELVIS_HEIGHT])
    return BodyFacts(
        shoulder={s: data.xpos[model.body(f"upper_arm.{s}").id].copy() for s in SIDES},
        upper_arm=length("forearm.L"),
        lower_arm=length("hand.L") + float(np.linalg.norm(model.site_pos[model.site("palm.L").id])),
        palm_half_thickness=float(model.geom_size[hand, :3].min()),
        thigh=length("shin.L"), shin=length("foot.L"),
        ankle_height=float(model.geom_size[foot, 2] - model.geom_pos[foot, 2]),
        pelvis_height=pelvis_height, gravity=model.opt.gravity.copy(), spec=spec, standing_com=standing_com)


@functools.lru_cache(maxsize=16)
def body_facts_of(spec: BodySpec) -> BodyFacts:
    """The BodyFacts of the catcher of ``spec`` (its model compiled once; read only)."""
    return body_facts(load_model(body=spec), spec)


def catcher_body() -> BodyFacts:
    """The BodyFacts of the bundled catcher (rigs/catcher/catcher.xml)."""
    return body_facts_of(BodySpec.bundled())
