"""The hands' hold on the ball: the weld on contact (the hands have no fingers), the grip's limit, the
hold check, and the contact force and give travel a catch reports."""

from __future__ import annotations

import functools
import math
import tomllib

import mujoco
import numpy as np

from .model import RIGS, BallSpec
from .simulation import Simulation

HANDS_TABLE = RIGS / "human_ranges.toml"     # its [one_hand] table: the balls one hand can catch

HOLD_SPEED = 0.1           # m/s, ball speed relative to the hand that counts as held
HOLD_WITHIN = 0.3          # s after contact
GRIP_DECELERATION = 2600.0  # m/s^2: the grasp breaks (the ball bounces out) if holding it needs more than
                            # this (150 N on a tennis ball, 1.6 kN on a basketball held by the hands)
IMPACT_TIME = 0.02         # s after contact that count as the impact (the contacts' time constant,
                           # model.GRASP_TIMECONST); the give's own force is the peak after it


@functools.lru_cache(maxsize=2)
def one_hand_limits(path: str = str(HANDS_TABLE)) -> tuple[float, float]:
    """(radius m, mass kg): the largest and heaviest ball one hand catches (``[one_hand]`` of ``path``,
    rigs/human_ranges.toml, where its reasoning is)."""
    with open(path, "rb") as f:
        table = tomllib.load(f).get("one_hand", {})
    try:
        return float(table["radius"]), float(table["mass"])
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"{path}: [one_hand] needs radius (m) and mass (kg) numbers ({e})") from e


def one_hand_holds(ball: BallSpec) -> bool:
    """Whether one hand can catch ``ball``: no larger and no heavier than ``one_hand_limits``; a larger
    or heavier one is caught with both hands (planner.choose_strategy)."""
    radius, mass = one_hand_limits()
    return ball.radius <= radius and ball.mass <= mass


