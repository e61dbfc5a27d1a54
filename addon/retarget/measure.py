"""The body of a rig: segment lengths and height measured through its bone map. No bpy here.

``apply.rig_points`` reads the points of a rig (in its catcher frame's axes, metres); ``measure`` turns
them into lengths, ``body_spec`` into the ``sim_core.bodyspec.BodySpec`` the catch is simulated with, so
the simulated character has the rig's own proportions and the retarget needs no lean.

Definitions (the heads of the mapped bones are the joints, as the bone maps put them, see
rigs/bonemaps/README.md):

- ``upper_arm`` shoulder to elbow, ``forearm`` elbow to wrist, ``thigh`` hip to knee, ``shin`` knee to
  ankle: distances between the joints, the mean of the left and the right side;
- ``hand``: wrist to the farthest bone point of the hand (the fingertips): the bones that start at the
  wrist and all their children;
- ``shoulder_width`` and ``hip_width``: shoulder joint to shoulder joint, hip joint to hip joint;
- ``trunk``: the hips' midpoint to the shoulders' midpoint; ``neck``: the shoulders' midpoint to the
  head bone's joint;
- ``height``: vertex to sole standing: the highest point of the head's bones (the bones that start at
  the head joint and their children) above the hips, plus thigh and shin, plus the ankle above the lowest
  point of its foot's bones (likewise from the ankle). For a rig standing straight this is the head's top
  above the lowest foot point; the legs are taken along their bones so that a rest pose with splayed
  legs (a BVH import's) still gives the standing height. ``sole`` is that lowest foot point.
- ``foot`` is not measured: rigs rarely have a bone at the heel, so it comes from the height (Winter).

A measured length that BodySpec finds implausible for the height is left to Winter (``body_spec``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...sim_core.bodyspec import BMI, HEIGHT_RANGE, PLAUSIBLE, SEGMENTS, BodySpec, winter

SIDES = ("L", "R")
MEASURED = tuple(n for n in SEGMENTS if n != "foot")    # the BodySpec lengths a rig gives
MIN_SEGMENT = 0.005     # m: a measured length below this means two mapped joints sit at one place

CHAINS = {"upper_arm": ("upper_arm", "forearm"), "forearm": ("forearm", "hand"),
          "thigh": ("thigh", "shin"), "shin": ("shin", "foot")}


class RigBodyError(ValueError):
    """A rig whose measured body cannot be simulated; the message names the bones or the value."""


@dataclass(frozen=True)
class RigPoints:
    """Points of a rig, metres, in axes with Z up and the rig's left side +X (any origin).

    joints: body name -> (3,) head of its mapped bone; bones: body name -> the rig bone's name (for
    messages); head, hands, feet: (N, 3) heads and tails of the bones that start at the head joint, a
    wrist or an ankle and of all their children (hands and feet: side -> array)."""

    joints: dict
    bones: dict
    head: np.ndarray
    hands: dict = field(default_factory=dict)
    feet: dict = field(default_factory=dict)


@dataclass(frozen=True)
class RigMeasure:
    """What ``measure`` found: ``lengths`` field -> m (the BodySpec's MEASURED fields), ``height`` m
    (vertex to sole, standing), ``sole`` m (z of the lowest foot point in the points' axes)."""

    lengths: dict
    height: float
    sole: float


def _distance(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a, float) - np.asarray(b, float)))


def _span(a: str, b: str, points: RigPoints, what: str) -> float:
    """m between the joints of bodies ``a`` and ``b``; RigBodyError naming both bones if they coincide."""
    d = _distance(points.joints[a], points.joints[b])
    if d < MIN_SEGMENT:
        raise RigBodyError(f"the bones '{points.bones[a]}' ({a}) and '{points.bones[b]}' ({b}) start "
                           f"{d * 1000:.1f} mm apart, so the {what} has no length")
    return d


def _midpoint(points: RigPoints, body: str) -> np.ndarray:
    return (np.asarray(points.joints[f"{body}.L"], float) + np.asarray(points.joints[f"{body}.R"], float)) / 2.0


