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
from dataclasses import replace

import mujoco
import numpy as np

from . import __version__
from .config import CatchConfig
from .gaze import Watch
from .grasp import HOLD_WITHIN, Grasp
from .model import BODY_NAMES, rest_frames
from .planner import FixedSchedule, Give, Meet, Plan, carried, geometry, hand_goal, next_phase, plan, replan, sides_of
from .policy import policy_schedule
from .result import EpisodeResult
from .reward import Arrival
from .simulation import CONTROL_EVERY, NEVER, Simulation
from .command import Command, HandTarget
from .bodyspec import scaled_gains
from .skills import load_gains
from .throws import ThrowSpec

# The version of the episode and controller code (this file and sim_core's planner, skills, balance,
# stepping, reaching, feet, locomotion, controllers, gaze, grasp, reward and simulation modules, and
# rigs/human_ranges.toml [one_hand]): whoever changes how the body moves or how a catch is decided adds 1
# here, retrains the bundled timing policy (make policy) and commits both; a change that keeps every
# result bit for bit keeps it. The policy's fingerprint holds it.
EPISODE_VERSION = 22

REACTION = (0.15, 0.25)    # s, uniform range of the visual reaction time
PEAK_BOUND = 1.5           # contact bounds: peak hand-ball force at most this times F_max,
TRAVEL_BOUND = 0.3         # and hand travel within this fraction of d_s
FORWARD = np.array([0.0, -1.0, 0.0])   # the way the catcher faces (-Y)
WIDE_SWING = -0.5          # cosine: a walking catch's swing turning wider than 120 degrees passes FORWARD