class Grasp:
    """The grasp of one catch by the hands of ``sides``. ``on_contact(side, t)`` is called once, at the
    first contact that becomes a grasp, and returns the give (planner.Give) the palms then follow.

    State: grasped (side -> True while welded), dropped (the grip broke), contact_time s, give,
    held_at s (the ball's speed relative to the hand first below HOLD_SPEED), peak_hand_force N,
    peak_give_force N (the same from IMPACT_TIME s after contact), hand_travel m (from the give's start).
    """

    def __init__(self, sim: Simulation, sides: tuple, ball_mass: float, on_contact):
        self.model, self.data, self.layout = sim.model, sim.data, sim.layout
        self.sides, self.mass, self.on_contact = sides, ball_mass, on_contact
        self.grip_force = GRIP_DECELERATION * ball_mass    # N
        self.gravity = self.model.opt.gravity.tolist()     # (3,) m/s^2
        self.grasped = {}
        self.dropped = False
        self.contact_time = None
        self.give = None
        self.held_at = None
        self.peak_hand_force = 0.0
        self.peak_give_force = 0.0
        self.hand_travel = 0.0
        self._vel6 = np.zeros(6)           # mj_objectVelocity's output (angular, linear)

    def after_step(self) -> None:
        """Per physics step: grasp on contact, then the force, grip and hold bookkeeping."""
        d, L = self.data, self.layout
        t = d.time
        ball = d.qpos[L.ball_qpos:L.ball_qpos + 3]
        if self.sides and not self.grasped and not self.dropped and d.ncon:
            pairs = d.contact.geom[:d.ncon].tolist()
            for s in self.sides:
                if not self.grasped and self.touching(L.hand_geom[s], pairs):
                    self.weld(s, t)
        if self.grasped and not self.dropped:
            force = self.ball_force()
            self.peak_hand_force = max(self.peak_hand_force, force)
            if t - self.contact_time >= IMPACT_TIME:
                self.peak_give_force = max(self.peak_give_force, force)
            if force > self.grip_force:
                self.release()
            else:
                if self.held_at is None:
                    rel = self.ball_velocity() - self.body_velocity(L.hand[next(iter(self.grasped))], ball)
                    if math.sqrt(float(rel @ rel)) < HOLD_SPEED:
                        self.held_at = t
                if self.give is not None:
                    palm = d.site_xpos[L.palm[next(iter(self.grasped))]].tolist()
                    gx, gy, gz = (p - s for p, s in zip(palm, self.give.start.tolist()))
                    self.hand_travel = max(self.hand_travel, math.sqrt(gx * gx + gy * gy + gz * gz))

    def touching(self, geom: int, pairs: list) -> bool:
        """Whether the ball and ``geom`` are in contact, among this step's contacts ``pairs`` ([geom, geom]
        lists; a plain list scan: a few contacts at most)."""
        ball = self.layout.ball_geom
        return any((a == ball and b == geom) or (a == geom and b == ball) for a, b in pairs)

    def weld(self, side: str, t: float) -> None:
        """Weld the ball to the hand of ``side`` in their current relative pose; the first weld is the
        contact (``on_contact``)."""
        m, d, L = self.model, self.data, self.layout
        eq = L.grasp[side]
        hand, ball = L.hand[side], L.ball
        rot = d.xmat[hand].reshape(3, 3)
        m.eq_data[eq, 0:3] = 0.0
        m.eq_data[eq, 3:6] = rot.T @ (d.xpos[ball] - d.xpos[hand])
        q_inv = np.zeros(4)
        mujoco.mju_negQuat(q_inv, d.xquat[hand])
        rel = np.zeros(4)
        mujoco.mju_mulQuat(rel, q_inv, d.xquat[ball])
        m.eq_data[eq, 6:10] = rel
        d.eq_active[eq] = 1
        self.grasped[side] = True
        if self.contact_time is None:
            self.contact_time = t
            self.give = self.on_contact(side, t)

    def release(self) -> None:
        """The grip breaks: the welds let go."""
        for side in self.grasped:
            self.data.eq_active[self.layout.grasp[side]] = 0
        self.dropped = True

    def ball_velocity(self) -> np.ndarray:
        """The ball's velocity (3,) m/s."""
        dof = self.layout.ball_dof
        return self.data.qvel[dof:dof + 3].copy()

    def ball_force(self) -> float:
        """|F| N of everything but gravity acting on the ball (the hands, through contact and grasp)."""
        dof = self.layout.ball_dof
        ax, ay, az = (a - g for a, g in zip(self.data.qacc[dof:dof + 3].tolist(), self.gravity))
        return self.mass * math.sqrt(ax * ax + ay * ay + az * az)

    def body_velocity(self, body: int, point: np.ndarray) -> np.ndarray:
        """World velocity (3,) m/s of ``point`` moving with ``body``."""
        vel = self._vel6
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_XBODY, body, vel, 0)
        wx, wy, wz, vx, vy, vz = vel.tolist()
        rx, ry, rz = (p - b for p, b in zip(np.asarray(point, float).tolist(), self.data.xpos[body].tolist()))
        return np.array([vx + (wy * rz - wz * ry), vy + (wz * rx - wx * rz), vz + (wx * ry - wy * rx)])

    def outcome(self, end: float) -> tuple[str, str] | None:
        """("missed", why) for a grasp that did not hold the ball by ``end`` s, None for one that did
        (a catch)."""
        if self.contact_time is None:
            return "missed", "the hands never touched the ball"
        if self.dropped:
            return "missed", f"the ball bounced out of the hand: holding it needed more than {self.grip_force:.0f} N"
        if self.held_at is None or self.held_at > self.contact_time + HOLD_WITHIN:
            return "missed", f"the ball did not come to rest in the hand within {HOLD_WITHIN} s"
        if end < self.contact_time + 0.5:
            return "missed", "the episode ended less than 0.5 s after contact"
        return None
