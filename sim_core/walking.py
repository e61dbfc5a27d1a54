"""Walk-to-point episodes and their evaluation (thesis 3.3).

``walk_to(target, heading)`` starts from the settled standing pose, walks, slows and stands again at the
target; the result is an EpisodeResult (so a walk bakes like a catch) whose diagnostics hold the walk
figures: fell, position_error m, heading_error_deg, time_to_arrive s, mean_stance_slip m, top_speed m/s,
max_external_force N (must be 0), max_torque_fraction. Two travel modes (``MODES``): the plain walk, which
turns to a heading, and the hurried walk of a catcher on its way to the ball, which keeps facing the
thrower (``hurry``).
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np

from . import __version__
from .evaluate import map_jobs
from .bodyspec import BodySpec, scaled_gains
from .model import BODY_NAMES, BallSpec, rest_frames
from .result import EpisodeResult
from .simulation import CONTROL_EVERY, Simulation, park_ball
from .skills import Command, load_gains

ARRIVED = 0.10     # m, within this of the target and standing still counts as arrived
NEAR = 0.12        # m, a hurried walk this near its target is where a catcher can reach from
STILL = 0.05       # m/s, a COM slower than this in double stance stands still
STAY = 1.0         # s, a walk ends this long after it arrived (and stayed)
WALK_TIME = 20.0   # s, a walk not at rest on its target by then has not arrived
LONGEST = 600.0    # s, the longest walk or stand simulated
STAND_AT = (0.0, -0.08)   # m, the target of a stand: where the settled pose stands (the bundled body; times l)
FARTHEST = 20.0    # m, the farthest walk target
SPEED_WINDOW = 0.5  # s, top_speed is the COM's largest average horizontal speed over this long
MODES = {"walk": False, "hurry": True}   # travel mode: whether it is the hurried gait (gains.toml [hurry])


def walk_to(target, heading_deg: float | None = None, *, max_time: float = WALK_TIME, fps: float = 30.0,
            gains: dict | None = None, push=None, hurry: bool = False,
            body: BodySpec = BodySpec.bundled()) -> EpisodeResult:
    """Walk the COM to ``target`` (2,) m and stand; ``heading_deg`` the facing to end with (0 faces -Y).
    ``target`` None: stand where the settled pose stands, for ``max_time`` s. ``hurry``: with the hurried
    gait of a catcher (gains.toml [hurry]), from its ready stance. Besides arrival, the diagnostics say when
    the COM first came within NEAR m of the target (time_near s) and how far from it it strayed after that
    (overshoot m), and top_speed m/s is the largest average horizontal COM speed over SPEED_WINDOW s
    (``top_speed``).

    ``push``: optional (force (3,) N, start s, duration s) applied at the torso as a test disturbance;
    it is reported as push_force and is the only external force allowed (max_external_force excludes it).
    ``body``: the catcher's bodyspec.BodySpec (``gains``, written for the bundled body, are scaled for it).
    Raises ValueError, in plain words, for a target, heading, push or max_time that cannot be simulated.
    """
    walk = Walk(target, heading_deg, max_time=max_time, gains=gains, push=push, hurry=hurry, body=body)
    wall = time.perf_counter()
    walk.sim.run(walk, fps)
    return walk.result(fps, time.perf_counter() - wall)


def _checked_push(push) -> tuple | None:
    """``push`` as (force (3,) N, start s, duration s), or ValueError in plain words."""
    if push is None:
        return None
    try:
        force, start, duration = push
        force, start, duration = np.asarray(force, float), float(start), float(duration)
    except (TypeError, ValueError):
        raise ValueError("a push must be (force x, y, z in N, start s, duration s)") from None
    if force.shape != (3,) or not (np.all(np.isfinite(force)) and math.isfinite(start) and math.isfinite(duration)):
        raise ValueError(f"push {force.tolist()} N from {start} s for {duration} s must be finite numbers")
    return force, start, duration


class Walk:
    """The walk side of ``simulation.Simulation.run`` (see ``walk_to``): one Command throughout, the
    arrival and nearness bookkeeping, and the result."""

    phase = "ready"

    def __init__(self, target, heading_deg, *, max_time: float, gains: dict | None, push, hurry: bool,
                 body: BodySpec = BodySpec.bundled()):
        self.standing = target is None
        self.target = np.asarray(STAND_AT, float) * body.scale if self.standing else np.asarray(target, float)
        if self.target.shape != (2,) or not np.all(np.isfinite(self.target)):
            raise ValueError(f"walk target {self.target} must be 2 finite numbers (x, y) m")
        if np.linalg.norm(self.target) > FARTHEST:
            raise ValueError(f"walk target {self.target.tolist()} m is more than {FARTHEST:g} m away")
        if heading_deg is not None and not math.isfinite(heading_deg):
            raise ValueError(f"heading {heading_deg} deg must be a finite number")
        if not (isinstance(max_time, (int, float)) and 0.0 < max_time <= LONGEST):
            raise ValueError(f"walk time {max_time} s must be more than 0 and at most {LONGEST:g} s")
        self.heading_deg, self.push = heading_deg, _checked_push(push)
        self.sim = Simulation(BallSpec(), scaled_gains(gains or load_gains(), body), ready=hurry, body=body)
        park_ball(self.sim.data, self.sim.layout)
        mujoco.mj_forward(self.sim.model, self.sim.data)
        self.sim.push = self.push
        self.heading = None if heading_deg is None else math.radians(heading_deg)
        self.command = Command(walk_to=None if self.standing else self.target, heading=self.heading, hurry=hurry)
        self.steps = int(max_time / self.sim.model.opt.timestep)
        self.arrived_at, self.near_at, self.overshoot = None, None, 0.0
        self.track = []                  # (t s, x m, y m) of the COM at every tick, for top_speed

    def control(self, t: float) -> None:
        """One controller tick: the walk's Command, then the arrival and nearness bookkeeping."""
        sim = self.sim
        sim.tick(self.command)
        d, L = sim.data, sim.layout
        cx, cy = d.subtree_com[L.pelvis, :2].tolist()
        self.track.append((float(d.time), cx, cy))
        off = math.hypot(cx - self.target[0], cy - self.target[1])
        close = off < ARRIVED
        if self.near_at is None and off < NEAR:
            self.near_at = float(d.time)
        if self.near_at is not None:
            self.overshoot = max(self.overshoot, off)
        still = sim.body.stepper.state == "double" and math.hypot(*d.subtree_linvel[L.pelvis, :2].tolist()) < STILL
        if self.arrived_at is None and close and still:
            self.arrived_at = float(d.time)
        elif not (close and still):
            self.arrived_at = None

    def after_step(self) -> None:
        pass

    def ends_at(self) -> float | None:
        """The time s the walk ends, having arrived and stayed STAY s (None: not arrived, or a stand)."""
        return None if self.standing or self.arrived_at is None else self.arrived_at + STAY

    def watching(self) -> bool:
        """Step singly when the walk may end before the next tick, its stay over."""
        end, dt = self.ends_at(), self.sim.model.opt.timestep
        return end is not None and self.sim.data.time + (CONTROL_EVERY + 0.5) * dt > end

    def finished(self, step: int) -> bool:
        """Whether the walk is over (besides its time, ``steps``): it fell, or it arrived and stayed."""
        end = self.ends_at()
        return self.sim.fell_at is not None or (end is not None and self.sim.data.time > end)

    def result(self, fps: float, wall_seconds: float) -> EpisodeResult:
        """The walk's EpisodeResult (see ``walk_to``)."""
        sim = self.sim
        d, L, target = sim.data, sim.layout, self.target
        fell = sim.diverged_reason or sim.fall_reason
        com = d.subtree_com[L.pelvis]
        yaw_err = 0.0 if self.heading is None else math.degrees(
            (self.heading - sim.body.yaw(d) + math.pi) % (2 * math.pi) - math.pi)
        times, pos, quat, ball, _ = sim.frame_arrays()
        rest_pos, rest_quat = rest_frames(sim.model)
        slips = sim.slips
        diagnostics = {
            "fell": bool(fell), "position_error": round(float(np.linalg.norm(com[:2] - target)), 4),
            "heading_error_deg": round(abs(yaw_err), 2),
            "time_to_arrive": self.arrived_at,
            "mean_stance_slip": round(float(np.mean(slips)) if slips else 0.0, 5),
            "steps": sim.body.stepper.steps, "max_external_force": sim.max_external,
            "max_torque_fraction": round(sim.max_torque_fraction, 4),
            "push_force": None if self.push is None else float(np.linalg.norm(self.push[0])),
            "time_near": self.near_at, "overshoot": round(self.overshoot, 4),
            "top_speed": round(top_speed(np.array(self.track).reshape(-1, 3)), 4),
            "sim_seconds": round(float(d.time), 4), "wall_seconds": round(wall_seconds, 4),
        }
        if sim.diverged_at is not None:
            diagnostics["diverged"] = True
        outcome = ("fell" if fell else "stood" if self.standing else
                   "arrived" if self.arrived_at is not None else "not arrived")
        return EpisodeResult(
            fps=fps, times=times, body_names=BODY_NAMES, body_pos=pos, body_quat=quat, rest_pos=rest_pos,
            rest_quat=rest_quat, ball_pos=ball, phase=np.zeros(len(times), np.uint8), outcome=outcome,
            strategy="walk", reason=fell, interception_com=np.array([*target, 0.0]), diagnostics=diagnostics,
            throw={"walk_to": target.tolist(), "heading_deg": self.heading_deg}, policy="walk",
            version=__version__)