class Episode:
    """State of one running catch; ``run()`` returns its EpisodeResult. Use ``simulate()``.

    The episode side of ``simulation.Simulation.run``: the plan, the phases and their hand targets, the
    grasp and the give, the reward's tests and the outcome. ``model``, ``data``, ``layout`` and ``body``
    are the simulation's.
    """

    steps = NEVER             # no step limit: ``finished`` ends it (config.max_time among others)

    def __init__(self, throw: ThrowSpec, config: CatchConfig, seed: int, schedule=None, gains=None):
        self.throw, self.config, self.seed = throw, config, int(seed)
        gains = scaled_gains(gains or load_gains(), config.body)     # gains are written for the bundled body
        self.phase_gains = phase_gains(gains)
        self.catch, self.ends = gains["catch"], gains["episode"]
        self.arrive_before = gains["plan"]["arrive_before"]
        transport = gains["transport"]
        self.transport_times = (transport["time"], transport["end"])    # s, s
        self.rise_speed = transport["rise_speed"]                       # m/s
        self.late_margin = transport["late_margin"]                     # m
        # N, the cap on a catching hand's force (above [reach]'s, so a palm held out high keeps up)
        self.hand_force = transport["max_hand_force"]
        # the meet (planner.Meet): the palm is at rest at the end of its swing and speeds up to meet the ball
        self.meet_gains = (transport["meet_lead"], transport["meet_fraction"], transport["meet_top"])  # s, share, m/s
        if schedule is None and config.schedule == "policy":
            schedule = policy_schedule(config.policy)    # ValueError naming the file if it is bad
        self.schedule = schedule or FixedSchedule(**gains["schedule"])
        self.stop_at_reward = False       # training: end as soon as the terminal reward is known
        self.sim = Simulation(throw.ball, gains, ready=True, body=config.body)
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
        self.stop_at = None               # (2,) m: where a walking catch stops, from contact on (walk_target)
        self.meet = None                  # the hands' meet of the ball, from "almost touching" to contact
        self.meet_state = None            # (t, d_ball, d_com) when the meet began
        self.rise = None                  # the rise of the hands to the ready pose (Rise)
        self.late_from = None             # s: when a walking catch found itself late (swing_times)
        self.arrival = Arrival()          # the reward's tests
        self.grasp = Grasp(self.sim, self.sides, throw.ball.mass, self.on_contact)
        self.hand_bodies = [L.hand[s] for s in self.sides]
        self.watch = Watch(throw.release, self.reaction, L)      # what the head looks at (gaze.Watch)
        self.chest_geom, self.chest_body = self.model.geom("torso").id, self.model.body("torso").id
        self.head_body = self.model.body("head").id
        self.head_geom = self.model.geom("head").id

    @property
    def contact_time(self) -> float | None:
        """s of the first hand-ball contact that became a grasp (None before)."""
        return self.grasp.contact_time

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
        if not self.sides or self.grasp.dropped:
            return False
        a, xpos = self.layout.ball_qpos, self.data.xpos
        bx, by, bz = self.data.qpos[a:a + 3].tolist()
        near = self.ends["watch_radius"] ** 2
        for hand in self.hand_bodies:
            x, y, z = xpos[hand].tolist()
            if (x - bx) * (x - bx) + (y - by) * (y - by) + (z - bz) * (z - bz) < near:
                return True
        return False

    def finished(self, step: int) -> bool:
        """Whether the episode is over, decided at controller ticks: the time is up, the reward is known
        (training), a while after a fall, ``config.hold`` s after contact, or the ball gone past and low
        (gains.toml [episode])."""
        if step % CONTROL_EVERY:
            return False
        t = self.data.time
        if t >= self.config.max_time:
            return True
        if self.stop_at_reward and (self.arrival.known() or self.contact_time is not None):
            return True
        if self.sim.fell_at is not None:
            return t >= self.sim.fell_at + self.ends["after_fall"]
        if self.contact_time is not None:
            return t >= self.contact_time + self.config.hold
        ball = self.data.qpos[self.layout.ball_qpos:self.layout.ball_qpos + 3]
        t_plane = self.throw.time_at_plane(0.0)
        past = (not math.isfinite(t_plane)) or t > max(t_plane, self.plan.interception_time) + self.ends["after_pass"]
        return past and ball[2] < self.ends["gone_height"]

    def control(self, t: float) -> None:
        """One controller tick: the phase decisions and the body's Command, then the simulation's tick."""
        command = Command(look_at=self.watch.point(self.data, t, self.contact_time))
        if t >= self.reaction:
            self.move_body(t, command)
            if self.sides and self.grasp.give is None:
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
            self.arrival.observe(t, t_ball, d_hand, d_ball, d_com, self.plan.interception_time)
        full = {"d_ball": d_ball, "t": t} if getattr(self.schedule, "full_state", False) else {}
        k = self.config.body.scale        # the schedule sees the body's distances as the bundled body's
        if self.phase in ("ready", "reaching") and self.schedule.move_on(self.phase, t_ball, d_hand / k, d_com / k,
                                                                         **full):
            self.enter(next_phase(self.phase), t)
        if self.phase == "adapting" and self.meet is None:
            self.plan = replan(self.plan, self.throw, self.shoulder_then(t), t, self.config)
        if self.phase == "adapting" and self.almost_touching():
            self.meet = Meet.begin(t, self.grasp.ball_velocity(), *self.meet_gains)
            self.meet_state = (t, d_ball, d_com)
            self.enter("catching", t)
        self.aim_hands(t, command)

    def aim_hands(self, t: float, command: Command) -> None:
        """The hands' targets of the present phase before contact: they rise to the ready pose (``Rise``),
        then swing to the ball just in time (``transport``, ``swing_times``), moved along the ball's path
        during a meet. A walking catch with both hands follows the phases' targets (``planner.hand_goal``)
        instead: its far palm crosses the body to a ball beside the head, and swung there it came late
        (SkillMimic clip 021: caught, but 29 cm from the person's pose instead of 21 cm)."""
        shift, vel = self.meet.offset(t) if self.meet else (np.zeros(3), np.zeros(3))
        command.com_gains = self.phase_gains[self.phase]["com"]
        kp, kd = self.phase_gains[self.phase]["hand"]
        com = self.data.subtree_com[self.layout.pelvis]
        if self.rise is None:
            palms = {s: self.data.site_xpos[self.layout.palm[s]].copy() for s in self.sides}
            self.rise = Rise.begin(t, palms, com, self.plan, self.rise_speed)
        for s in self.sides:
            normal = self.plan.normals[s] if self.phase != "ready" else None
            if self.plan.walk_to is not None and len(self.sides) > 1:
                goal, move = hand_goal(self.phase, s, self.plan, com), np.zeros(3)
            else:
                start = self.rise.point(t, s, com, self.plan)
                goal, move = start if self.phase == "ready" else transport(t, s, self.plan, com,
                                                                           *self.swing_times(t), start=start)
            command.hands[s] = HandTarget(goal + shift, vel + move, kp=kp, kd=kd, normal=normal,
                                          max_force=self.hand_force)

    def swing_times(self, t: float) -> tuple[float, float]:
        """(span s, end s) of the swing to the ball (``transport``) at ``t`` s: gains.toml [transport]
        time and end, unless the body is a walking catch that is running late (``running_late``): from the
        first tick it is, its swing sets out at once and takes the time left. A walk that stops short
        leaves the arm reaching its farthest, and set out this early the palm and the trunk's lean get
        there in time (docs/realism.md)."""
        span, end = self.transport_times
        if self.plan.walk_to is None:
            return span, end
        if self.late_from is None and self.meet is None and self.running_late(t):
            self.late_from = t
        if self.late_from is None:
            return span, end
        return max(span, self.plan.interception_time - end - self.late_from), end

    def running_late(self, t: float) -> bool:
        """Whether the catching hand's palm target lies more than [transport] late_margin m beyond the
        arm's reach from where its shoulder will be at the interception time (``shoulder_then``)."""
        reach = (self.plan.geometry or geometry()).reach
        return _dist(self.plan.hands[self.sides[0]], self.shoulder_then(t)) > reach + self.late_margin

    def follow_give(self, t: float, command: Command) -> None:
        """After contact: the palms follow the give (``planner.Give``), keeping their planned spacing."""
        command.com_gains = self.phase_gains["catching"]["com"]
        kp, kd = self.phase_gains["catching"]["hand"]
        pos, vel = self.grasp.give.target(t - self.contact_time)
        for s, offset in self.palm_offsets().items():
            command.hands[s] = HandTarget(pos + offset, vel, kp=kp, kd=kd, max_force=self.hand_force)

    def palm_offsets(self) -> dict[str, np.ndarray]:
        """{side: (3,) m}: each catching palm's planned place relative to the first side's, which the give's
        palms keep."""
        return {s: self.plan.hands[s] - self.plan.hands[self.sides[0]] for s in self.sides}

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
        """The speed m/s a walking catch keeps to at ``t`` s toward ``target`` (2,) m (``pace``)."""
        com = self.data.subtree_com[self.layout.pelvis][:2]
        return pace(com, target, self.plan.interception_time - self.arrive_before - t, self.contact_time)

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
        """Whether the ball, still short of the first catching palm along its path, is within the meet's
        lead (``meet_gains``) s of flight of the nearest catching palm at its present velocity (thesis
        4.2.1: the catching phase starts when the ball is almost touching). The distance counts, not only
        the gap along the path: a ball rising steeply to the palms' height from a metre in front of them
        (a bounce pass) is as near along its path as one about to touch."""
        d, L = self.data, self.layout
        vx, vy, vz = self.grasp.ball_velocity().tolist()
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        ball = d.qpos[L.ball_qpos:L.ball_qpos + 3]
        px, py, pz = d.site_xpos[L.palm[self.sides[0]]].tolist()
        bx, by, bz = ball.tolist()
        gap = ((px - bx) * vx + (py - by) * vy + (pz - bz) * vz) / max(speed, 1e-9)   # m, along the path
        near = min(_dist(d.site_xpos[L.palm[s]], ball) for s in self.sides)            # m, centre to palm
        return gap >= 0.0 and near - self.throw.ball.radius <= self.meet_gains[0] * speed

    def distances(self) -> tuple[float, float, float]:
        """The learning state's distances (thesis 5.3.1), m: catching palms to their interception targets
        (mean), ball to the interception point, COM to the interception COM (horizontal)."""
        d, L, p = self.data, self.layout, self.plan
        d_hand = sum(_dist(d.site_xpos[L.palm[s]], p.hands[s]) for s in self.sides) / len(self.sides)
        d_ball = _dist(d.qpos[L.ball_qpos:L.ball_qpos + 3], p.interception_point)
        d_com = _dist(d.subtree_com[L.pelvis][:2], p.interception_com[:2])
        return d_hand, d_ball, d_com

    def reward(self) -> float | None:
        """Terminal reward of thesis 5.3.3 (``reward.Arrival.reward``); None if declined."""
        return None if self.plan.declined else self.arrival.reward()

    def enter(self, phase: str, t: float) -> None:
        if phase != self.phase:
            self.phase = phase
            self.phase_log.append([phase, t])

    def after_step(self) -> None:
        """Per physics step: the grasp's bookkeeping."""
        self.grasp.after_step()

    def on_contact(self, side: str, t: float) -> Give:
        """The first contact that became a grasp, by the hand of ``side`` at ``t`` s: the reward's arrival,
        the catching phase, and the give the palms follow from here."""
        t0, d_ball, d_com = self.meet_state or (t, *self.distances()[1:])
        self.arrival.at_contact(t0, d_ball, d_com, self.plan.interception_time)
        self.enter("catching", t)
        palm = self.data.site_xpos[self.layout.palm[side]]
        grasp = self.grasp
        give = Give.at_contact(palm, grasp.ball_velocity(), self.throw.ball.mass, self.config.f_max,
                               grasp.body_velocity(self.layout.hand[side], palm) if self.meet else None)
        give = at_least(give, self.catch["give_min"])
        if len(self.sides) == 2:         # the ball between two palms ends in front of chest and head
            ball = self.data.qpos[self.layout.ball_qpos:self.layout.ball_qpos + 3]
            give = give.clear_of(ball, self.trunk_fronts(), self.forward(), self.catch["give_clearance"])
        head = self.data.geom_xpos[self.head_geom]
        for offset in self.palm_offsets().values():      # and every palm passes the head
            give = give.passing(head - offset, self.catch["head_clearance"])
        return give

    def trunk_fronts(self) -> list[np.ndarray]:
        """The chest's and the head's centres (3,) m, which a two-handed give keeps in front of."""
        return [self.data.geom_xpos[self.chest_geom].copy(), self.data.xpos[self.head_body].copy()]

    def forward(self) -> np.ndarray:
        """The chest's horizontal forward unit vector (3,) (the catcher faces -Y at rest)."""
        f = -self.data.xmat[self.chest_body].reshape(3, 3)[:, 1]
        f[2] = 0.0
        return f / np.linalg.norm(f)

    # ---- outcome ---------------------------------------------------------------------------------

    def outcome(self) -> tuple[str, str]:
        """(outcome, reason): one of result.OUTCOMES and why."""
        if self.sim.diverged_at is not None:
            return "fell", self.sim.diverged_reason
        if self.plan.declined:
            return "declined", self.plan.reason
        if self.sim.fell_at is not None:
            return "fell", self.sim.fall_reason
        return self.grasp.outcome(self.data.time) or ("caught", "")

    def result(self, wall_seconds: float) -> EpisodeResult:
        """The catch's EpisodeResult (``catch_result``)."""
        return catch_result(self, wall_seconds)


