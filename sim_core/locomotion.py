"""Walking (thesis sections 3.2.1-3.2.2 and 3.3): stance/swing states, foot placement, swing and stance legs.

``Stepper`` keeps the stance/swing state machine (double, left or right stance, the phase parameter
phi = t / T) and, while a step is under way, computes the legs' part of the controls:
  - swing leg: the landing point from the inverted pendulum (Eq. 3.5) on top of the desired velocity,
    a Catmull-Rom path through lift-off, a mid-point at step height and the landing point, and analytic
    inverse kinematics of the two-link leg (hip, knee), foot kept flat; PD servos track the angles;
  - stance leg: the virtual COM force (Eq. 3.6) through the stance chain with the foot as its base, the
    body's weight carried at the stance hip, and the virtual pelvis torque given to the stance hip
    (torque distribution, Eq. 3.8: tau_stance = -tau_pelvis - tau_swing).
Directions are in the heading frame: forward is the catcher's facing direction (-Y when heading is 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .body import BodyFacts, catcher_body
from .model import SIDES


@dataclass(frozen=True)
class Gait:
    """Gait parameters (rigs/catcher/gains.toml [walk]).

    step_time s, step_height m, stance_width m (between the feet), speed m/s (largest walking speed), speed_gain
    1/s (desired speed per metre to go), feedback_forward and feedback_lateral s (the landing point moves by
    these times the velocity error v - v_desired, forward and sideways, on top of the inverted-pendulum step:
    placed farther to slow down, nearer to speed up), swing_lead (how far ahead on its path, as a fraction of
    the step, the swing foot is aimed, to make up for tracking lag), lift_lead (the share of that lead also
    given to the foot's height: below 1 the foot stays up longer and sets down nearer its landing point instead
    of short of it), lift_first (the share of a commanded step, a lunge's, in which the foot only lifts before
    it also moves toward its landing point: the lunging foot still carries weight as its step begins and is
    otherwise drawn along the floor; the steps of a walk and of balance keep moving from the start, which their
    timing needs), set_down (the share at the end of a commanded step in which its foot only comes down: its
    path to the landing point ends that much earlier) and glide_slope (a commanded step's foot is kept at least
    this many times its horizontal distance from the landing point above the floor, up to step_height: a foot
    lagging its path comes down onto the landing point instead of skimming along the floor to it), com_kd N s/m
    (stance COM velocity force), com_kp N/m (stance COM height), pelvis_kp N m/rad, pelvis_kd N m s/rad,
    yaw_scale (the turning part of the pelvis torque, which the stance foot's grip on the
    floor limits), arrive m (a standing COM this near its target stays), stop_radius m and stop_speed m/s (a
    walk ends on the landing that brings it this near and this slow), touch_down (the share of a step after
    which a swing foot touching the floor has landed: before it, the foot is still carried along its path, and a
    foot that touches early is pressed into the floor and throws the body up), own_side m (a swing foot lands at
    least this far to its own side of the COM; negative lets it land under the body, past it) and foot_gap m
    (and at least this far beside the stance foot, across the heading: with the legs colliding, a foot set down
    on or past the other one trips the body; 0 off), first_step (the first step of a walk from rest lasts this
    many step times: the COM, falling away from the stance foot, gets over the foot that steps before that foot
    lands again, instead of being braked by it short of there), balance_margin m (a step is taken when the
    capture point leaves the feet by more than this), turn_per_step rad (the most the heading target leads the
    pelvis while turning), turn_radius m and turn_speed m/s (a walk with a heading keeps its facing until the
    COM is this near the target and this slow, then turns on the spot), turn_walk (the share of the walking
    velocity toward the target kept while turning there), rest_com_kp N/m and rest_com_kd N s/m (the COM gains
    of double stance during a walk, which bring the body to rest over its target; catches stand with their
    phases' COM gains, gains.toml [phases.*]), turn_deadband_deg (a heading error up to this is corrected
    standing, without stepping), swing_turn_limit rad (the most the swing hip turns the foot toward the heading
    in one step), vertical_damping (the stance COM's vertical damping as a share of com_kd), max_forward,
    max_back and max_aside m (the farthest a swing foot lands ahead of, behind and beside the COM), lead_aside
    m/s (a walk from double stance steps first with the left leg when the velocity it goes at has more than this
    toward the left, else with the right).
    """

    step_time: float = 0.4
    step_height: float = 0.07
    stance_width: float = 0.18
    speed: float = 0.7
    speed_gain: float = 1.2
    feedback_forward: float = 0.1
    feedback_lateral: float = 0.1
    swing_lead: float = 0.1
    lift_lead: float = 1.0
    lift_first: float = 0.0
    set_down: float = 0.0
    glide_slope: float = 0.0
    com_kd: float = 150.0
    com_kp: float = 1500.0
    pelvis_kp: float = 500.0
    pelvis_kd: float = 50.0
    yaw_scale: float = 0.2
    arrive: float = 0.06
    stop_radius: float = 0.15
    stop_speed: float = 0.3
    balance_margin: float = 0.06
    turn_per_step: float = 0.5
    turn_radius: float = 0.15
    turn_speed: float = 0.15
    turn_walk: float = 1.0
    rest_com_kp: float = 3000.0
    rest_com_kd: float = 600.0
    touch_down: float = 0.8
    own_side: float = 0.08
    foot_gap: float = 0.0
    first_step: float = 1.0
    turn_deadband_deg: float = 8.0
    swing_turn_limit: float = 0.6
    vertical_damping: float = 0.2
    max_forward: float = 0.55
    max_back: float = 0.45
    max_aside: float = 0.5
    lead_aside: float = 0.05


def heading_frame(yaw: float) -> np.ndarray:
    """(2, 2) rotation whose columns are the forward and left unit vectors of heading ``yaw`` rad
    (yaw 0 faces -Y, left is +X)."""
    s, c = math.sin(yaw), math.cos(yaw)
    return np.array([[s, c], [-c, s]])


def inverted_pendulum_step(v: float, h: float, g: float) -> float:
    """Eq. 3.5: displacement m of the foot from the COM that brings a COM moving at ``v`` m/s at height
    ``h`` m to rest over the foot, under gravity ``g`` m/s^2."""
    return v * math.sqrt(h / g + v * v / (4 * g * g))


def _catmull_rom_1d(p0: float, p1: float, p2: float, s: float) -> float:
    """One coordinate of ``catmull_rom``."""
    pre, post = 2 * p0 - p1, 2 * p2 - p1
    if s < 0.5:
        a, b, c, d, u = pre, p0, p1, p2, 2 * s
    else:
        a, b, c, d, u = p0, p1, p2, post, 2 * s - 1
    u2, u3 = u * u, u * u * u
    return 0.5 * ((2 * b) + (-a + c) * u + (2 * a - 5 * b + 4 * c - d) * u2 + (-a + 3 * b - 3 * c + d) * u3)


def catmull_rom(p0, p1, p2, s: float) -> np.ndarray:
    """Point (3,) on the centripetal-free (uniform) Catmull-Rom curve through p0, p1, p2 at s in [0, 1]
    (the first half runs p0 -> p1, the second p1 -> p2; end tangents mirror the inner ones)."""
    return np.array([_catmull_rom_1d(a, b, c, s) for a, b, c in zip(*(np.asarray(p, float).tolist()
                                                                         for p in (p0, p1, p2)))])


def leg_ik(d: np.ndarray, thigh: float, shin: float) -> tuple[float, float, float]:
    """Hip x, hip y and knee angles (rad) that put the ankle at ``d`` (3,) m from the hip, in the pelvis
    frame, for the hinge order hip_x, hip_y, knee_x of the model (knee flexion positive), with segments
    ``thigh`` and ``shin`` m long."""
    d = np.asarray(d, float)
    length = math.sqrt(d @ d)
    n = min(max(length, 0.25), thigh + shin - 1e-3)
    cos_knee = (thigh**2 + shin**2 - n * n) / (2 * thigh * shin)
    knee = math.pi - math.acos(max(-1.0, min(1.0, cos_knee)))
    v_y, v_z = shin * math.sin(knee), -(thigh + shin * math.cos(knee))
    scale = n / max(length, 1e-9)
    dx, dy, dz = (v * scale for v in d.tolist())
    hip_y = math.asin(max(-1.0, min(1.0, dx / v_z)))
    u_y, u_z = v_y, math.cos(hip_y) * v_z
    hip_x = math.atan2(dz, dy) - math.atan2(u_z, u_y)
    hip_x = (hip_x + math.pi) % (2 * math.pi) - math.pi
    return hip_x, hip_y, knee


class Stepper:
    """The stance/swing state machine and the legs' controls while stepping.

    ``state`` is "double", "L" (left stance, right leg swinging) or "R"; ``phi`` in [0, 1) the part of
    the current step done. ``update(t, ...)`` advances it; ``legs(...)`` returns the legs' PD targets and
    feed-forward torques during single stance. ``body``: the BodyFacts of the model (its gravity and
    ankle height).
    """

    def __init__(self, layout, gait: Gait, body: BodyFacts | None = None):
        self.layout, self.gait = layout, gait
        self.body = body or catcher_body()
        self.state = "double"
        self.t0 = 0.0
        self.duration = gait.step_time   # s, of the step under way
        self.phi = 0.0
        self.lift_off = None
        self.planned = None
        self.fixed_landing = None      # (3,) m: a landing point given by a command (a lunge), not planned
        self.steps = 0
        L = layout
        self.hinge = {s: {k: L.index(h) for k, h in (("hip_x", f"hip.{s}_x"), ("hip_y", f"hip.{s}_y"),
                                                      ("hip_z", f"hip.{s}_z"), ("knee", f"knee.{s}_x"),
                                                      ("ankle_x", f"ankle.{s}_x"), ("ankle_y", f"ankle.{s}_y"))}
                      for s in SIDES}

    @property
    def swing(self) -> str | None:
        return {"L": "R", "R": "L"}.get(self.state)

    def start(self, t: float, stance: str, foot_pos: np.ndarray, first: bool = False) -> None:
        """Begin single stance on ``stance``; the other foot lifts off from ``foot_pos`` (3,) m. ``first``:
        the first step of a walk from rest, ``gait.first_step`` step times long."""
        self.state, self.t0, self.phi = stance, t, 0.0
        self.duration = self.gait.step_time * (self.gait.first_step if first else 1.0)
        self.lift_off = foot_pos.copy()
        self.planned = None
        self.steps += 1

    def update(self, t: float, swing_down: bool) -> bool:
        """Advance phi; returns True when the swing foot has landed (phi >= 1, or touching once past
        ``gait.touch_down``)."""
        if self.state == "double":
            return False
        self.phi = (t - self.t0) / self.duration
        return self.phi >= 1.0 or (self.phi > self.gait.touch_down and swing_down)

    def landing(self, com: np.ndarray, com_vel: np.ndarray, v_des: np.ndarray, yaw: float,
                swing: str, stance_foot: np.ndarray | None = None) -> np.ndarray:
        """Where the swing foot should land (3,) m, sole height: the inverted-pendulum displacement (Eq. 3.5)
        of the COM velocity, plus feedback on the velocity error, plus half the stance width to the swing
        leg's side (all in the heading frame); sideways at least ``own_side`` to that side of the COM and,
        given the ``stance_foot`` position (3,) m, at least ``foot_gap`` beside it. Plain floats; the sums
        of products are written in the order numpy's 2x2 matrix products take them, so the numbers are the
        same as with heading_frame."""
        g = self.gait
        sin, cos = math.sin(yaw), math.cos(yaw)          # heading_frame(yaw): forward (sin, -cos), left (cos, sin)
        (cx, cy, cz), (vx, vy, _), (vdx, vdy) = (np.asarray(a, float).tolist() for a in (com, com_vel, v_des))
        v_fwd, v_left = sin * vx + (-cos) * vy, cos * vx + sin * vy          # m/s in the heading frame
        vd_fwd, vd_left = sin * vdx + (-cos) * vdy, cos * vdx + sin * vdy
        h = max(cz, 0.5)
        forward = inverted_pendulum_step(v_fwd, h, self.body.g) + g.feedback_forward * (v_fwd - vd_fwd)
        left = inverted_pendulum_step(v_left, h, self.body.g) + g.feedback_lateral * (v_left - vd_left)
        left += (0.5 if swing == "L" else -0.5) * g.stance_width
        forward, left = min(max(forward, -g.max_back), g.max_forward), min(max(left, -g.max_aside), g.max_aside)
        left = max(left, g.own_side) if swing == "L" else min(left, -g.own_side)
        if stance_foot is not None and g.foot_gap > 0:     # the feet stay apart: legs do not pass each other
            fx, fy = float(stance_foot[0]) - cx, float(stance_foot[1]) - cy
            beside = cos * fx + sin * fy                    # the stance foot's part toward the left
            left = max(left, beside + g.foot_gap) if swing == "L" else min(left, beside - g.foot_gap)
        return np.array([cx + (sin * forward + cos * left), cy + ((-cos) * forward + sin * left), 0.0])

    def swing_target(self, landing: np.ndarray) -> np.ndarray:
        """Ankle position (3,) m along the swing path at the current phase."""
        return np.array(self.swing_point(landing))

    def swing_point(self, landing: np.ndarray) -> tuple[float, float, float]:
        """``swing_target`` as plain floats (x, y, z) m."""
        (x0, y0, _), (x2, y2, z2) = self.lift_off.tolist(), np.asarray(landing, float).tolist()
        commanded = self.fixed_landing is not None
        first, down = (self.gait.lift_first, self.gait.set_down) if commanded else (0.0, 0.0)
        s = min(max((self.phi + self.gait.swing_lead - first) / (1.0 - first - down), 0.0), 1.0)
        x = _catmull_rom_1d(x0, 0.5 * (x0 + x2), x2, s)
        y = _catmull_rom_1d(y0, 0.5 * (y0 + y2), y2, s)
        s_z = min(max(self.phi + self.gait.lift_lead * self.gait.swing_lead, 0.0), 1.0)
        z = _catmull_rom_1d(0.0, self.gait.step_height, z2, s_z)
        return x, y, max(z, 0.0) + self.body.ankle_height