def top_speed(track: np.ndarray, window: float = SPEED_WINDOW) -> float:
    """m/s, the largest average horizontal speed over ``window`` s of a COM track (n, 3) of rows (t s,
    x m, y m): the distance between the two ends of each window over its length, the steps' sway within
    it averaged out. 0 for a track shorter than the window."""
    t, xy = track[:, 0], track[:, 1:]
    end = np.searchsorted(t, t + window - 1e-9)          # the first row a whole window after each row
    start = np.flatnonzero(end < len(t))
    if start.size == 0:
        return 0.0
    stop = end[start]
    return float((np.linalg.norm(xy[stop] - xy[start], axis=1) / (t[stop] - t[start])).max())


def random_targets(rng: np.random.Generator, n: int, lo: float = 0.5, hi: float = 2.5,
                   with_heading: bool = False) -> list[tuple[np.ndarray, float | None]]:
    """``n`` targets lo..hi m from the standing COM in any direction; headings in +-90 deg if asked."""
    out = []
    for _ in range(n):
        r, a = rng.uniform(lo, hi), rng.uniform(-math.pi, math.pi)
        heading = float(rng.uniform(-90, 90)) if with_heading else None
        out.append((np.array([r * math.cos(a), -0.08 + r * math.sin(a)]), heading))
    return out


