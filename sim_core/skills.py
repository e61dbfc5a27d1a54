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
from .body import body_facts
from .locomotion import Gait, Stepper, leg_ik
from .model import RIGS, SIDES, Layout, as_rows

GAINS_TOML = RIGS / "catcher" / "gains.toml"
SOLE_HALF_LENGTH = 0.09   # m, how far the centre of pressure may move from the ankle along the foot
SOLE_HALF_WIDTH = 0.035   # m, and across it
FREEZE_LANDING = 0.7      # part of the swing after which its landing point no longer moves
FROM_REST = 0.2          # m/s, a walk whose COM is slower than this when it steps starts from rest
FOREARM_SAMPLES = np.linspace(0.0, 1.0, 5)[:, None]   # where along the forearm, elbow (0) to wrist (1), its
                                                     # clearance from the torso is checked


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
    """Where one palm should be: pos (3,) m, vel (3,) m/s, and the virtual spring kp N/m, kd N s/m;
    normal (3,) unit vector the palm should face (None: any)."""

    pos: np.ndarray
    vel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    kp: float = 300.0
    kd: float = 30.0
    normal: np.ndarray | None = None


@dataclass
class Command:
    """What the skills should achieve this tick.

    com: (3,) m target COM (None: over the middle of the feet at standing height). hands: side ->
    HandTarget for the hands that reach; others rest.
    walk_to: (2,) m where the COM should end up (None: stay); the character steps there and stands.
    heading: rad, the facing to end with (0 faces -Y; None keeps the present one).
    step_to: (side, (2,) m): one step of that foot to that point, then stand (a lunge to reach farther);
    taken once per WholeBody. com_gains: (kp N/m, kd N s/m) of the standing COM force (None: the [stand]
    gains), the catching phases' own. hurry: walk with the hurried gait (gains.toml [hurry] over [walk]),
    as a catcher does on its way to the ball. speed: m/s, the walk goes no faster than this (None: the
    gait's top speed), so that a catcher with time to spare does not come early and run past.
    """

    com: np.ndarray | None = None
    hands: dict = field(default_factory=dict)
    walk_to: np.ndarray | None = None
    heading: float | None = None
    step_to: tuple | None = None
    com_gains: tuple | None = None
    hurry: bool = False
    speed: float | None = None