def catch_result(ep: Episode, wall_seconds: float) -> EpisodeResult:
    """The EpisodeResult of a finished catch ``ep`` that took ``wall_seconds`` s."""
    times, pos, quat, ball, phase = ep.sim.frame_arrays()
    rest_pos, rest_quat = rest_frames(ep.model)
    outcome, reason = ep.outcome()
    log = ep.phase_log + [[None, float(ep.data.time)]]
    phases = [{"phase": p, "start": round(s, 4), "end": round(log[i + 1][1], 4)}
              for i, (p, s) in enumerate(log[:-1])]
    return EpisodeResult(
        fps=ep.config.fps, times=times, body_names=BODY_NAMES, body_pos=pos, body_quat=quat,
        rest_pos=rest_pos, rest_quat=rest_quat, ball_pos=ball, phase=phase,
        outcome=outcome, strategy=ep.plan.strategy, reason=reason,
        catch_time=None if ep.contact_time is None else round(float(ep.contact_time), 4),
        interception_point=np.asarray(ep.plan.interception_point, float),
        interception_com=np.asarray(ep.plan.interception_com, float), phases=phases,
        diagnostics=catch_diagnostics(ep, outcome == "caught", wall_seconds), throw=ep.throw.to_dict(),
        seed=ep.seed, policy=ep.schedule.name, version=__version__)