def walk_diagnostics(job: tuple) -> dict:
    """The diagnostics of ``walk_to(target, heading, **options)`` for ``job`` = (target, heading, options):
    a picklable job for worker processes (``evaluate.map_jobs``)."""
    target, heading, options = job
    return walk_to(target, heading, **options).diagnostics


def evaluate_walks(n: int, seed: int, gains: dict | None = None, with_heading: bool = False,
                   jobs: int = 1, body: BodySpec = BodySpec.bundled(), mode: str = "walk") -> dict:
    """Walk to ``n`` random targets in travel ``mode`` (MODES): success and fall rates, position error,
    time to arrive, stance slip, top speed (the largest and the mean over the walks, m/s), external force
    and torque use. ``jobs``: worker processes (the same result); ``body``: the catcher's
    bodyspec.BodySpec (the targets are the same for every body and mode)."""
    rng = np.random.default_rng(seed)
    targets = random_targets(rng, n, with_heading=with_heading)
    options = {"gains": gains, "body": body, "hurry": MODES[mode]}
    walks = map_jobs(walk_diagnostics, [(target, heading, options) for target, heading in targets], jobs)
    rows = []
    for (target, heading), d in zip(targets, walks):
        ok = (not d["fell"] and d["time_to_arrive"] is not None and d["position_error"] <= ARRIVED
              and (heading is None or d["heading_error_deg"] <= 15.0))
        rows.append({**d, "target": target.round(3).tolist(), "heading": heading, "ok": ok})
    arrive = [r["time_to_arrive"] for r in rows if r["time_to_arrive"] is not None]
    return {"n": n, "seed": seed, "mode": mode, "success_rate": float(np.mean([r["ok"] for r in rows])),
            "fall_rate": float(np.mean([r["fell"] for r in rows])),
            "mean_position_error": float(np.mean([r["position_error"] for r in rows])),
            "mean_time_to_arrive": float(np.mean(arrive)) if arrive else None,
            "longest_time_to_arrive": max(arrive) if arrive else None, "time_allowed": WALK_TIME,
            "mean_stance_slip": float(np.mean([r["mean_stance_slip"] for r in rows])),
            "top_speed": max(r["top_speed"] for r in rows),
            "mean_top_speed": float(np.mean([r["top_speed"] for r in rows])),
            "max_external_force": max(r["max_external_force"] for r in rows),
            "max_torque_fraction": max(r["max_torque_fraction"] for r in rows),
            "episodes": rows}


