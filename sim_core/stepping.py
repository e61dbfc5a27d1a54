"""Stepping and walking (thesis 3.2-3.3): when to step and where, the stance/swing machine, and the legs'
torques while one foot swings (thesis Fig. 3.5)."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from . import controllers as ctl
from .balance import Balance
from .body import BodyFacts
from .feet import Feet
from .locomotion import Gait, Stepper, leg_ik
from .model import SIDES, Layout, as_rows

FREEZE_LANDING = 0.7      # part of the swing after which its landing point no longer moves
FROM_REST = 0.2          # m/s, a walk whose COM is slower than this when it steps starts from rest
OTHER = {"L": "R", "R": "L"}


class Stepping:
    """The walk's state for one model: the gait in use (``gaits[hurry]``), the ``stepper`` machine, the
    facing it keeps (``target_yaw`` rad), whether a walk with a heading turns on the spot now
    (``turn_phase``), the one commanded step (``stepped``) and the stance it leaves (``lunge_legs`` (12,)
    rad and ``lunge_height`` m, held after that step)."""

    def __init__(self, layout: Layout, gains: dict, kin: ctl.Kinematics, servo: ctl.Servo, feet: Feet,
                 balance: Balance, facts: BodyFacts):
        self.layout, self.kin, self.servo, self.feet, self.balance, self.facts = layout, kin, servo, feet, balance, facts
        self.lean_margin = gains["stand"]["lean_margin"]
        walk = gains.get("walk", {})
        self.gaits = {False: Gait(**walk), True: Gait(**{**walk, **gains.get("hurry", {})})}
        self.gait = self.gaits[False]
        self.stepper = Stepper(layout, self.gait, facts)
        self.target_yaw = None
        self.turn_phase = False            # a walk with a heading has reached its target and turns there
        self.stepped = False               # the one step_to of this WholeBody has been taken
        self.lunge_legs = None             # leg angles (12,) rad and COM height m held after that step
        self.lunge_height = None
        self.leg_mask = {s: ctl.hinge_mask(layout, layout.leg[s]) for s in SIDES}
        self.legs = ctl.hinge_mask(layout, np.concatenate([layout.leg["L"], layout.leg["R"]])) > 0
        st = self.stepper.hinge
        self.stance_free = {s: np.array([st[s][k] for k in ("hip_x", "hip_y", "hip_z", "ankle_x", "ankle_y")])
                            for s in SIDES}
        self.hip3 = {s: as_rows([st[s][k] for k in ("hip_x", "hip_y", "hip_z")]) for s in SIDES}

    def use_gait(self, hurry: bool) -> None:
        """Walk with the hurried gait (True) or the plain one from this tick on."""
        self.gait = self.stepper.gait = self.gaits[hurry]

    def facing(self, data: mujoco.MjData, command) -> tuple[float, float]:
        """(yaw error rad, to go m): how far the pelvis heading is from the facing the walk keeps, and the
        COM from ``command.walk_to``. Position first, then the heading: walking holds the facing it has
        (turning while walking couples the yaw into the sideways sway), and the turn is taken on the spot
        near the target."""
        kin, gait = self.kin, self.gait
        yaw = self.balance.heading(data)
        cx, cy, _ = kin.com.tolist()
        vx, vy, _ = kin.com_vel.tolist()
        to_go = 0.0 if command.walk_to is None else math.hypot(float(command.walk_to[0]) - cx,
                                                                float(command.walk_to[1]) - cy)
        if self.target_yaw is None:
            self.target_yaw = yaw
        if command.heading is not None:
            near = to_go < gait.turn_radius and math.hypot(vx, vy) < gait.turn_speed
            if command.walk_to is None or self.turn_phase or near:
                self.turn_phase = True
                self.target_yaw = command.heading
        return (self.target_yaw - yaw + math.pi) % (2 * math.pi) - math.pi, to_go

    def walk_state(self, data: mujoco.MjData, command) -> dict | None:
        """Advance the stance/swing machine; returns the walking targets {"v": (vx, vy) m/s, "yaw": rad} while
        the character steps, None while it stands. Steps start when a walk is asked or when the COM's
        capture point leaves the feet (balance recovery), and end on landing once there is no need."""
        kin, st, gait = self.kin, self.stepper, self.gait
        t = data.time
        yaw = self.balance.heading(data)
        cx, cy, _ = kin.com.tolist()
        vx, vy, _ = kin.com_vel.tolist()
        gx, gy = (0.0, 0.0) if command.walk_to is None else (float(command.walk_to[0]) - cx,
                                                             float(command.walk_to[1]) - cy)   # m to go
        yaw_err, to_go = self.facing(data, command)
        speed = math.hypot(vx, vy)
        asked = command.walk_to is not None or command.heading is not None
        turning = asked and abs(yaw_err) > math.radians(gait.turn_deadband_deg)   # small turns: in place
        if st.state == "double":    # a target the COM can reach by leaning over the feet needs no step
            need_walk = turning or (command.walk_to is not None and to_go > gait.arrive
                                    and not self.feet.over(data, command.walk_to, margin=self.lean_margin))
        else:
            need_walk = turning or to_go > gait.stop_radius
        need_balance = not self.feet.inside(data, self.balance.capture_point(), margin=gait.balance_margin)
        vdx, vdy = gx * gait.speed_gain, gy * gait.speed_gain
        n = math.sqrt(vdx * vdx + vdy * vdy)
        top = gait.speed if command.speed is None else min(gait.speed, command.speed)
        if n > top:
            vdx, vdy = vdx * (top / n), vdy * (top / n)
        if self.turn_phase and turning:     # turning on the spot: the position is put right after the turn
            vdx, vdy = vdx * gait.turn_walk, vdy * gait.turn_walk
        v_des = (vdx, vdy)
        lead = gait.turn_per_step
        walking = {"v": v_des, "yaw": yaw + min(max(yaw_err, -lead), lead)}
        if st.state == "double":
            return self.first_step(data, command, walking, need_walk, need_balance, v_des, speed)
        swing = st.swing
        if st.update(t, self.feet.down(data, swing)):
            lunge, st.fixed_landing = st.fixed_landing is not None, None
            if lunge:      # stand in the wide stance as landed, at the height of the landing
                self.lunge_legs = kin.q[self.legs].copy()
                self.lunge_height = float(kin.com[2])
            if not lunge and (need_walk or need_balance or speed > gait.stop_speed):
                st.start(t, swing, data.xpos[self.layout.foot[st.state]])
            else:
                st.state = "double"
                return None
        return walking

    def first_step(self, data: mujoco.MjData, command, walking: dict, need_walk: bool, need_balance: bool,
                   v_des: tuple[float, float], speed: float) -> dict | None:
        """From double stance: the commanded step once, or a step toward the walk's velocity (or the COM's,
        to recover balance) with the leg on the side to go; None (stand on) if neither is needed."""
        st, t = self.stepper, data.time
        if command.step_to is not None and not self.stepped:
            side, landing = command.step_to
            st.start(t, OTHER[side], data.xpos[self.layout.foot[side]])
            st.fixed_landing = np.array([landing[0], landing[1], 0.0])
            self.stepped = True
            return walking
        if not (need_walk or need_balance):
            return None
        yaw = self.balance.heading(data)
        ux, uy = v_des if need_walk else self.kin.com_vel.tolist()[:2]
        left = math.cos(yaw) * ux + math.sin(yaw) * uy      # the velocity's part toward the left
        stance = "R" if left > self.gait.lead_aside else "L"   # step first with the leg on the side to go
        st.start(t, stance, data.xpos[self.layout.foot[OTHER[stance]]], first=speed < FROM_REST)
        return walking

    def single_stance(self, data: mujoco.MjData, walking: dict, q_des: np.ndarray) -> np.ndarray:
        """Leg torques (31,) while one foot swings (thesis Fig. 3.5); writes the legs' PD targets into
        ``q_des``. Swing leg: foot placement, swing path, IK. Stance leg: COM force with the foot as the
        base, the weight at the stance hip, and the pelvis torque on the stance hip (Eq. 3.8)."""
        kin, L, st, gait, g = self.kin, self.layout, self.stepper, self.gait, self.balance.g
        stance, swing = st.state, st.swing
        hx, hy, hz = self.swing_leg(data, walking, q_des)
        # stance leg: knee keeps its bend; hip and ankle are moved by the virtual forces alone
        free = self.stance_free[stance]
        q_des[free] = kin.q[free]
        target_h = self.balance.standing_com_height or self.facts.standing_com[2]
        (cx, cy, cz), (vx, vy, vz) = kin.com.tolist(), kin.com_vel.tolist()
        vdx, vdy = walking["v"]
        fx, fy = gait.com_kd * (vdx - vx), gait.com_kd * (vdy - vy)
        fz = gait.com_kp * (target_h - cz) - gait.vertical_damping * gait.com_kd * vz
        # the weight rides on the stance leg like an inverted pendulum: along the line from ankle to COM
        ax, ay, az = data.xpos[L.foot[stance]].tolist()
        lx, ly, lz = cx - ax, cy - ay, cz - az
        k = L.mass * g / max(lz, 0.3)
        force = np.array([fx + k * lx, fy + k * ly, fz + k * lz])
        tau = (kin.sub_share * (kin.lever_sub @ force) - kin.lever_com @ force) * self.leg_mask[stance]
        self.balance.clip_ankle(tau, stance, L.mass * g)
        # torque distribution: the stance hip gives the pelvis its torque, minus what the swing hip does
        t_pelvis = self.balance.pelvis_torque(data, walking["yaw"], gait.pelvis_kp, gait.pelvis_kd, gait.yaw_scale)
        sw = self.hip3[swing]                                    # the swing hip's PD torque (3,) N m
        kp, kd, q, qd = (a[sw].tolist() for a in (self.servo.kp, self.servo.kd, kin.q, kin.qd))
        t0, t1, t2 = (kp[i] * (target - q[i]) - kd[i] * qd[i] for i, target in enumerate((hx, hy, hz)))
        w0, w1, w2 = kin.axis[sw].tolist()                     # world torque of the swing hip: sum_i w_i tau_i
        t_swing = (w0[k] * t0 + w1[k] * t1 + w2[k] * t2 for k in range(3))
        st_hip = self.hip3[stance]
        rest = np.array([-p - s for p, s in zip(t_pelvis.tolist(), t_swing)])
        tau[st_hip] += kin.axis[st_hip].copy() @ rest
        return tau

    def above_glide(self, data: mujoco.MjData, swing: str, ankle: tuple) -> tuple[float, float, float]:
        """The swing ankle's target ``ankle`` (x, y, z) m raised, if need be, to ``gait.glide_slope`` times the
        foot's horizontal distance from its landing point (at most ``gait.step_height``) above the ankle's
        standing height. Uncapped, a wide lunge's foot, far behind its path, was lifted 0.2 m."""
        fx, fy, _ = data.xpos[self.layout.foot[swing]].tolist()
        px, py, _ = self.stepper.planned.tolist()
        least = self.facts.ankle_height + min(self.gait.glide_slope * math.hypot(px - fx, py - fy),
                                              self.gait.step_height)
        return ankle if ankle[2] >= least else (ankle[0], ankle[1], least)

    def swing_leg(self, data: mujoco.MjData, walking: dict, q_des: np.ndarray) -> tuple[float, float, float]:
        """The swing leg's PD targets into ``q_des``: where it lands, where the ankle is on its path, the
        angles by IK, the foot flat and turned to the heading. Returns the swing hip's (x, y, z) rad."""
        kin, L, st, gait = self.kin, self.layout, self.stepper, self.gait
        stance, swing = st.state, st.swing
        h_sw = st.hinge[swing]
        yaw = self.balance.heading(data)
        if st.fixed_landing is not None:
            st.planned = st.fixed_landing
        elif st.phi < FREEZE_LANDING or st.planned is None:  # late in the swing the landing point is kept,
            stance_foot = data.xpos[L.foot[stance]]           # so the foot sets down still
            st.planned = st.landing(kin.com, kin.com_vel, walking["v"], yaw, swing, stance_foot)
        ankle = st.swing_point(st.planned)
        if st.fixed_landing is not None and gait.glide_slope:
            ankle = self.above_glide(data, swing, ankle)
        r = data.xmat[L.pelvis].tolist()                         # pelvis rotation R, row-major
        dx, dy, dz = (a - h for a, h in zip(ankle, data.xpos[self.balance.thighs[SIDES.index(swing)]].tolist()))
        hx, hy, knee = leg_ik([r[i] * dx + r[3 + i] * dy + r[6 + i] * dz for i in range(3)],   # R^T (ankle - hip)
                              self.facts.thigh, self.facts.shin)
        turn = (walking["yaw"] - yaw + math.pi) % (2 * math.pi) - math.pi
        q_des[h_sw["hip_x"]], q_des[h_sw["hip_y"]], q_des[h_sw["knee"]] = hx, hy, knee
        limit = gait.swing_turn_limit
        hz = q_des[h_sw["hip_z"]] = min(max(turn, -limit), limit)     # the swing foot lands facing the heading
        q_des[h_sw["ankle_x"]] = -(hx + knee)
        q_des[h_sw["ankle_y"]] = -hy
        return hx, hy, hz