def measure(points: RigPoints) -> RigMeasure:
    """Segment lengths, height and sole of a rig (see the module docstring); RigBodyError for a segment
    of zero length or a rig whose head is not above its hips."""
    j = {k: np.asarray(v, float) for k, v in points.joints.items()}
    lengths = {}
    for name, (bone, child) in CHAINS.items():
        lengths[name] = float(np.mean([_span(f"{bone}.{s}", f"{child}.{s}", points, name.replace("_", " "))
                                        for s in SIDES]))
    hands = []
    for side in SIDES:
        wrist = j[f"hand.{side}"]
        tips = np.asarray(points.hands.get(side, np.empty((0, 3))), float).reshape(-1, 3)
        reach = float(np.max(np.linalg.norm(tips - wrist, axis=1))) if len(tips) else 0.0
        if reach < MIN_SEGMENT:
            raise RigBodyError(f"the hand bone '{points.bones[f'hand.{side}']}' (hand.{side}) has no length")
        hands.append(reach)
    lengths["hand"] = float(np.mean(hands))
    lengths["shoulder_width"] = _span("upper_arm.L", "upper_arm.R", points, "shoulder width")
    lengths["hip_width"] = _span("thigh.L", "thigh.R", points, "hip width")
    shoulders, hips = _midpoint(points, "upper_arm"), _midpoint(points, "thigh")
    lengths["trunk"] = _distance(shoulders, hips)
    lengths["neck"] = _distance(j["head"], shoulders)
    for name in ("trunk", "neck"):
        if lengths[name] < MIN_SEGMENT:
            raise RigBodyError(f"the {name} of the rig has no length: check the bones mapped to head, "
                               "upper_arm.L/R and thigh.L/R")
    top = float(np.max(np.vstack([points.head.reshape(-1, 3), j["head"][None]])[:, 2]))
    feet = [np.vstack([np.asarray(points.feet.get(s, np.empty((0, 3))), float).reshape(-1, 3), j[f"foot.{s}"][None]])
            for s in SIDES]
    sole = float(min(f[:, 2].min() for f in feet))
    ankle = float(np.mean([j[f"foot.{s}"][2] - f[:, 2].min() for s, f in zip(SIDES, feet)]))
    height = (top - hips[2]) + lengths["thigh"] + lengths["shin"] + ankle
    if not top - hips[2] > 0:
        raise RigBodyError(f"the rig's head ('{points.bones['head']}') is not above its hips")
    return RigMeasure(lengths=lengths, height=height, sole=sole)


def default_mass(height: float) -> float:
    """kg: a rig has no mass; BMI 22 x height^2 (height in m), rounded to 0.1 kg."""
    return round(BMI * height * height, 1)


def body_spec(m: RigMeasure, *, height: float | None = None, mass: float | None = None):
    """The BodySpec of a measured rig. ``height`` (m) overrides the measured height and scales every
    measured length with it (the rig's proportions stay); ``mass`` (kg) overrides BMI 22. A length outside
    BodySpec's plausible range for the height (a mocap skeleton's stub of a hand, its hip joints set wide)
    is left to Winter (source "winter"; ``implausible`` lists them). ValueError (BodySpec's, naming the
    field and its allowed range) if the height or mass is out of range or the head is left too small."""
    h = m.height if height is None else float(height)
    k = h / m.height
    lengths = {name: round(k * v, 4) for name, v in m.lengths.items()}
    source = {name: "rig" for name in lengths}
    for name in implausible(lengths, h):
        del lengths[name]
        source[name] = "winter"
    source.update(height="rig" if height is None else "user", mass="default" if mass is None else "user",
                  foot="winter")
    return BodySpec(height=round(h, 4), mass=default_mass(h) if mass is None else float(mass), **lengths,
                    source=source)


def implausible(lengths: dict, height: float) -> list:
    """The fields of ``lengths`` (field -> m) outside BodySpec's plausible range for ``height`` m."""
    if not HEIGHT_RANGE[0] <= height <= HEIGHT_RANGE[1]:
        return []                   # the height itself is refused, with its own message
    out = []
    for name, value in lengths.items():
        lo, hi = (f * winter(name, height) for f in PLAUSIBLE[name])
        if not round(lo, 3) <= value <= round(hi, 3):
            out.append(name)
    return out