def catch_walk_targets(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """``n`` standing points (2,) m of the kind a walk-tier catch walks to: 0.4-1.2 m to either side and
    up to 0.5 m forward or back of the standing COM."""
    side = rng.choice([-1.0, 1.0], n)
    return [np.array([s * rng.uniform(0.4, 1.2), -0.09 + rng.uniform(-0.5, 0.5)]) for s in side]


def evaluate_hurry(n: int, seed: int, gains: dict | None = None, max_time: float = 3.0, jobs: int = 1,
                   body: BodySpec = BodySpec.bundled()) -> dict:
    """Hurried walks to ``n`` catch standing points (``catch_walk_targets``): how many come NEAR their
    target, how soon (s) and how far they stray after (m), and the falls. ``jobs``: worker processes (the
    same result); ``body``: the catcher's bodyspec.BodySpec (the same targets for every body)."""
    rng = np.random.default_rng(seed)
    options = {"max_time": max_time, "gains": gains, "hurry": True, "body": body}
    rows = list(map_jobs(walk_diagnostics, [(t, None, options) for t in catch_walk_targets(rng, n)], jobs))
    near = [r["time_near"] for r in rows if r["time_near"] is not None]
    return {"n": n, "seed": seed, "near_rate": len(near) / n,
            "fall_rate": float(np.mean([r["fell"] for r in rows])),
            "mean_time_near": float(np.mean(near)) if near else None,
            "mean_overshoot": float(np.mean([r["overshoot"] for r in rows])),
            "mean_stance_slip": float(np.mean([r["mean_stance_slip"] for r in rows])),
            "max_external_force": max(r["max_external_force"] for r in rows), "episodes": rows}


def push_survey(forces=range(50, 501, 25), duration: float = 0.2, gains: dict | None = None,
                body: BodySpec = BodySpec.bundled()) -> dict:
    """The largest push (N, for ``duration`` s at the torso) survived from the front, back, left and right
    while standing: forces are tried in increasing order until the first fall."""
    directions = {"front": (0.0, 1.0), "back": (0.0, -1.0), "left": (-1.0, 0.0), "right": (1.0, 0.0)}
    out = {}
    for name, (dx, dy) in directions.items():      # "front": pushed from the front, toward +Y (backward)
        survived = 0
        for f in forces:
            d = walk_to(None, push=(np.array([dx * f, dy * f, 0.0]), 0.5, duration), max_time=4.0,
                        gains=gains, body=body).diagnostics
            if d["fell"]:
                break
            survived = f
        out[name] = survived
    return out
