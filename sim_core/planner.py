"""Catch planning (thesis chapter 4): strategy, interception point, standing point, phase targets.

``plan(throw, config)`` looks at the predicted ball path once, right after release, and chooses
  - the strategy: left hand for balls passing on the catcher's left (+X), right hand on the right, both
    hands near the midline (thesis 4.2.2);
  - the interception hand position q* on the path: q* = argmin alpha E_d + beta E_t over the reachable
    part of the path (Eq. 4.3), E_d the squared distance from the hand's comfortable point, E_t = -time
    the ball needs to get there (later points leave more time);
  - the interception COM position: where the body stands when the hand meets q*.
A ball with no reachable point is declined, with the reason (the thesis' reachability rule).

``PhaseTargets`` gives, for each phase, where the hands and COM should go and with which gains
(Table 4.1 data in rigs/catcher/gains.toml); ``FixedSchedule`` moves on to the next phase by
documented thresholds on the ball's time to interception.

The lengths below are the bundled body's; ``geometry(spec)`` gives them for a body of another size
(``Geometry``: measured from its model, or the bundled values times the length ratio l).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from .body import body_facts_of, catcher_body
from .bodyspec import BodySpec, scaled_gains
from .config import CatchConfig
from .grasp import one_hand_holds
from .result import PHASES
from .skills import load_gains
from .throws import ThrowSpec

BODY = catcher_body()
SHOULDER = BODY.shoulder                  # side -> (3,) m, the shoulders of the catcher standing at the origin
COMFORT = np.array([0.0, -0.45, -0.1])    # m, comfortable hand point relative to the shoulder (arm out)
BOTH_CENTRE = np.array([0.0, -0.50, 1.30])  # m, where two hands meet most comfortably (forearms clear of the chest)
BOTH_ANCHOR = 0.5 * (SHOULDER["L"] + SHOULDER["R"])   # (3,) m, between the shoulders
REACH = BODY.arm_reach   # m, farthest palm distance from the shoulder: the arm straight
LEAN = 0.059          # m, the waist leaning all it can adds this to the reach: tried last, with the largest lunge
LEAN_REACH = REACH + LEAN
LEAN_BEHIND = 0.1     # m, and then a ball beside the body may be met this far behind the frontal plane
NEAREST = 0.45        # m, nearest palm distance from the shoulder (closer, the forearm meets the chest)
FRONT = -0.12         # m, the hands meet the ball in front of the chest: y at most this
BOTH_REACH = 0.6      # m, farthest two-hand point from BOTH_ANCHOR
HEIGHT_LIMITS = (0.75, 2.1)  # m, reachable palm heights standing (P_miny, P_maxy of Eq. 4.3)
HANDS = {"left": "the left hand", "right": "the right hand", "both": "both hands"}   # a strategy in words
MIDLINE = 0.14        # m, balls passing closer than this to the midline are caught with both hands
EARLIEST = 0.45       # s after release: the hands cannot be anywhere sooner
EARLIEST_LEFT = 0.1   # s, a plan changed on the way meets the ball no sooner than this after the change
PALM_HALF_THICKNESS = BODY.palm_half_thickness   # m
TWO_HAND_SQUEEZE = 0.012      # m, two palms aim this much inside the ball's surface so it cannot slip between
LUNGE_SHIFTS = (0.2, 0.28, 0.36)   # m, sideways body shifts a lunge may aim for, tried smallest first: a lunge
                                   # falls onto its stepping foot, so that foot lands no nearer than where the
                                   # falling COM is carried (a 0.12 m shift, its foot 0.33 m out, left the COM
                                   # over the foot's outer edge while the arm reached; docs/bodies.md)
LUNGE_FOOT_RATIO = 2.0             # the stepping foot moves this many times the body shift
LUNGE_READY = 0.85                 # s after release before a lunging catcher can meet the ball
WALK_LATERAL = np.arange(0.3, 1.51, 0.05)   # m, sideways body moves a walk may aim for
WALK_NEAR = np.arange(0.0, 0.29, 0.05)       # m, and, tried after all of those, nearly straight ahead or back
WALK_DEPTH = np.arange(-0.6, 0.61, 0.1)     # m, with these forward (-) or backward (+) parts
LUNGE_FOOT = 0.09, -0.04           # m, the stepping foot's start (x on the left, y): beside the hip
BESIDE, ABOVE = 0.3, 1.75          # m, a ball this far aside of the body or this high may be met behind it
READY_HAND = {"L": np.array([0.2, -0.3, 1.12]), "R": np.array([-0.2, -0.3, 1.12])}  # m, thesis 4.2.1
UP = np.array([0.0, 0.0, 1.0])     # the world's vertical


@dataclass(frozen=True)
class Geometry:
    """The planner's lengths for one body (m; see the module's constants of the same names): measured
    from its model (shoulder, reach, palm_half_thickness, standing_com: body.BodyFacts); both_centre and
    ready_hand held relative to the shoulders, by the arm's reach over the bundled arm's (a); the highest
    reachable palm by the shoulder's height plus the arm's reach; all the rest the bundled body's values
    times its length ratio l (``geometry``). The nearest palm, the comfortable hand point and the two-hand
    reach go with the trunk they are kept clear of and lean with, so with l, not with the arm."""

    shoulder: dict
    comfort: np.ndarray
    both_centre: np.ndarray
    both_anchor: np.ndarray
    reach: float
    lean_reach: float
    lean_behind: float
    nearest: float
    front: float
    both_reach: float
    height_limits: tuple
    midline: float
    palm_half_thickness: float
    lunge_shifts: tuple
    lunge_foot: tuple
    walk_lateral: tuple
    walk_near: tuple
    walk_depth: tuple
    beside: float
    above: float
    ready_hand: dict
    standing_com: np.ndarray


@functools.lru_cache(maxsize=16)
def geometry(spec: BodySpec = BodySpec.bundled()) -> Geometry:
    """The planner's Geometry of the body ``spec`` (the module's constants for the bundled one)."""
    facts = body_facts_of(spec)
    k, a = facts.scale, facts.arm_reach / REACH
    shoulder = facts.shoulder
    anchor = 0.5 * (shoulder["L"] + shoulder["R"])
    low, high = HEIGHT_LIMITS
    high = high + (shoulder["L"][2] - SHOULDER["L"][2]) + (facts.arm_reach - REACH)
    return Geometry(
        shoulder=shoulder, comfort=COMFORT * k, both_centre=_moved(BOTH_CENTRE, BOTH_ANCHOR, anchor, a),
        both_anchor=anchor, reach=facts.arm_reach, lean_reach=facts.arm_reach + LEAN * k,
        lean_behind=LEAN_BEHIND * k, nearest=NEAREST * k, front=FRONT * k, both_reach=BOTH_REACH * k,
        height_limits=(low * k, high), midline=MIDLINE * k, palm_half_thickness=facts.palm_half_thickness,
        lunge_shifts=tuple(s * k for s in LUNGE_SHIFTS), lunge_foot=tuple(v * k for v in LUNGE_FOOT),
        walk_lateral=tuple(WALK_LATERAL * k), walk_near=tuple(WALK_NEAR * k), walk_depth=tuple(WALK_DEPTH * k),
        beside=BESIDE * k, above=ABOVE * k,
        ready_hand={s: _moved(v, SHOULDER[s], shoulder[s], a) for s, v in READY_HAND.items()},
        standing_com=facts.standing_com)


def _moved(point: np.ndarray, origin: np.ndarray, new_origin: np.ndarray, a: float) -> np.ndarray:
    """``point`` (3,) m of the bundled body, held relative to its ``origin`` (3,) m, for a body whose
    origin is ``new_origin`` and whose arm is ``a`` times as long: written so that it is ``point`` itself,
    bit for bit, when nothing moved (origin equal, a exactly 1)."""
    return point + (new_origin - origin) + (point - origin) * (a - 1.0)


@dataclass(frozen=True)
class Plan:
    """The plan of one catch. strategy "left" | "right" | "both"; interception_point (3,) m (ball centre
    at interception); interception_time s after release; interception_com (3,) m; hands: side -> palm
    target (3,) m at interception; normals: side -> the way that palm faces (3,); step: (side, (2,) m)
    a lunge step to take first, or None; walk_to: (2,) m the standing point the COM walks to first, or
    None; declined and reason; geometry: the body's Geometry (None: the bundled body's)."""

    strategy: str
    interception_point: np.ndarray
    interception_time: float
    interception_com: np.ndarray
    hands: dict
    declined: bool = False
    reason: str = ""
    normals: dict | None = None
    step: tuple | None = None
    walk_to: np.ndarray | None = None
    geometry: Geometry | None = None


def choose_strategy(throw: ThrowSpec, forced: str = "auto", midline: float = MIDLINE) -> str:
    """Which hand(s) to use, from where the ball passes the catcher's frontal plane (thesis Fig. 4.3);
    both for a ball too large or heavy for one hand."""
    if forced != "auto":
        return {"left": "left", "right": "right", "both": "both"}[forced]
    if not one_hand_holds(throw.ball):
        return "both"                       # too large or heavy for one hand (grasp.one_hand_holds)
    t = throw.time_at_plane(0.0)
    x = float(throw.position(t if math.isfinite(t) else 1.0)[0])
    if abs(x) < midline:
        return "both"
    return "left" if x > 0 else "right"


def sides_of(strategy: str) -> tuple[str, ...]:
    return {"left": ("L",), "right": ("R",), "both": ("L", "R")}[strategy]


def plan(throw: ThrowSpec, config: CatchConfig = CatchConfig(), *, alpha: float = 1.0,
         beta: float = 0.05, gains: dict | None = None) -> Plan:
    """Plan the catch of ``throw`` for a catcher standing at the origin (see module docstring). If no
    point of the path can be reached standing, the body moves first (``body_moves``): a lunge (one side
    step, then leaning over the wide stance), or a hurried walk to a standing point. ``gains`` replaces
    rigs/catcher/gains.toml (scaled for ``config.body``), whose [plan] says how soon such a walk gets
    there. The body is ``config.body`` (``geometry``)."""
    geo = geometry(config.body)
    standing = geo.standing_com
    strategy = choose_strategy(throw, config.strategy, geo.midline)
    t_plane = throw.time_at_plane(0.0)
    t_end = path_end(throw, config.max_time)
    times = np.arange(EARLIEST, max(t_end, EARLIEST) + 1e-9, 0.005)
    path = throw.position(times)
    if times.size == 0 or t_end <= EARLIEST:
        reason = f"the ball arrives {t_end:.2f} s after release, too soon to react (at least {EARLIEST} s)"
        return Plan(strategy, throw.position(t_end), float(t_end), standing.copy(), {}, True, reason,
                    geometry=geo)
    x_pass = float(throw.position(t_plane if math.isfinite(t_plane) else 1.0)[0])
    lateral = np.array([1.0 if x_pass > 0 else -1.0, 0.0, 0.0])
    timing = (gains or scaled_gains(load_gains(), config.body))["plan"]
    moves = body_moves(strategy, lateral, timing["walk_start"], timing["walk_speed"], geo)
    for kind, shift, arm_reach, behind, ready in moves:
        ok, checks, dist, comfort = reachable(path, strategy, shift, arm_reach, behind, geo)
        ok &= times >= ready
        if ok.any():
            break
    else:
        ok, checks, dist, _ = reachable(path, strategy, np.zeros(3), geo=geo)
        i = int(np.argmin(dist))
        why = [name for name, passed in checks.items() if not passed[i]]
        how = ("standing" if len(moves) == 1 else
               f"standing, with a {max(geo.lunge_shifts):.2f} m lunge and a lean, or walking there in time")
        reason = (f"no point of the ball's path can be reached with {HANDS[strategy]}, {how}: where it "
                  f"comes nearest, at {path[i].round(2).tolist()} m, it is {' and '.join(why)}")
        return Plan(strategy, path[i], float(times[i]), standing.copy(), {}, True, reason, geometry=geo)
    i = best_point(path, times, ok, comfort, alpha, beta)
    point = path[i]
    step = walk_to = None
    if kind == "lunge":
        side = "L" if lateral[0] > 0 else "R"          # the foot on the ball's side steps out
        x, y = geo.lunge_foot
        foot = np.array([x if side == "L" else -x, y])
        step = (side, foot + LUNGE_FOOT_RATIO * shift[:2])
    elif kind == "walk":
        walk_to = standing[:2] + shift[:2]
    return Plan(strategy, point, float(times[i]), standing + shift,
                palm_targets(strategy, point, throw, times[i], geo.palm_half_thickness),
                normals=palm_normals(strategy, throw, times[i]), step=step, walk_to=walk_to, geometry=geo)


def path_end(throw: ThrowSpec, max_time: float) -> float:
    """The last time s after release at which the planner considers the ball: 0.15 s after it crosses the
    catcher's frontal plane, and at most ``max_time`` s (the episode's end; all of it for a ball that never
    crosses the plane)."""
    t_plane = throw.time_at_plane(0.0)
    return min(t_plane + 0.15, max_time) if math.isfinite(t_plane) else max_time


def best_point(path: np.ndarray, times: np.ndarray, ok: np.ndarray, comfort: np.ndarray, alpha: float = 1.0,
               beta: float = 0.05) -> int:
    """Index of q* = argmin alpha E_d + beta E_t (Eq. 4.3) over the points of ``path`` (n, 3) m at ``times``
    (n,) s where ``ok`` (n,) holds, E_d the squared distance from ``comfort`` (3,) m, E_t = -time."""
    energy = alpha * np.sum((path - comfort) ** 2, axis=1) - beta * times
    energy[~ok] = np.inf
    return int(np.argmin(energy))


def replan(plan_: Plan, throw: ThrowSpec, shoulder: np.ndarray, t: float,
           config: CatchConfig = CatchConfig()) -> Plan:
    """The plan of a one-hand catch whose body is not where it was planned to be: its hand's
    shoulder is at ``shoulder`` (3,) m at ``t`` s. If the planned palm target is out of that shoulder's
    reach, meet the ball at the best point of its path (after ``t`` + EARLIEST_LEFT s, up to ``path_end``)
    that the arm reaches from there, if there is one; otherwise keep the plan."""
    geo = geometry(config.body)
    side = sides_of(plan_.strategy)[0]
    if plan_.strategy == "both" or np.linalg.norm(plan_.hands[side] - shoulder) <= geo.reach:
        return plan_
    times = np.arange(t + EARLIEST_LEFT, path_end(throw, config.max_time), 0.005)
    if times.size == 0:
        return plan_
    path = throw.position(times)
    ok, _, _, comfort = reachable(path, plan_.strategy, shoulder - geo.shoulder[side], geo=geo)
    if not ok.any():
        return plan_
    i = best_point(path, times, ok, comfort)
    return replace(plan_, interception_point=path[i], interception_time=float(times[i]),
                   hands=palm_targets(plan_.strategy, path[i], throw, times[i], geo.palm_half_thickness),
                   normals=palm_normals(plan_.strategy, throw, times[i]))


def body_moves(strategy: str, lateral: np.ndarray, walk_start: float, walk_speed: float,
               geo: Geometry | None = None) -> list[tuple]:
    """The ways the body may move to reach a ball, in the order they are tried: (kind "stand" | "lunge" |
    "walk", body shift (3,) m, arm reach m, how far behind the frontal plane a ball beside the body may be
    met m, earliest time s after release the hand can meet the ball there). ``lateral`` (3,) the unit
    vector toward the side the ball passes. The body lunges (one wide side step,
    the smallest shift first, then the widest with a full lean), then walks to a standing point
    (the nearest first) when there is time: the hand meets the ball there ``walk_start`` s after release
    plus the distance over ``walk_speed`` m/s at the earliest. Standing points nearly straight ahead or
    back (``geo.walk_near`` aside) come after all of those: for a ball in front or behind that no walk to
    the side reaches, not instead of one. ``geo``: the body's Geometry (None: the bundled body's)."""
    geo = geo or geometry()
    zero = np.zeros(3)
    reach = geo.reach
    moves = [("stand", zero, reach, 0.0, 0.0)]
    moves += [("lunge", shift * lateral, reach, 0.0, LUNGE_READY) for shift in geo.lunge_shifts]
    moves.append(("lunge", geo.lunge_shifts[-1] * lateral, geo.lean_reach, geo.lean_behind, LUNGE_READY))
    side = float(lateral[0])
    walks = walk_shifts(side, geo.walk_lateral, geo.walk_depth) + walk_shifts(side, geo.walk_near, geo.walk_depth)
    moves += [("walk", d, reach, 0.0, walk_start + length / walk_speed) for d, length in walks]
    return moves


@functools.lru_cache(maxsize=4)
def walk_shifts(lateral_x: float, aside: tuple, depth: tuple) -> tuple[tuple[np.ndarray, float], ...]:
    """The standing points a walk may go to, ``aside`` m toward the side ``lateral_x`` (+1 or -1, along X)
    by ``depth`` m along Y (WALK_LATERAL, WALK_DEPTH): (body shift (3,) m, its horizontal length m), the
    nearest first. Shared between plans: read only."""
    walks = [np.array([x * lateral_x, y, 0.0]) for x in aside for y in depth]
    walks.sort(key=lambda d: float(np.hypot(d[0], d[1])))
    for d in walks:
        d.flags.writeable = False
    return tuple((d, float(np.hypot(d[0], d[1]))) for d in walks)


def reachable(path: np.ndarray, strategy: str, shift: np.ndarray, arm_reach: float | None = None,
              behind: float = 0.0, geo: Geometry | None = None):
    """Which points of ``path`` (n, 3) m the hand(s) of ``strategy`` can reach with the body moved by
    ``shift`` (3,) m, one arm reaching ``arm_reach`` m and a ball beside the body met up to ``behind`` m
    behind the frontal plane: (ok (n,) bool, {reason: (n,) bool}, distance from the shoulder (n,) m,
    comfortable hand point (3,) m). ``arm_reach`` None: the arm's (``geo.reach``); ``geo``: the body's
    Geometry (None: the bundled body's)."""
    geo = geo or geometry()
    if strategy == "both":
        anchor, comfort, reach = geo.both_anchor + shift, geo.both_centre + shift, geo.both_reach
    else:
        side = sides_of(strategy)[0]
        shoulder = geo.shoulder[side]
        anchor, comfort = shoulder + shift, shoulder + geo.comfort + shift
        reach = geo.reach if arm_reach is None else arm_reach
    dist = np.linalg.norm(path - anchor, axis=1)
    beside_or_above = (np.abs(path[:, 0] - shift[0]) > geo.beside) | (path[:, 2] > geo.above)
    y = path[:, 1] - shift[1]
    in_front = (y <= geo.front) | (beside_or_above & (y <= behind))
    low, high = geo.height_limits
    checks = {
        "beyond the arm's reach": dist <= reach,
        "too close to the chest": dist >= geo.nearest,
        "behind the catcher": in_front,
        "too low": path[:, 2] >= low,
        "too high": path[:, 2] <= high,
    }
    return np.logical_and.reduce(list(checks.values())), checks, dist, comfort


def palm_normals(strategy: str, throw: ThrowSpec, t: float) -> dict:
    """Which way each palm should face (3,) at interception: one hand faces the oncoming ball; two hands
    face each other across the ball's path."""
    v = throw.velocity_at(t)
    toward_ball = -v / max(float(np.linalg.norm(v)), 1e-9)
    if strategy != "both":
        return {sides_of(strategy)[0]: toward_ball}
    across = _across(v)
    return {"L": -across, "R": across}


def _across(v: np.ndarray) -> np.ndarray:
    """Horizontal unit vector across the direction ``v`` (3,), pointing to the catcher's left (+X)."""
    across = np.cross(v, [0.0, 0.0, 1.0])
    n = np.linalg.norm(across)
    across = across / n if n > 1e-6 else np.array([1.0, 0.0, 0.0])
    return -across if across[0] < 0 else across


def palm_targets(strategy: str, point: np.ndarray, throw: ThrowSpec, t: float,
                 palm_half_thickness: float = PALM_HALF_THICKNESS) -> dict:
    """Palm positions (3,) m that put the hand(s) on the ball's path at ``point``. One hand: the palm
    just behind the ball, facing it. Both hands: palms either side of the ball, across its flight.
    ``palm_half_thickness`` m: the body's (Geometry)."""
    if strategy != "both":
        v = throw.velocity_at(t)
        behind = (throw.ball.radius + palm_half_thickness) * v / max(float(np.linalg.norm(v)), 1e-9)
        return {sides_of(strategy)[0]: point + behind}
    across = _across(throw.velocity_at(t))
    gap = throw.ball.radius + palm_half_thickness - TWO_HAND_SQUEEZE
    return {"L": point + gap * across, "R": point - gap * across}


# ---- phases -----------------------------------------------------------------------------------------

class FixedSchedule:
    """The baseline phase timing: move on from ready when the ball is ``reach_at`` s from interception,
    from reaching when it is ``adapt_at`` s away. The catching phase starts at contact (not chosen)."""

    name = "fixed"

    def __init__(self, reach_at: float = 0.6, adapt_at: float = 0.3):
        self.reach_at, self.adapt_at = reach_at, adapt_at

    def move_on(self, phase: str, t_ball: float, d_hand: float, d_com: float) -> bool:
        """Whether to leave ``phase`` now, given the ball's time to interception ``t_ball`` s."""
        if phase == "ready":
            return t_ball <= self.reach_at
        if phase == "reaching":
            return t_ball <= self.adapt_at
        return False


def next_phase(phase: str) -> str:
    i = PHASES.index(phase)
    return PHASES[min(i + 1, PHASES.index("adapting"))]


def carried(plan_: Plan, com: np.ndarray | None) -> np.ndarray:
    """How far (3,) m a lunging or walking catch has carried its shoulders and ready pose from where the
    body stood: the COM's horizontal offset from the standing COM, ``com`` (3,) m being where it is now.
    Zero for a standing catch, or with no ``com``."""
    if com is None or (plan_.walk_to is None and plan_.step is None):
        return np.zeros(3)
    standing = (plan_.geometry or geometry()).standing_com
    return np.array([com[0] - standing[0], com[1] - standing[1], 0.0])


def hand_goal(phase: str, side: str, plan_: Plan, com: np.ndarray | None = None) -> np.ndarray:
    """Palm target (3,) m of ``side`` in ``phase`` before contact: the ready pose in front of the chest,
    then part way (reaching) and all the way (adapting) to the interception palm target. A lunging or
    walking catch carries the ready pose along with the body (``carried``): ``com`` (3,) m is where its
    COM is now."""
    final = plan_.hands[side]
    ready = (plan_.geometry or geometry()).ready_hand[side] + carried(plan_, com)
    if phase == "ready":
        return ready
    if phase == "reaching":
        return ready + 0.75 * (final - ready)
    return final


@dataclass
class Meet:
    """The start of the catching phase, when the ball is almost touching the hand (thesis 4.2.1): from
    ``start`` s the palms move along the ball's direction ``u`` (3,), speeding up uniformly to ``speed``
    m/s over ``lead`` s, so the ball meets a hand already moving with it and is stopped more gently (a
    palm at rest stops it within a few milliseconds), at about the 1.4-3.1 m/s people's hands move at
    when the ball touches (rigs/human_ranges.toml). If the ball has not touched by 2 ``lead`` s they
    stop.
    """

    start: float
    u: np.ndarray
    speed: float
    lead: float

    @classmethod
    def begin(cls, t: float, ball_vel: np.ndarray, lead: float, fraction: float, top: float) -> "Meet":
        """A meet starting at ``t`` s for a ball moving at ``ball_vel`` (3,) m/s; the palms reach
        ``fraction`` of its speed, at most ``top`` m/s."""
        speed = float(np.linalg.norm(ball_vel))
        return cls(t, ball_vel / max(speed, 1e-9), min(fraction * speed, top), lead)

    def offset(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Palm displacement (3,) m from its interception target, and velocity (3,) m/s, at ``t`` s."""
        dt = min(t - self.start, 2.0 * self.lead)
        ramp = min(dt, self.lead)
        s = 0.5 * self.speed * ramp**2 / self.lead + self.speed * (dt - ramp)
        v = 0.0 if dt >= 2.0 * self.lead else self.speed * ramp / self.lead
        return s * self.u, v * self.u


@dataclass
class Give:
    """The catching phase's give (thesis Eqs. 4.1-4.2): after contact the palm travels with the ball along
    its incoming direction ``u`` (3,) over d_s = m v^2 / (2 F_max) m (v the ball's speed at contact),
    slowing uniformly from its speed at contact, then holds.

    start (3,) m palm at contact; speed m/s of the palm along ``u`` at contact; distance d_s m.
    """

    start: np.ndarray
    u: np.ndarray
    speed: float
    distance: float

    @classmethod
    def at_contact(cls, palm: np.ndarray, ball_vel: np.ndarray, mass: float, f_max: float,
                   palm_vel: np.ndarray | None = None) -> "Give":
        """The give of a palm at ``palm`` (3,) m that a ball of ``mass`` kg moving at ``ball_vel`` (3,) m/s
        has just touched; ``f_max`` N. The palm starts at its own speed along the ball's direction
        (``palm_vel`` (3,) m/s, after a meet), at least a quarter of the ball's; without ``palm_vel``
        at the ball's."""
        speed = float(np.linalg.norm(ball_vel))
        u = ball_vel / speed if speed > 1e-6 else np.zeros(3)
        start = speed if palm_vel is None else max(float(palm_vel @ u), 0.25 * speed)
        return cls(palm.copy(), u, start, mass * speed**2 / (2.0 * f_max))

    def clear_of(self, point: np.ndarray, fronts: list[np.ndarray], forward: np.ndarray,
                 clearance: float) -> "Give":
        """This give turned down when ``point`` (3,) m, the ball between two palms, carried along it would
        end less than ``clearance`` m in front of one of ``fronts`` (3,) m (the chest's and the head's
        centres) along the body's horizontal ``forward`` (3,) unit vector: it is aimed instead at that end
        moved forward to ``clearance`` and down as much, with its distance and speed kept, so the ball ends
        about that far in front. A ball caught with both hands in front of the face is brought down in
        front of the chest, as people do, not into the face."""
        end = point + self.distance * self.u
        short = clearance - min(float((end - p) @ forward) for p in fronts)
        if short <= 0 or self.distance <= 0:
            return self
        way = end + short * (forward - UP) - point
        return replace(self, u=way / np.linalg.norm(way))

    def passing(self, centre: np.ndarray, radius: float, tries: int = 4) -> "Give":
        """This give turned, its distance and speed kept, so that the palm's straight path passes at least
        ``radius`` m from ``centre`` (3,) m, as far as a path from its start can: up to ``tries`` times,
        its end is moved away from ``centre`` across the path by what the nearest point lacks (scaled up
        where that point lies early on the path). A ball caught beside or above the head was given back
        past it, and the hand struck the head."""
        if self.distance <= 0 or not self.u.any():
            return self
        way = self.distance * self.u
        for _ in range(tries):
            t = min(max(float((centre - self.start) @ way) / float(way @ way), 0.0), 1.0)
            away = self.start + t * way - centre
            gap = float(np.linalg.norm(away))
            if gap >= radius or t <= 0.0 or gap < 1e-9:
                break
            way = way + (radius - gap) / max(t, 0.5) * away / gap
            way *= self.distance / float(np.linalg.norm(way))
        u = way / np.linalg.norm(way)
        return self if np.array_equal(u, self.u) else replace(self, u=u)

    def target(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Palm position (3,) m and velocity (3,) m/s ``t`` s after contact."""
        if self.speed <= 1e-6 or self.distance <= 0:
            return self.start, np.zeros(3)
        decel = self.speed**2 / (2.0 * self.distance)
        tc = min(t, self.speed / decel)
        s = self.speed * tc - 0.5 * decel * tc**2
        v = self.speed - decel * tc
        return self.start + s * self.u, v * self.u
