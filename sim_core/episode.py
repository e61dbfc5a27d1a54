"""One catch episode: the simulation loop, the grasp, outcome classification and recording.

``simulate(throw, config, seed=...)`` runs the whole thing and returns an ``EpisodeResult``. The loop
steps MuJoCo at its 2 ms timestep and runs the controllers every ``CONTROL_EVERY`` steps (125 Hz); the PD
part of every hinge servo runs inside MuJoCo at every step. The only randomness is the catcher's visual
reaction time, drawn from ``numpy.random.default_rng(seed)``: the same throw, seed and policy give the
same result bit for bit.
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np

from . import __version__
from .config import CatchConfig
from .controllers import cross3
from .model import BODY_NAMES, rest_frames
from .planner import FixedSchedule, Give, Meet, Plan, hand_goal, next_phase, plan, replan, sides_of
from .policy import policy_schedule
from .result import EpisodeResult
from .simulation import CONTROL_EVERY, NEVER, Simulation, park_ball, standing_state  # noqa: F401 (re-exported)
from .skills import Command, HandTarget, load_gains
from .throws import ThrowSpec

HOLD_SPEED = 0.1           # m/s, ball speed relative to the hand that counts as held
HOLD_WITHIN = 0.3          # s after contact
GRIP_DECELERATION = 2600.0  # m/s^2: the grasp breaks (the ball bounces out) if holding it needs more than
                            # this (150 N on a tennis ball, 1.6 kN on a basketball held by the hands)
REACTION = (0.15, 0.25)    # s, uniform range of the visual reaction time
ARRIVED = 0.05             # m, palms this close to their interception targets have arrived
PEAK_BOUND = 1.5           # contact bounds: peak hand-ball force at most this times F_max,
TRAVEL_BOUND = 0.3         # and hand travel within this fraction of d_s
IMPACT_TIME = 0.02         # s after contact that count as the impact (the contacts' time constant,
                           # model.GRASP_TIMECONST); the give's own force is the peak after it
FAILED_REWARD = -20000.0


class Episode:
    """State of one running catch; ``run()`` returns its EpisodeResult. Use ``simulate()``.

    The episode side of ``simulation.Simulation.run``: the plan, the phases and their hand targets, the
    grasp and the give, the reward's tests and the outcome. ``model``, ``data``, ``layout`` and ``body``
    are the simulation's.
    """

    steps = NEVER             # no step limit: ``finished`` ends it (config.max_time among others)

    def __init__(self, throw: ThrowSpec, config: CatchConfig, seed: int, schedule=None, gains=None):
        self.throw, self.config, self.seed = throw, config, int(seed)
        gains = gains or load_gains()
        self.phase_gains = phase_gains(gains)
        self.catch = gains["catch"]
        self.arrive_before = gains["plan"]["arrive_before"]
        if schedule is None and config.schedule == "policy":
            schedule = policy_schedule(config.policy)    # ValueError naming the file if it is bad
        self.schedule = schedule or FixedSchedule(**gains["schedule"])
        self.stop_at_reward = False       # training: end as soon as the terminal reward is known
        self.sim = Simulation(throw.ball, gains, ready=True)
        self.model, self.data, self.layout, self.body = self.sim.model, self.sim.data, self.sim.layout, self.sim.body
        L = self.layout
        a, d = L.ball_qpos, L.ball_dof
        self.data.qpos[a:a + 3] = throw.release
        self.data.qvel[d:d + 3] = throw.velocity
        mujoco.mj_forward(self.model, self.data)
        rng = np.random.default_rng(self.seed)
        self.reaction = float(rng.uniform(*REACTION))
        self.plan: Plan = plan(throw, config, gains=gains)
        self.sides = () if self.plan.declined else sides_of(self.plan.strategy)
        self.phase = "ready"
        self.phase_log = [["ready", 0.0]]
        self.contact_time = None
        self.stop_at = None               # (2,) m: where a walking catch stops, from contact on (walk_target)
        self.grasped = {}                 # side -> True while welded
        self.meet = None                  # the hands' meet of the ball, from "almost touching" to contact
        self.meet_state = None            # (t, d_ball, d_com) when the meet began
        self.give = None
        self.held_at = None               # time the ball's speed relative to the hand fell below HOLD_SPEED
        self.dropped = False
        self.peak_hand_force = 0.0
        self.peak_give_force = 0.0        # the same after the impact (IMPACT_TIME s after contact)
        self.hand_travel = 0.0
        self.arrived = None               # (t, d_ball, d_com) when the hands first reached their targets
        self.passed_at = None             # time the ball was first seen past the interception point
        self.grip_force = GRIP_DECELERATION * throw.ball.mass
        self.hand_bodies = np.array([L.hand[s] for s in self.sides], int)

    @property
    def slips(self) -> list:
        """Stance-foot slip m of each step taken."""
        return self.sim.slips

    # ---- the loop ---------------------------------------------------------------------------------

    def run(self) -> EpisodeResult:
        """Simulate until the episode is over (``simulation.Simulation.run``, output frames at
        ``config.fps``); the ball near a catching hand or just caught is stepped singly (``watching``)."""
        wall = time.perf_counter()
        self.sim.run(self, self.config.fps)
        return self.result(time.perf_counter() - wall)

    def watching(self) -> bool:
        """Whether contacts need checking every step: the ball near a catching hand, or just caught."""
        if self.contact_time is not None:
            return self.data.time < self.contact_time + HOLD_WITHIN
        if not self.sides or self.dropped:
            return False
        gap = self.data.xpos[self.hand_bodies] - self.data.qpos[self.layout.ball_qpos:self.layout.ball_qpos + 3]
        return bool(np.min(np.einsum("ij,ij->i", gap, gap)) < 0.25)     # within 0.5 m

    def finished(self, step: int) -> bool:
        """Whether the episode is over, decided at controller ticks: the time is up, the reward is known
        (training), 0.5 s after a fall, ``config.hold`` s after contact, or the ball gone past and low."""
        if step % CONTROL_EVERY:
            return False
        t = self.data.time
        if t >= self.config.max_time:
            return True
        if self.stop_at_reward and (self.arrived is not None or self.contact_time is not None
                                    or self.passed_at is not None):
            return True
        if self.sim.fell_at is not None:
            return t >= self.sim.fell_at + 0.5
        if self.contact_time is not None:
            return t >= self.contact_time + self.config.hold
        ball = self.data.qpos[self.layout.ball_qpos:self.layout.ball_qpos + 3]
        t_plane = self.throw.time_at_plane(0.0)
        past = (not math.isfinite(t_plane)) or t > max(t_plane, self.plan.interception_time) + 0.6
        return past and ball[2] < 0.5

    def control(self, t: float) -> None:
        """One controller tick: the phase decisions and the body's Command, then the simulation's tick."""
        command = Command()
        if t >= self.reaction:
            self.move_body(t, command)
            if self.sides and self.give is None:
                self.before_contact(t, command)
            elif self.sides:
                self.follow_give(t, command)
        self.sim.tick(command)

    def move_body(self, t: float, command: Command) -> None:
        """The plan's lunge step or walk to the standing point, into ``command``."""
        if self.plan.step is not None:
            command.step_to = self.plan.step
            command.com = self.plan.interception_com
        if self.plan.walk_to is not None:
            command.walk_to, command.hurry = self.walk_target(), True
            command.speed = self.walk_pace(t, command.walk_to)

    def before_contact(self, t: float, command: Command) -> None:
        """Before the ball touches: the reward's tests, the phase changes, then the hands' targets."""
        t_ball = self.plan.interception_time - t
        d_hand, d_ball, d_com = self.distances()
        if self.meet is None:          # the reward's tests end where the catching phase begins
            if self.arrived is None and d_hand < ARRIVED and t_ball > 0:
                self.arrived = (t, d_ball, d_com)
            if self.passed_at is None and self.ball_passed(t, d_ball):
                self.passed_at = t
        full = {"d_ball": d_ball, "t": t} if getattr(self.schedule, "full_state", False) else {}
        if self.phase in ("ready", "reaching") and self.schedule.move_on(self.phase, t_ball, d_hand, d_com, **full):
            self.enter(next_phase(self.phase), t)
        if self.phase == "adapting" and self.meet is None:
            self.plan = replan(self.plan, self.throw, self.shoulder_then(t), t, self.config)
        if self.phase == "adapting" and self.almost_touching():
            self.meet = Meet.begin(t, self.ball_velocity(), self.catch["meet_lead"], self.catch["meet_fraction"])
            self.meet_state = (t, d_ball, d_com)
            self.enter("catching", t)
        self.aim_hands(t, command)

    def aim_hands(self, t: float, command: Command) -> None:
        """The hands' targets of the present phase before contact (``planner.hand_goal``), moved along
        the ball's path during a meet."""
        shift, vel = self.meet.offset(t) if self.meet else (np.zeros(3), np.zeros(3))
        command.com_gains = self.phase_gains[self.phase]["com"]
        kp, kd = self.phase_gains[self.phase]["hand"]
        com = self.data.subtree_com[self.layout.pelvis]
        for s in self.sides:
            normal = self.plan.normals[s] if self.phase != "ready" else None
            goal = hand_goal(self.phase, s, self.plan, com)
            command.hands[s] = HandTarget(goal + shift, vel, kp=kp, kd=kd, normal=normal)

    def follow_give(self, t: float, command: Command) -> None:
        """After contact: the palms follow the give (``planner.Give``), keeping their planned spacing."""
        command.com_gains = self.phase_gains["catching"]["com"]
        kp, kd = self.phase_gains["catching"]["hand"]
        pos, vel = self.give.target(t - self.contact_time)
        offset = {s: self.plan.hands[s] - self.plan.hands[self.sides[0]] for s in self.sides}
        for s in self.sides:
            command.hands[s] = HandTarget(pos + offset[s], vel, kp=kp, kd=kd)

    def walk_target(self) -> np.ndarray:
        """Where a walking catch walks to (2,) m: its standing point until the ball touches, then where its
        capture point (``WholeBody.capture_point``) was at that tick: the body stops from the speed it caught
        at instead of walking on to a standing point it may be past already (docs/results.md)."""
        if self.contact_time is None:
            return self.plan.walk_to
        if self.stop_at is None:
            self.stop_at = np.array(self.body.capture_point())
        return self.stop_at

    def walk_pace(self, t: float, target: np.ndarray) -> float | None:
        """The speed m/s a walking catch keeps to. Before the ball touches: the pace that brings its COM to
        ``target`` (2,) m ``[plan] arrive_before`` s before the ball reaches the interception point, not as
        soon as it can (a body that comes early at full speed runs past), and None (the gait's own top
        speed) once that time has come. After the ball touches: 0, steps only to come to rest (walking
        back to the stop at full speed overshoots it again and again; docs/results.md)."""
        if self.contact_time is not None:
            return 0.0
        t_left = self.plan.interception_time - self.arrive_before - t
        if t_left <= 0.0:
            return None
        return _dist(self.data.subtree_com[self.layout.pelvis][:2], target) / t_left

    def shoulder_then(self, t: float) -> np.ndarray:
        """Where the catching hand's shoulder (3,) m will be at the planned interception time, walking on
        toward the standing point at the COM's present speed from ``t`` s."""
        d = self.data
        shoulder = d.xpos[self.body.upper_arm[self.sides[0]]].copy()
        if self.plan.walk_to is None:
            return shoulder
        com, vel = d.subtree_com[self.layout.pelvis][:2], d.subtree_linvel[self.layout.pelvis][:2]
        togo = self.plan.walk_to - com
        left = _norm(togo)
        ahead = min(left, _norm(vel) * max(self.plan.interception_time - t, 0.0))
        shoulder[:2] += togo * (ahead / max(left, 1e-9))
        return shoulder

    def almost_touching(self) -> bool:
        """Whether the ball will reach the first catching palm within ``[catch] meet_lead`` s, at its
        present velocity (thesis 4.2.1: the catching phase starts when the ball is almost touching)."""
        d, L = self.data, self.layout
        vel = self.ball_velocity()
        speed = _norm(vel)
        gap = (d.site_xpos[L.palm[self.sides[0]]] - d.qpos[L.ball_qpos:L.ball_qpos + 3]) @ vel / max(speed, 1e-9)
        return 0.0 <= gap - self.throw.ball.radius <= self.catch["meet_lead"] * speed

    def distances(self) -> tuple[float, float, float]:
        """The learning state's distances (thesis 5.3.1), m: catching palms to their interception targets
        (mean), ball to the interception point, COM to the interception COM (horizontal)."""
        d, L, p = self.data, self.layout, self.plan
        d_hand = sum(_dist(d.site_xpos[L.palm[s]], p.hands[s]) for s in self.sides) / len(self.sides)
        d_ball = _dist(d.qpos[L.ball_qpos:L.ball_qpos + 3], p.interception_point)
        d_com = _dist(d.subtree_com[L.pelvis][:2], p.interception_com[:2])
        return d_hand, d_ball, d_com

    def reward(self) -> float | None:
        """Terminal reward of thesis 5.3.3: -20000 if the ball passed the interception point (``ball_passed``)
        before the hands arrived; 1000 - 200 d_com^2 - 800 d_ball^2 (m) when the hands arrived first (palms within ARRIVED of
        their targets, or a catching palm met the ball at the interception point); None if declined."""
        if self.plan.declined:
            return None
        if self.arrived is None:
            return FAILED_REWARD
        _, d_ball, d_com = self.arrived
        return 1000.0 - 200.0 * d_com**2 - 800.0 * d_ball**2

    def enter(self, phase: str, t: float) -> None:
        if phase != self.phase:
            self.phase = phase
            self.phase_log.append([phase, t])

    def after_step(self) -> None:
        """Per physics step: grasp on contact, hold check, force bookkeeping."""
        d, L = self.data, self.layout
        t = d.time
        ball = d.qpos[L.ball_qpos:L.ball_qpos + 3]
        if self.sides and not self.grasped and not self.dropped:
            for s in self.sides:
                if not self.grasped and self.touching(L.hand_geom[s]):
                    self.grasp(s, t)
        if self.grasped and not self.dropped:
            force = self.ball_force()
            self.peak_hand_force = max(self.peak_hand_force, force)
            if t - self.contact_time >= IMPACT_TIME:
                self.peak_give_force = max(self.peak_give_force, force)
            if force > self.grip_force:
                self.release()
            else:
                hand = self.layout.hand[next(iter(self.grasped))]
                rel = self.ball_velocity() - self.body_velocity(hand, ball)
                if self.held_at is None and _norm(rel) < HOLD_SPEED:
                    self.held_at = t
                if self.give is not None:
                    palm = d.site_xpos[L.palm[next(iter(self.grasped))]]
                    self.hand_travel = max(self.hand_travel, _dist(palm, self.give.start))

    # ---- contacts, grasp, forces -----------------------------------------------------------------

    def touching(self, geom: int) -> bool:
        """Whether the ball and ``geom`` are in contact (a plain list scan: a few contacts at most)."""
        d = self.data
        if d.ncon == 0:
            return False
        ball = self.layout.ball_geom
        return any((a == ball and b == geom) or (a == geom and b == ball)
                   for a, b in d.contact.geom[:d.ncon].tolist())

    def grasp(self, side: str, t: float) -> None:
        """Weld the ball to the hand in their current relative pose (the hands have no fingers)."""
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
            self.note_arrival_at_contact(t)
            self.enter("catching", t)
            palm = d.site_xpos[L.palm[side]]
            self.give = Give.at_contact(palm, self.ball_velocity(), self.throw.ball.mass, self.config.f_max,
                                        self.body_velocity(L.hand[side], palm) if self.meet else None)

    def note_arrival_at_contact(self, t: float) -> None:
        """A catching palm that meets the ball at the interception point has arrived, wherever its target
        was: the ball touched it before reaching the point, or within ARRIVED of it (the same tolerance as
        the palms' own arrival test). Without this a caught ball whose palm settled a few cm from its
        target would score as if the ball had passed the hands. After a meet the state is the one at its
        start, ``t`` s otherwise: the meet draws the palm back along the path, past the point."""
        if self.arrived is None:
            t0, d_ball, d_com = self.meet_state or (t, *self.distances()[1:])
            if self.passed_at is None and not self.ball_passed(t0, d_ball):
                self.arrived = (t0, d_ball, d_com)

    def ball_passed(self, t: float, d_ball: float) -> bool:
        """Whether the ball has passed the interception point at time ``t`` s, ``d_ball`` m from it: its
        planned time is over and it is more than ARRIVED away."""
        return t >= self.plan.interception_time and d_ball >= ARRIVED

    def release(self) -> None:
        for side in self.grasped:
            self.data.eq_active[self.layout.grasp[side]] = 0
        self.dropped = True

    def ball_velocity(self) -> np.ndarray:
        dof = self.layout.ball_dof
        return self.data.qvel[dof:dof + 3].copy()

    def ball_force(self) -> float:
        """|F| N of everything but gravity acting on the ball (the hands, through contact and grasp)."""
        dof = self.layout.ball_dof
        acc = self.data.qacc[dof:dof + 3] - self.model.opt.gravity
        return self.throw.ball.mass * _norm(acc)

    def body_velocity(self, body: int, point: np.ndarray) -> np.ndarray:
        """World velocity (3,) m/s of ``point`` moving with ``body``."""
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_XBODY, body, vel, 0)
        return vel[3:] + cross3(vel[:3], point - self.data.xpos[body])

    # ---- outcome ---------------------------------------------------------------------------------

    def outcome(self) -> tuple[str, str]:
        """(outcome, reason): one of result.OUTCOMES and why."""
        if self.sim.diverged_at is not None:
            return "fell", self.sim.diverged_reason
        if self.plan.declined:
            return "declined", self.plan.reason
        if self.sim.fell_at is not None:
            return "fell", self.sim.fall_reason
        if self.contact_time is None:
            return "missed", "the hands never touched the ball"
        if self.dropped:
            return "missed", f"the ball bounced out of the hand: holding it needed more than {self.grip_force:.0f} N"
        if self.held_at is None or self.held_at > self.contact_time + HOLD_WITHIN:
            return "missed", "the ball did not come to rest in the hand within 0.3 s"
        if self.data.time < self.contact_time + 0.5:
            return "missed", "the episode ended less than 0.5 s after contact"
        return "caught", ""

    def result(self, wall_seconds: float) -> EpisodeResult:
        times, pos, quat, ball, phase = self.sim.frame_arrays()
        rest_pos, rest_quat = rest_frames(self.model)
        outcome, reason = self.outcome()
        log = self.phase_log + [[None, float(self.data.time)]]
        phases = [{"phase": p, "start": round(s, 4), "end": round(log[i + 1][1], 4)}
                  for i, (p, s) in enumerate(log[:-1])]
        give = self.give.distance if self.give else None
        caught = outcome == "caught"
        diagnostics = {
            "max_external_force": self.sim.max_external,
            "max_torque_fraction": round(self.sim.max_torque_fraction, 4),
            "peak_hand_force": round(self.peak_hand_force, 3),
            "peak_give_force": round(self.peak_give_force, 3),
            "f_max": self.config.f_max,
            "hand_travel": round(self.hand_travel, 4),
            "stopping_distance": None if give is None else round(give, 4),
            "peak_within_bound": self.peak_hand_force <= PEAK_BOUND * self.config.f_max if caught else None,
            "travel_within_bound": abs(self.hand_travel / give - 1.0) <= TRAVEL_BOUND if caught and give else None,
            "steps": len(self.slips),
            "mean_stance_slip": round(float(np.mean(self.slips)), 5) if self.slips else 0.0,
            "reaction_time": round(self.reaction, 4),
            "reward": self.reward(),
            "sim_seconds": round(float(self.data.time), 4),
            "wall_seconds": round(wall_seconds, 4),
        }
        if self.sim.diverged_at is not None:
            diagnostics["diverged"] = True
        return EpisodeResult(
            fps=self.config.fps, times=times, body_names=BODY_NAMES, body_pos=pos, body_quat=quat,
            rest_pos=rest_pos, rest_quat=rest_quat, ball_pos=ball, phase=phase,
            outcome=outcome, strategy=self.plan.strategy, reason=reason,
            catch_time=None if self.contact_time is None else round(float(self.contact_time), 4),
            interception_point=np.asarray(self.plan.interception_point, float),
            interception_com=np.asarray(self.plan.interception_com, float), phases=phases,
            diagnostics=diagnostics, throw=self.throw.to_dict(), seed=self.seed,
            policy=self.schedule.name, version=__version__)