def catch_diagnostics(ep: Episode, caught: bool, wall_seconds: float) -> dict:
    """The diagnostics of a finished catch ``ep`` (see result.EpisodeResult)."""
    grasp, f_max = ep.grasp, ep.config.f_max
    give = grasp.give.distance if grasp.give else None
    diagnostics = {
        "max_external_force": ep.sim.max_external,
        "max_torque_fraction": round(ep.sim.max_torque_fraction, 4),
        "peak_hand_force": round(grasp.peak_hand_force, 3),
        "peak_give_force": round(grasp.peak_give_force, 3),
        "f_max": f_max,
        "hand_travel": round(grasp.hand_travel, 4),
        "catch_hand": next(iter(grasp.grasped), None),
        "stopping_distance": None if give is None else round(give, 4),
        "peak_within_bound": grasp.peak_hand_force <= PEAK_BOUND * f_max if caught else None,
        "travel_within_bound": abs(grasp.hand_travel / give - 1.0) <= TRAVEL_BOUND if caught and give else None,
        "steps": len(ep.sim.slips),
        "mean_stance_slip": round(float(np.mean(ep.sim.slips)), 5) if ep.sim.slips else 0.0,
        "reaction_time": round(ep.reaction, 4),
        "reward": ep.reward(),
        "sim_seconds": round(float(ep.data.time), 4),
        "wall_seconds": round(wall_seconds, 4),
    }
    if ep.sim.diverged_at is not None:
        diagnostics["diverged"] = True
    return diagnostics