class WholeBody:
    """Standing, stepping, walking and reaching for the catcher, as joint PD targets plus feed-forward
    torques; ``step(data, command)`` once per controller tick. ``ready``: stand in the catcher's ready
    stance, feet apart (gains.toml [stand] ready_abduction_deg), instead of the plain standing pose."""

    def __init__(self, model: mujoco.MjModel, layout: Layout, gains: dict | None = None, ready: bool = False):
        self.model, self.layout = model, layout
        self.gains = gains or load_gains()
        self.facts = body_facts(model)
        self.g = self.facts.g              # m/s^2
        self.kin = ctl.Kinematics(model, layout)
        self.servo = ctl.Servo(model, layout)
        pd = self.gains["pd"]
        kp = np.array([pd[joint_of(h)][0] for h in layout.hinges])
        kd = np.array([pd[joint_of(h)][1] for h in layout.hinges])
        self.servo.set_gains(kp, kd)
        stand = self.gains["stand"]
        self.q_stand = standing_pose(layout, stand["knee_bend_deg"], stand["ready_abduction_deg"] if ready else 0.0)
        self.standing_com_height = None   # m, set by the episode from the settled standing pose
        self._vel6 = np.zeros(6)
        self.arm_free = {s: np.array([layout.index(f"shoulder.{s}_x"), layout.index(f"shoulder.{s}_y"),
                                      layout.index(f"elbow.{s}_x")]) for s in SIDES}
        walk = self.gains.get("walk", {})
        self.gaits = {False: Gait(**walk), True: Gait(**{**walk, **self.gains.get("hurry", {})})}
        self.gait = self.gaits[False]
        self.stepper = Stepper(layout, self.gait, self.facts)
        self.target_yaw = None
        self.turn_phase = False            # a walk with a heading has reached its target and turns there
        self.stepped = False               # the one step_to of this WholeBody has been taken
        self.lunge_legs = None             # leg angles (12,) rad and COM height m held after that step
        self.lunge_height = None
        self.thighs = np.array([layout.model_body(f"thigh.{s}") for s in SIDES])
        self.foot_geoms = [int(layout.foot_geom[s]) for s in SIDES]
        self.sole_half = [tuple(float(v) for v in model.geom_size[g, :2]) for g in self.foot_geoms]  # m
        self.mask = {name: _mask(layout, idx) for name, idx in (
            ("leg.L", layout.leg["L"]), ("leg.R", layout.leg["R"]), ("arm.L", layout.arm["L"]),
            ("arm.R", layout.arm["R"]), ("waist", layout.waist),
            ("hips", np.concatenate([layout.hip["L"], layout.hip["R"]])),
            ("legs", np.concatenate([layout.leg["L"], layout.leg["R"]])),
            ("twist.L", np.setdiff1d(layout.arm["L"], self.arm_free["L"])),
            ("twist.R", np.setdiff1d(layout.arm["R"], self.arm_free["R"])))}
        reach = self.gains["reach"]
        self.upper_arm = {s: layout.model_body(f"upper_arm.{s}") for s in SIDES}
        self.arm_lengths = (self.facts.upper_arm, self.facts.lower_arm)                   # m
        self.forearm = {s: layout.model_body(f"forearm.{s}") for s in SIDES}
        self.forearm_radius = float(model.geom_size[model.geom("forearm.L").id, 0])        # m
        self.torso_geom = model.geom("torso").id
        self.torso_half = model.geom_size[self.torso_geom].copy()                          # (3,) m
        self.arm_chain = {s: _mask(layout, layout.arm[s][:4]) for s in SIDES}   # shoulder and elbow hinges
        self.hand_mask = {s: self.mask[f"arm.{s}"] + reach["waist_share"] * self.mask["waist"] for s in SIDES}
        # per hinge: which leg it belongs to (0 left, 1 right, 2 neither) and that leg's hip (thigh body)
        self.leg_of = np.full(len(layout.hinges), 2)
        for i, side in enumerate(SIDES):
            self.leg_of[layout.leg[side]] = i
        self.hip_xy = ctl.rows6(self.thighs[np.minimum(self.leg_of, 1)])[:2]     # see Kinematics.lever_z
        self.legs = np.flatnonzero(self.mask["legs"])
        st = self.stepper.hinge
        self.stance_free = {s: np.array([st[s][k] for k in ("hip_x", "hip_y", "hip_z", "ankle_x", "ankle_y")])
                            for s in SIDES}
        self.hip3 = {s: as_rows([st[s][k] for k in ("hip_x", "hip_y", "hip_z")]) for s in SIDES}
        self._box = None                   # the feet's box of this tick (feet_box)
        self._yaw = None                   # the pelvis heading of this tick (rad)
        self._frame = None                 # the feet's heading and box in their frame, this tick (feet_frame)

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
        target = np.array([math.cos(half), 0.0, 0.0, math.sin(half)])
        ex, ey, ez = ctl.orientation_error(target, data.xquat[self.layout.pelvis]).tolist()
        wx, wy, wz = data.cvel[self.layout.pelvis, :3].tolist()
        return np.array([kp * ex - kd * wx, kp * ey - kd * wy, (kp * ez - kd * wz) * yaw_scale])

    def walk_state(self, data: mujoco.MjData, command: Command) -> dict | None:
        """Advance the stance/swing machine; returns the walking targets {"v": (2,) m/s, "yaw": rad} while
        the character steps, None while it stands. Steps start when a walk is asked or when the COM's
        capture point leaves the feet (balance recovery), and end on landing once there is no need."""
        kin, st, gait = self.kin, self.stepper, self.gait
        t = data.time
        yaw = self._yaw if self._yaw is not None else self.yaw(data)
        cx, cy, _ = kin.com.tolist()
        vx, vy, _ = kin.com_vel.tolist()
        if command.walk_to is None:
            gx = gy = 0.0
        else:
            wx, wy = (float(v) for v in command.walk_to)
            gx, gy = wx - cx, wy - cy                  # m still to go
        to_go = math.hypot(gx, gy)
        if self.target_yaw is None:
            self.target_yaw = yaw
        if command.heading is not None:
            # position first, then the heading: walking holds the facing it has (turning while walking
            # couples the yaw into the sideways sway), and the turn is taken on the spot near the target
            near = to_go < gait.turn_radius and math.hypot(vx, vy) < gait.turn_speed
            if command.walk_to is not None and not self.turn_phase and not near:
                pass                                   # keep self.target_yaw: the facing the walk began with
            else:
                self.turn_phase = True
                self.target_yaw = command.heading
        yaw_err = (self.target_yaw - yaw + math.pi) % (2 * math.pi) - math.pi
        speed = math.hypot(vx, vy)
        asked = command.walk_to is not None or command.heading is not None
        turning = asked and abs(yaw_err) > math.radians(8)     # standing corrects small turns in place
        if st.state == "double":    # a target the COM can reach by leaning over the feet needs no step
            need_walk = turning or (command.walk_to is not None and to_go > gait.arrive
                                    and not self.over_feet(data, command.walk_to, margin=-0.04))
        else:
            need_walk = turning or to_go > gait.stop_radius
        need_balance = not self.inside_feet(data, self.capture_point(), margin=gait.balance_margin)
        v_des = np.array([gx * gait.speed_gain, gy * gait.speed_gain])
        n = math.sqrt(v_des @ v_des)
        top = gait.speed if command.speed is None else min(gait.speed, command.speed)
        if n > top:
            v_des *= top / n
        if self.turn_phase and turning:
            v_des *= gait.turn_walk         # turning on the spot: the position is put right after the turn
        lead = gait.turn_per_step
        walking = {"v": v_des, "yaw": yaw + min(max(yaw_err, -lead), lead)}
        if st.state == "double":
            if command.step_to is not None and not self.stepped:
                side, landing = command.step_to
                st.start(t, {"L": "R", "R": "L"}[side], data.xpos[self.layout.foot[side]])
                st.fixed_landing = np.array([landing[0], landing[1], 0.0])
                self.stepped = True
                return walking
            if not (need_walk or need_balance):
                return None
            ux, uy = v_des.tolist() if need_walk else (vx, vy)
            left = math.cos(yaw) * ux + math.sin(yaw) * uy      # the velocity's part toward the left
            stance = "R" if left > 0.05 else "L"          # step first with the leg on the side to go
            st.start(t, stance, data.xpos[self.layout.foot[{"L": "R", "R": "L"}[stance]]],
                     first=speed < FROM_REST)
            return walking
        swing = st.swing
        if st.update(t, self.foot_down(data, swing)):
            lunge, st.fixed_landing = st.fixed_landing is not None, None
            if lunge:      # stand in the wide stance as landed, at the height of the landing
                self.lunge_legs = kin.q[self.mask["legs"] > 0].copy()
                self.lunge_height = float(kin.com[2])
            if not lunge and (need_walk or need_balance or speed > gait.stop_speed):
                st.start(t, swing, data.xpos[self.layout.foot[st.state]])
            else:
                st.state = "double"
                return None
        return walking

    def over_feet(self, data: mujoco.MjData, point, margin: float) -> bool:
        """Whether ``point`` (2,) m lies within the box around both soles' corners in the frame the feet
        face, grown by ``margin`` m. After a turn the world-aligned box of ``inside_feet`` is much larger
        than the feet, and a walk would lean toward a target it cannot reach instead of stepping."""
        _, c, s, u0, v0, u1, v1 = self.feet_frame(data)
        px, py = float(point[0]), float(point[1])
        u, v = c * px + s * py, -s * px + c * py
        return u0 - margin <= u <= u1 + margin and v0 - margin <= v <= v1 + margin

    def feet_frame(self, data: mujoco.MjData) -> tuple[float, ...]:
        """(yaw, cos, sin, u_min, v_min, u_max, v_max): the mean heading rad of the two feet (the
        convention of ``yaw``), its cosine and sine, and the box m around both soles' corners in the frame
        turned by it (within a tick, computed once)."""
        if self._frame is not None:
            return self._frame
        sin = cos = 0.0
        for side in SIDES:
            r = data.xmat[self.layout.foot[side]]
            a = math.atan2(-float(r[1]), float(r[4]))
            sin, cos = sin + math.sin(a), cos + math.cos(a)
        a = math.atan2(sin, cos)
        c, s = math.cos(a), math.sin(a)
        us, vs = [], []
        for g, (hx, hy) in zip(self.foot_geoms, self.sole_half):
            r = data.geom_xmat[g].tolist()
            gx, gy, _ = data.geom_xpos[g].tolist()
            for sx in (-hx, hx):
                for sy in (-hy, hy):
                    x, y = gx + r[0] * sx + r[1] * sy, gy + r[3] * sx + r[4] * sy
                    us.append(c * x + s * y)
                    vs.append(-s * x + c * y)
        frame = (a, c, s, min(us), min(vs), max(us), max(vs))
        if self._box is not None:          # inside a tick
            self._frame = frame
        return frame

    def feet_yaw(self, data: mujoco.MjData) -> float:
        """Mean heading rad of the two feet, in the convention of ``yaw``."""
        return self.feet_frame(data)[0]

    def feet_box(self, data: mujoco.MjData) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) m: the horizontal box around both soles' corners."""
        xs, ys = [], []
        for g, (hx, hy) in zip(self.foot_geoms, self.sole_half):
            r = data.geom_xmat[g].tolist()
            cx, cy, _ = data.geom_xpos[g].tolist()
            dx = abs(r[0] * hx) + abs(r[1] * hy)           # a box's corners reach this far from its centre
            dy = abs(r[3] * hx) + abs(r[4] * hy)
            xs += (cx - dx, cx + dx)
            ys += (cy - dy, cy + dy)
        return min(xs), min(ys), max(xs), max(ys)

    def inside_feet(self, data: mujoco.MjData, point, margin: float) -> bool:
        """Whether ``point`` (2,) m lies within the box around both soles' corners grown by ``margin`` m
        (within a tick, the box computed once by ``step``)."""
        x0, y0, x1, y1 = self._box if self._box is not None else self.feet_box(data)
        x, y = float(point[0]), float(point[1])
        return x0 - margin <= x <= x1 + margin and y0 - margin <= y <= y1 + margin

    def track_slip(self, data: mujoco.MjData, planted: dict, slips: list) -> None:
        """During single stance, how far the stance foot's sole moves from where it first touched the
        floor: appends one entry (m) to ``slips`` per step and keeps its largest value; ``planted`` is the
        caller's scratch dict, empty at the start."""
        state = self.stepper.state
        if state not in SIDES or not self.foot_down(data, state):
            if state not in SIDES:
                planted.clear()
            return
        foot = data.geom_xpos[self.layout.foot_geom[state]][:2].copy()
        key = (state, self.stepper.steps)
        if key not in planted:
            planted.clear()
            planted[key] = foot
            slips.append(0.0)
        moved = foot - planted[key]
        slips[-1] = max(slips[-1], math.sqrt(moved @ moved))         # = np.linalg.norm(moved)

    def foot_down(self, data: mujoco.MjData, side: str) -> bool:
        """Whether the foot of ``side`` touches the floor."""
        if data.ncon == 0:
            return False
        g, f = self.layout.foot_geom[side], self.layout.floor_geom
        return any((a == g and b == f) or (a == f and b == g) for a, b in data.contact.geom[:data.ncon].tolist())

    def double_stance(self, data: mujoco.MjData, command: Command) -> np.ndarray:
        """Leg torques (29,) of standing (thesis Fig. 3.6): a COM force through both legs, half each, with
        the foot as the base of each chain; each leg carries its share of the weight straight up at its
        hip; the pelvis kept upright by a virtual torque the hips share (torque distribution, Eq. 3.8).
        The horizontal COM force is capped so the feet do not slide on the floor."""
        kin, L, stand = self.kin, self.layout, self.gains["stand"]
        (lx, ly, _), (rx, ry, _) = data.geom_xpos[L.foot_geom["L"]].tolist(), data.geom_xpos[L.foot_geom["R"]].tolist()
        mid = (0.5 * (lx + rx), 0.5 * (ly + ry))              # m, between the soles
        if command.com is None:
            goal = mid
            if command.walk_to is not None and self.over_feet(data, command.walk_to, margin=-0.04):
                goal = tuple(float(v) for v in command.walk_to)    # lean the COM over to the walk's target
            target = (goal[0], goal[1], self.lunge_height or self.standing_com_height or float(kin.com[2]))
        else:
            target = tuple(float(v) for v in command.com)
            if not self.inside_feet(data, target, margin=-0.04):
                target = (*mid, target[2])         # a COM target outside the feet would topple the catcher
        yaw = self.target_yaw if self.target_yaw is not None else 0.0
        kp, kd = command.com_gains or (stand["com_kp"], stand["com_kd"])
        walk = command.walk_to is not None or command.heading is not None
        if walk:
            # standing between steps of a walk: face where the feet face (twisting the pelvis against
            # them spins the feet on the floor), with the walk's own COM gains for coming to rest
            yaw, kp, kd = self.feet_yaw(data), self.gait.rest_com_kp, self.gait.rest_com_kd
        fx, fy, fz = (kp * (g - c) - kd * v for g, c, v in zip(target, kin.com.tolist(), kin.com_vel.tolist()))
        limit = stand["max_shift_force"] * L.mass * self.g        # feet that would slide cannot move the COM
        horizontal = math.hypot(fx, fy)
        if horizontal > limit:
            scale = limit / horizontal
            fx, fy = fx * scale, fy * scale
        force = np.array([fx * 0.5, fy * 0.5, fz * 0.5])
        tau = (kin.sub_share * (kin.lever_sub @ force) - kin.lever_com @ force) * self.mask["legs"]
        # each leg's share of the weight straight up at its hip: w_j . ((p - a_j) x z) for a vertical force
        weight = L.mass * self.g
        # during a walk the legs share the weight by where the capture point lies, not the COM: the
        # centre of pressure then sits ahead of a moving COM and brings it to rest
        left, right = self.weight_shares(data, self.capture_point() if walk else None)
        support = np.array([left * weight, right * weight, 0.0]).take(self.leg_of)      # N per hinge
        tau -= kin.lever_z(data.xpos.ravel().take(self.hip_xy)) * support
        t_pelvis = self.pelvis_torque(data, yaw, stand["pelvis_kp"], stand["pelvis_kd"])
        tau -= 0.5 * (kin.axis @ t_pelvis) * self.mask["hips"]
        if walk:   # each ankle can only push as far as its sole reaches under its share of the weight
            for side, share in zip(SIDES, (left, right)):
                self.clip_ankle(tau, side, share * weight)
        return tau

    def clip_ankle(self, tau: np.ndarray, side: str, load: float) -> None:
        """Keep the ankle torques of ``side`` in ``tau`` (29,) N m within what a sole carrying ``load`` N
        can give: the centre of pressure stays under the foot."""
        hinge = self.stepper.hinge[side]
        for k, reach in (("ankle_x", SOLE_HALF_LENGTH), ("ankle_y", SOLE_HALF_WIDTH)):
            j = hinge[k]
            tau[j] = min(max(float(tau[j]), -load * reach), load * reach)

    def single_stance(self, data: mujoco.MjData, walking: dict, q_des: np.ndarray) -> np.ndarray:
        """Leg torques (29,) while one foot swings (thesis Fig. 3.5); writes the legs' PD targets into
        ``q_des``. Swing leg: foot placement, swing path, IK. Stance leg: COM force with the foot as the
        base, the weight at the stance hip, and the pelvis torque on the stance hip (Eq. 3.8)."""
        kin, L, st, gait = self.kin, self.layout, self.stepper, self.gait
        stance, swing = st.state, st.swing
        h_sw = st.hinge[swing]
        yaw = self._yaw if self._yaw is not None else self.yaw(data)
        # swing leg: where to land, where the ankle is on its path, angles by IK
        if st.fixed_landing is not None:
            st.planned = st.fixed_landing
        elif st.phi < FREEZE_LANDING or st.planned is None:  # late in the swing the landing point is kept,
            stance_foot = data.xpos[L.foot[stance]]           # so the foot sets down still
            st.planned = st.landing(kin.com, kin.com_vel, walking["v"], yaw, swing, stance_foot)
        landing = st.planned
        ankle = st.swing_point(landing)
        r = data.xmat[L.pelvis].tolist()                         # pelvis rotation R, row-major
        dx, dy, dz = (a - h for a, h in zip(ankle, data.xpos[self.thighs[SIDES.index(swing)]].tolist()))
        hx, hy, knee = leg_ik([r[i] * dx + r[3 + i] * dy + r[6 + i] * dz for i in range(3)],   # R^T (ankle - hip)
                              self.facts.thigh, self.facts.shin)
        turn = (walking["yaw"] - yaw + math.pi) % (2 * math.pi) - math.pi
        q_des[h_sw["hip_x"]], q_des[h_sw["hip_y"]], q_des[h_sw["knee"]] = hx, hy, knee
        hz = q_des[h_sw["hip_z"]] = min(max(turn, -0.6), 0.6)     # the swing foot lands facing the heading
        q_des[h_sw["ankle_x"]] = -(hx + knee)
        q_des[h_sw["ankle_y"]] = -hy
        # stance leg: knee keeps its bend; hip and ankle are moved by the virtual forces alone
        free = self.stance_free[stance]
        q_des[free] = kin.q[free]
        target_h = self.standing_com_height or 0.99
        (cx, cy, cz), (vx, vy, vz) = kin.com.tolist(), kin.com_vel.tolist()
        vdx, vdy = walking["v"].tolist()
        fx, fy = gait.com_kd * (vdx - vx), gait.com_kd * (vdy - vy)
        fz = gait.com_kp * (target_h - cz) - 0.2 * gait.com_kd * vz
        # the weight rides on the stance leg like an inverted pendulum: along the line from ankle to COM
        ax, ay, az = data.xpos[L.foot[stance]].tolist()
        lx, ly, lz = cx - ax, cy - ay, cz - az
        k = L.mass * self.g / max(lz, 0.3)
        force = np.array([fx + k * lx, fy + k * ly, fz + k * lz])
        mask = self.mask[f"leg.{stance}"]
        tau = (kin.sub_share * (kin.lever_sub @ force) - kin.lever_com @ force) * mask
        self.clip_ankle(tau, stance, L.mass * self.g)
        # torque distribution: the stance hip gives the pelvis its torque, minus what the swing hip does
        t_pelvis = self.pelvis_torque(data, walking["yaw"], gait.pelvis_kp, gait.pelvis_kd, gait.yaw_scale)
        sw = self.hip3[swing]                                    # the swing hip's PD torque (3,) N m
        kp, kd, q, qd = (a[sw].tolist() for a in (self.servo.kp, self.servo.kd, kin.q, kin.qd))
        t0, t1, t2 = (kp[i] * (target - q[i]) - kd[i] * qd[i] for i, target in enumerate((hx, hy, hz)))
        w0, w1, w2 = kin.axis[sw].tolist()                     # world torque of the swing hip: sum_i w_i tau_i
        t_swing = (w0[k] * t0 + w1[k] * t1 + w2[k] * t2 for k in range(3))
        st_hip = self.hip3[stance]
        rest = np.array([-p - s for p, s in zip(t_pelvis.tolist(), t_swing)])
        tau[st_hip] += kin.axis[st_hip].copy() @ rest
        return tau

    def elbow_for(self, data: mujoco.MjData, side: str, target) -> float:
        """The elbow angle rad (flexion negative) that puts the palm of ``side`` as far from its shoulder as
        ``target`` (3,) m is, by the law of cosines over the upper arm and the forearm-to-palm lengths: the
        elbow's PD target in a reach. The virtual hand force alone folds the arm against its limits when a
        ball comes overhead (a Jacobian-transpose local minimum); this target unfolds it."""
        upper, lower = self.arm_lengths
        gap = np.asarray(target, float) - data.xpos[self.upper_arm[side]]
        d = math.sqrt(float(gap @ gap))
        c = min(max((upper * upper + lower * lower - d * d) / (2.0 * upper * lower), -1.0), 1.0)
        return -(math.pi - math.acos(c))

    def torso_clearance(self, data: mujoco.MjData, side: str) -> np.ndarray:
        """Torques (29,) N m on the shoulder and elbow of ``side`` from a virtual force pushing the forearm
        off the chest: where the forearm capsule comes within ``[reach] clear_margin`` m of the torso box
        (its nearest of five points from elbow to wrist), a force of ``clear_kp`` N/m times the shortfall
        pushes that point straight away from the box. The hand force steers only the palm, and a palm
        rising in front of the chest would otherwise swing its elbow in through the torso. Returns 0.0 when
        the forearm is clear."""
        reach = self.gains["reach"]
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

    def palm_torque(self, data: mujoco.MjData, side: str, normal: np.ndarray) -> np.ndarray:
        """Virtual torque (3,) N m on the hand turning its palm (the hand box's thin axis, either face)
        toward ``normal`` (3,), realised through the arm's twist and wrist hinges as tau_j = w_j . T."""
        body = self.layout.hand[side]
        r = data.xmat[body].tolist()
        ax, ay, az = r[0], r[3], r[6]                      # the hand box's thin axis, world frame
        nx, ny, nz = (float(v) for v in normal)
        if ax * nx + ay * ny + az * nz < 0:
            ax, ay, az = -ax, -ay, -az
        kp, kd = self.gains["reach"]["palm_kp"], self.gains["reach"]["palm_kd"]
        wx, wy, wz = data.cvel[body, :3].tolist()
        return np.array([kp * (ay * nz - az * ny) - kd * wx, kp * (az * nx - ax * nz) - kd * wy,
                         kp * (ax * ny - ay * nx) - kd * wz])

    def step(self, data: mujoco.MjData, command: Command) -> np.ndarray:
        """Compute and write actuator controls for this tick; returns the feed-forward torques (29,) N m.

        The same torques as summing controllers.anti_gravity, com_force, world_torque and point_force
        over the legs, hips and arms (tests check this), batched into a few matrix products.
        """
        kin = self.kin.update(data)
        self.gait = self.stepper.gait = self.gaits[command.hurry]
        self._box, self._yaw = self.feet_box(data), self.yaw(data)      # read once per tick
        try:
            tau = ctl.anti_gravity(kin)
            q_des = self.q_stand.copy()
            walking = self.walk_state(data, command)
            if self.stepper.state == "double":
                tau += self.double_stance(data, command)
                if self.lunge_legs is not None:
                    q_des[self.legs] = self.lunge_legs
            else:
                tau += self.single_stance(data, walking, q_des)
            # Reaching: a virtual force at each active palm, through its arm and a share through the waist.
            for side, hand in command.hands.items():
                self.add_reach(data, side, hand, q_des, tau)
        finally:
            self._box = self._yaw = self._frame = None
        self.servo.command(data, q_des, tau)
        return tau

    def add_reach(self, data: mujoco.MjData, side: str, hand: HandTarget, q_des: np.ndarray,
                  tau: np.ndarray) -> None:
        """Add to ``tau`` (29,) N m the torques of one reaching hand: its virtual palm force through the
        arm and a share through the waist, then the palm-turning torque. The hand force alone moves the
        arm's free hinges and the waist (their PD targets in ``q_des`` follow them, so the body leans
        into a far reach instead of its waist spring holding it upright); arm twist and wrist keep
        springs to neutral."""
        kin, L, reach = self.kin, self.layout, self.gains["reach"]
        free = self.arm_free[side]
        q_des[free] = kin.q[free]
        q_des[free[2]] = self.elbow_for(data, side, hand.pos)
        q_des[L.waist] = kin.q[L.waist]
        palm = data.site_xpos[L.palm[side]]
        mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_SITE, L.palm[side], self._vel6, 0)
        kp, kd = hand.kp, hand.kd
        f = np.array([kp * (g - p) + kd * (u - v) for g, p, u, v in zip(
            np.asarray(hand.pos, float).tolist(), palm.tolist(), np.asarray(hand.vel, float).tolist(),
            self._vel6[3:].tolist())])                    # N, the virtual spring-damper at the palm
        norm = math.sqrt(f @ f)
        if norm > reach["max_hand_force"]:
            f *= reach["max_hand_force"] / norm
        tau += (kin.levers(palm) @ f) * self.hand_mask[side]
        tau += self.torso_clearance(data, side)
        if hand.normal is not None:
            tau += (kin.axis @ self.palm_torque(data, side, hand.normal)) * self.mask[f"twist.{side}"]


def _mask(layout: Layout, hinges: np.ndarray) -> np.ndarray:
    """1.0 on ``hinges``, 0.0 elsewhere: (29,)."""
    m = np.zeros(len(layout.hinges))
    m[hinges] = 1.0
    return m


def standing_pose(layout: Layout, knee_bend_deg: float, abduction_deg: float = 0.0) -> np.ndarray:
    """Hinge angles (29,) rad of the standing pose: upright, knees slightly bent, feet flat, arms down;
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

