"""What planning alone allows a walking catcher: for a throw, the standing points of a grid from which the
hand(s) reach the ball's path in time (``walks``), the lowest average walking speed that makes it plannable
(``speed_needed``), and an upper bound on how far any walking gait of this body gets sideways by a given
time, the ideal sidestep of a linear inverted pendulum (``fastest_sidestep``, ``sidestep_distance``). No
episode is run. ``tools/walk_speed_needed.py`` prints these figures for suite throws.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from . import planner
from .body import catcher_body
from .config import CatchConfig
from .episode import REACTION

GRID = [(x, y) for x in np.arange(0.0, 1.81, 0.05) for y in planner.WALK_DEPTH]   # m, standing points aside


def ball_path(throw):
    """(times (n,) s, ball positions (n, 3) m, strategy, side): the part of the path the planner
    considers, every 5 ms, the hand(s) it catches with, and +1 or -1 for the ball passing left or right."""
    times = np.arange(planner.EARLIEST, planner.path_end(throw, CatchConfig().max_time), 0.005)
    side = 1.0 if throw.position(throw.time_at_plane(0.0))[0] > 0 else -1.0
    return times, throw.position(times), planner.choose_strategy(throw), side


def walks(throw, arm_reach: float = planner.REACH, behind: float = 0.0) -> list[tuple[float, float]]:
    """[(distance m, latest time s)]: for each standing point of GRID (sideways toward the ball, forward
    or back) from which the hand(s) reach the ball's path with ``arm_reach`` m (and ``behind`` m behind
    the frontal plane, see planner.reachable), how far the body moves and the latest time it may arrive
    there. Distance 0 is standing."""
    times, path, strategy, side = ball_path(throw)
    out = []
    for x, y in GRID:
        ok = planner.reachable(path, strategy, np.array([side * x, y, 0.0]), arm_reach, behind)[0]
        if ok.any():
            out.append((math.hypot(x, y), float(times[ok].max())))
    return out


def speed_needed(throw, walk_start: float) -> float:
    """The lowest average walking speed m/s that makes ``throw`` plannable (0 when standing or a lunge
    will do, inf when no standing point of the grid reaches it)."""
    times, path, strategy, side = ball_path(throw)
    lateral = np.array([side, 0.0, 0.0])
    best = np.inf
    for kind, shift, reach, behind, ready in planner.body_moves(strategy, lateral, 0.0, 1.0):
        soon_enough = times >= (ready if kind == "lunge" else 0.0)
        ok = planner.reachable(path, strategy, shift, reach, behind)[0] & soon_enough
        if not ok.any():
            continue
        if kind != "walk":
            return 0.0
        latest = float(times[ok].max())
        if latest > walk_start:
            best = min(best, ready / (latest - walk_start))     # ready = the walk's length at 1 m/s
    return best


@functools.lru_cache(maxsize=None)
def fastest_sidestep(step: float, spread: float = 0.8, gap: float = 0.065, height: float = 0.95) -> float:
    """The fastest average speed m/s of a periodic sidestep of a linear inverted pendulum of COM ``height``
    m, ``step`` s per step, with the feet at most ``spread`` m apart and the trailing foot landing at
    least ``gap`` m short of the leading one (the legs collide). A search over where each foot lands
    relative to the COM: the leading one ``a`` m ahead, the trailing one ``c`` m behind."""
    w = math.sqrt(catcher_body().g / height)
    ch, sh = math.cosh(w * step), math.sinh(w * step)
    best = 0.0
    for a in np.arange(0.0, 0.6, 0.005):
        for c in np.arange(-0.3, 0.4, 0.005):
            v = (c - a * ch) * w * sh / (1.0 - ch * ch)          # COM speed as the leading foot lands
            x1, v2 = -a * ch + v / w * sh, -a * w * sh + ch * v   # COM from the leading foot, speed, at its end
            x2 = c * ch + v2 / w * sh                             # COM from the trailing foot at its end
            if v > 0 and v2 > 0 and c >= x1 + gap and a + x2 <= spread:
                best = max(best, (x1 + a + x2 - c) / (2.0 * step))
    return best


@functools.lru_cache(maxsize=None)
def sidestep_distance(t: float, reaction: float = float(np.mean(REACTION)), half_stance: float = 0.19,
                      first: float = 0.36, step: float = 0.27, cruise: float | None = None, gap: float = 0.065,
                      height: float = 0.95) -> float:
    """Upper bound on how far m the COM of a walking sidestep gets by ``t`` s after release: a linear
    inverted pendulum of COM ``height`` m that starts at rest ``reaction`` s after release over the middle
    of a stance ``2 half_stance`` m wide, first stands on the trailing foot for ``first`` s, then each
    ``step`` s alternately sets the leading foot down under the COM (no braking) and the trailing foot
    ``gap`` m behind it, until it reaches ``cruise`` m/s (None: ``fastest_sidestep(step)``), and keeps that
    speed. Defaults: the ready stance, the hurried walk's first step as it lands in ``walk_to`` (0.36 s),
    its step time and its foot gap (gains.toml [hurry])."""
    cruise = fastest_sidestep(step, gap=gap, height=height) if cruise is None else cruise
    w2, dt = catcher_body().g / height, 0.001
    x = v = 0.0
    foot, lead, clock, steps = -half_stance, 0.0, 0.0, 0
    for _ in range(max(int(round((t - reaction) / dt)), 0)):
        if v < cruise:
            v = min(v + w2 * (x - foot) * dt, cruise)
            clock += dt
            if clock >= (first if steps == 0 else step):
                clock, steps = 0.0, steps + 1
                if steps % 2:
                    lead = foot = x                    # the leading foot lands under the COM
                else:
                    foot = lead - gap                  # the trailing foot closes up behind it
        x += v * dt
    return x