def phase_gains(gains: dict) -> dict:
    """{phase: {"hand": (kp N/m, kd N s/m), "com": (kp N/m, kd N s/m)}}: the virtual-force gains of each
    phase, thesis Table 4.1 (``[phases.*]`` of gains.toml) times ``[phase_scale]`` hand_scale and com_scale."""
    scale = gains["phase_scale"]
    return {phase: {part: (g[f"{part}_kp"] * scale[f"{part}_scale"], g[f"{part}_kd"] * scale[f"{part}_scale"])
                    for part in ("hand", "com")}
            for phase, g in gains["phases"].items()}


def _norm(v: np.ndarray) -> float:
    """Euclidean length of a small vector: np.linalg.norm's sqrt(v . v), without its overhead."""
    return math.sqrt(float(v @ v))


def _dist(a: np.ndarray, b: np.ndarray) -> float:
    """Euclidean distance of two small vectors (m)."""
    return _norm(a - b)


def simulate(throw: ThrowSpec, config: CatchConfig = CatchConfig(), *, seed: int = 0,
             schedule=None, gains: dict | None = None) -> EpisodeResult:
    """Simulate one catch of ``throw`` and return its result (see EpisodeResult). ``schedule`` decides
    phase changes (default: ``config.schedule``, the bundled policy or the gains file's FixedSchedule);
    ``gains`` replaces rigs/catcher/gains.toml."""
    return Episode(throw, config, seed, schedule, gains).run()