def pace(com: np.ndarray, target: np.ndarray, t_left: float, contact_time: float | None) -> float | None:
    """The speed m/s a walking catch keeps to. Before the ball touches (``contact_time`` None): the pace
    that brings its COM ``com`` (2,) m to ``target`` (2,) m in ``t_left`` s, ``[plan] arrive_before`` s
    before the ball reaches the interception point, not as soon as it can (a body that comes early at
    full speed runs past), and None (the gait's own top speed) once that time has come. After the ball
    touches: 0, steps only to come to rest (walking back to the stop at full speed overshoots it again
    and again; docs/results.md)."""
    if contact_time is not None:
        return 0.0
    if t_left <= 0.0:
        return None
    return _dist(com, target) / t_left


def transport(t: float, side: str, plan_: Plan, com: np.ndarray, span: float, end: float,
              start: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The palm's target (3,) m and its velocity (3,) m/s of a catch at ``t`` s: from
    ``start`` (the point (3,) m where the swing starts now and its velocity (3,) m/s: the hands' rise,
    ``Rise.point``; None: the ready pose at rest) to the interception target of ``plan_`` on a
    minimum-jerk schedule over ``span`` s (gains.toml [transport] time), ending ``end`` s ([transport] end)
    before the planned interception time, so the hand is fastest about 0.3 s before the ball arrives and
    gets there just in time, as people's does. ``com`` (3,) m: the COM now; a lunge or a walk carries the
    ready pose and the shoulder along with it (``planner.carried``).

    The palm swings about its shoulder (``swing``, ``Geometry.shoulder``): its distance from the shoulder
    and its direction change together, so the path never comes nearer the shoulder than its two ends. A
    straight path from the ready pose in front of the chest to a ball above and beside the shoulder passes
    close by it, and the elbow, whose target follows the palm's distance (``reaching.Reaching.elbow_for``),
    folds shut and has to open again late.

    A walking catch's swing may set out from a hanging arm (``Episode.swing_times``), toward a palm target
    above and behind the shoulder until the walk gets under it (a high ball met walking back); along the
    great circle the arm went out to the side and back, where it could not lift, and missed the high
    balls of the catchability map (docs/results.md). Turning wider than 120 degrees it passes straight
    ahead of the shoulder instead. Standing and lunging catches keep the great circle, on which their
    step tier caught a little more (docs/realism.md)."""
    s, ds = minimum_jerk(t, plan_.interception_time - end - span, span)
    shoulder = (plan_.geometry or geometry()).shoulder[side] + carried(plan_, com)
    begin, moving = start if start is not None else (hand_goal("ready", side, plan_, com), np.zeros(3))
    point, rate = swing(begin, hand_goal("adapting", side, plan_, com), shoulder, s, ahead=plan_.walk_to is not None)
    return point, ds * rate + (1.0 - s) * moving


class Rise:
    """The hands' first movement in a catch: from where each palm is at the reaction
    (carried along with the COM's horizontal movement since) to the ready pose in front of the chest
    (``planner.hand_goal``), on a minimum-jerk schedule slow enough that the palm moves at most
    ``speed`` m/s (gains.toml [transport] rise_speed). A hand snapped up to the ready pose at the
    reaction is at its fastest then, long before the ball arrives; people's hands are fastest about
    0.24 s before contact (rigs/human_ranges.toml), in the swing to the ball (``transport``), which
    starts from wherever the rise has got to."""

    def __init__(self, start: float, palms: dict, com: np.ndarray, span: float):
        """From ``start`` s over ``span`` s; ``palms``: side -> where the palm was then (3,) m, the COM
        at ``com`` (3,) m."""
        self.start, self.palms, self.com, self.span = start, palms, com.copy(), span

    @classmethod
    def begin(cls, t: float, palms: dict, com: np.ndarray, plan_: Plan, speed: float) -> "Rise":
        """The rise from ``t`` s of the palms ``palms`` (side -> (3,) m) toward the ready pose of
        ``plan_``, the COM at ``com`` (3,) m: over the time a minimum-jerk move of the farther palm's
        distance takes at peak speed ``speed`` m/s (1.875 times distance over time)."""
        far = max(_dist(hand_goal("ready", s, plan_, com), p) for s, p in palms.items())
        return cls(t, palms, com, max(1.875 * far / speed, 1e-3))

    def point(self, t: float, side: str, com: np.ndarray, plan_: Plan) -> tuple[np.ndarray, np.ndarray]:
        """The rising palm's target (3,) m and velocity (3,) m/s of ``side`` at ``t`` s, the COM at
        ``com`` (3,) m."""
        s, ds = minimum_jerk(t, self.start, self.span)
        hang = self.palms[side] + np.array([com[0] - self.com[0], com[1] - self.com[1], 0.0])
        ready = hand_goal("ready", side, plan_, com)
        return hang + s * (ready - hang), ds * (ready - hang)


def minimum_jerk(t: float, start: float, span: float) -> tuple[float, float]:
    """The share 0-1 of a minimum-jerk move from ``start`` s over ``span`` s done at ``t`` s (0 before,
    1 after) and its rate 1/s."""
    tau = min(max((t - start) / span, 0.0), 1.0)
    return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau)), 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / span


def swing(start: np.ndarray, end: np.ndarray, centre: np.ndarray, s: float, ahead: bool = False
          ) -> tuple[np.ndarray, np.ndarray]:
    """The point (3,) m a fraction ``s`` (0-1) of the way from ``start`` to ``end`` (3,) m about
    ``centre`` (3,) m, and its derivative d point / d s (3,) m: its distance from the centre interpolated
    linearly, its direction along the great circle or, with ``ahead`` and a turn wider than WIDE_SWING,
    along two arcs through straight ahead of the centre (FORWARD), as people raise an arm to a ball above
    them."""
    a, b = start - centre, end - centre
    ra, rb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    ua, ub = a / ra, b / rb
    r, dr = ra + s * (rb - ra), rb - ra
    wide = ahead and float(ua @ ub) < WIDE_SWING
    first, second = (_angle(ua, FORWARD), _angle(FORWARD, ub)) if wide else (0.0, 0.0)
    if min(first, second) > 1e-6:           # through FORWARD (neither end is FORWARD itself)
        at = s * (first + second)
        if at <= first:
            u, du = _arc(ua, FORWARD, at / first)
            du = du * (first + second) / first
        else:
            u, du = _arc(FORWARD, ub, (at - first) / second)
            du = du * (first + second) / second
    else:
        u, du = _arc(ua, ub, s)
    return centre + r * u, dr * u + r * du


def _angle(ua: np.ndarray, ub: np.ndarray) -> float:
    """rad between the unit vectors ``ua`` and ``ub`` (3,)."""
    return math.acos(min(max(float(ua @ ub), -1.0), 1.0))


def _arc(ua: np.ndarray, ub: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """The unit vector (3,) a fraction ``s`` (0-1) of the way from ``ua`` to ``ub`` (3,) along the great
    circle, and its derivative d u / d s (3,)."""
    angle = _angle(ua, ub)
    if angle < 1e-6:
        return ua + s * (ub - ua), ub - ua
    sin = math.sin(angle)
    return ((math.sin((1.0 - s) * angle) * ua + math.sin(s * angle) * ub) / sin,
            angle * (-math.cos((1.0 - s) * angle) * ua + math.cos(s * angle) * ub) / sin)


def at_least(give: Give, least: float) -> Give:
    """``give`` with a stopping distance of at least ``least`` m (gains.toml [catch] give_min). The
    work-energy principle (thesis Eq. 4.2) gives the shortest give that stops the ball within F_max,
    m v^2 / (2 F_max); people give more than that, 0.15-0.40 m (rigs/human_ranges.toml), and a longer
    give only lowers the force that stops the ball."""
    return give if give.distance >= least else replace(give, distance=least)


def phase_gains(gains: dict) -> dict:
    """{phase: {"hand": (kp N/m, kd N s/m), "com": (kp N/m, kd N s/m)}}: the virtual-force gains of each
    phase, thesis Table 4.1 (``[phases.*]`` of gains.toml) times ``[phase_scale]`` hand_scale and com_scale."""
    scale = gains["phase_scale"]
    return {phase: {part: (g[f"{part}_kp"] * scale[f"{part}_scale"], g[f"{part}_kd"] * scale[f"{part}_scale"])
                    for part in ("hand", "com")}
            for phase, g in gains["phases"].items()}


def _norm(v: np.ndarray) -> float:
    """Euclidean length of a small vector: np.linalg.norm's sqrt(v . v), in plain floats (numpy's dot of
    a few numbers sums their products in order, as here)."""
    total = 0.0
    for x in v.tolist():
        total += x * x
    return math.sqrt(total)


def _dist(a: np.ndarray, b: np.ndarray) -> float:
    """Euclidean distance of two small vectors (m), in plain floats (``_norm``)."""
    total = 0.0
    for x, y in zip(np.asarray(a, float).tolist(), np.asarray(b, float).tolist()):
        total += (x - y) * (x - y)
    return math.sqrt(total)


def simulate(throw: ThrowSpec, config: CatchConfig = CatchConfig(), *, seed: int = 0,
             schedule=None, gains: dict | None = None) -> EpisodeResult:
    """Simulate one catch of ``throw`` and return its result (see EpisodeResult). ``schedule`` decides
    phase changes (default: ``config.schedule``, the bundled policy or the gains file's FixedSchedule);
    ``gains`` replaces rigs/catcher/gains.toml."""
    return Episode(throw, config, seed, schedule, gains).run()
