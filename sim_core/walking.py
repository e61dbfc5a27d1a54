"""Walk-to-point episodes and their evaluation (thesis 3.3, issue "locomotion").

``walk_to(target, heading)`` starts from the settled standing pose, walks, slows and stands again at the
target; the result is an EpisodeResult (so a walk bakes like a catch) whose diagnostics hold the walk
figures: fell, position_error m, heading_error_deg, time_to_arrive s, mean_stance_slip m,
max_external_force N (must be 0), max_torque_fraction.
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np

from . import __version__
from .episode import CONTROL_EVERY, FALL_PELVIS_HEIGHT, park_ball, standing_state
from .model import BODY_NAMES, BallSpec, Layout, load_model, rest_frames
from .result import EpisodeResult
from .skills import Command, WholeBody, load_gains

ARRIVED = 0.10     # m, within this of the target and standing still counts as arrived
NEAR = 0.12        # m, a hurried walk this near its target is where a catcher can reach from
WALK_TIME = 20.0   # s, a walk not at rest on its target by then has not arrived


def walk_to(target, heading_deg: float | None = None, *, max_time: float = WALK_TIME, fps: float = 30.0,
            gains: dict | None = None, push=None, hurry: bool = False) -> EpisodeResult:
    """Walk the COM to ``target`` (2,) m and stand; ``heading_deg`` the facing to end with (0 faces -Y).
    ``target`` None: stand where the settled pose stands, for ``max_time`` s. ``hurry``: with the hurried
    gait of a catcher (gains.toml [hurry]), from its ready stance. Besides arrival, the diagnostics say when
    the COM first came within NEAR m of the target (time_near s) and how far from it it strayed after that
    (overshoot m).

    ``push``: optional (force (3,) N, start s, duration s) applied at the torso as a test disturbance;
    it is reported as push_force and is the only external force allowed (max_external_force excludes it).
    """
    standing = target is None
    target = np.asarray([0.0, -0.08] if standing else target, float)
    if target.shape != (2,) or not np.all(np.isfinite(target)):
        raise ValueError(f"walk target {target} must be 2 finite numbers (x, y) m")
    if np.linalg.norm(target) > 20.0:
        raise ValueError(f"walk target {target.tolist()} m is more than 20 m away")
    ball = BallSpec()
    gains = gains or load_gains()
    model = load_model(ball)
    data = mujoco.MjData(model)
    L = Layout(model)
    body = WholeBody(model, L, gains, ready=hurry)
    qpos, qvel, height = standing_state(ball, gains, ready=hurry)
    data.qpos[:], data.qvel[:] = qpos, qvel
    park_ball(data, L)
    body.standing_com_height = height
    mujoco.mj_forward(model, data)
    heading = None if heading_deg is None else math.radians(heading_deg)
    command = Command(walk_to=None if standing else target, heading=heading, hurry=hurry)
    torso = L.model_body("torso")
    frames, slips, external, torque = [], [], 0.0, 0.0
    planted = {}
    arrived_at, fell = None, ""
    near_at, overshoot = None, 0.0
    wall = time.perf_counter()
    n_steps = int(max_time / model.opt.timestep)
    every = max(1, int(round(1.0 / (fps * model.opt.timestep))))
    dt = model.opt.timestep
    i = 0
    while i < n_steps:
        if i % every == 0:
            frames.append((data.time, data.xpos[L.bodies].copy(), data.xquat[L.bodies].copy()))
        if push is not None:
            force, start, duration = push
            data.xfrc_applied[torso, :3] = force if start <= data.time < start + duration else 0.0
        if i % CONTROL_EVERY:      # no controller tick: MuJoCo steps on its own up to the next tick or frame
            chunk = 1 if push is not None else min(CONTROL_EVERY - i % CONTROL_EVERY, every - i % every,
                                                   n_steps - i)
            if not standing and arrived_at is not None and data.time + (chunk + 0.5) * dt > arrived_at + 1.0:
                chunk = 1          # the walk may end within these steps: step singly to stop where it ends
            mujoco.mj_step(model, data, chunk)
            i += chunk
        else:
            mujoco.mj_step1(model, data)
            body.step(data, command)
            external = max(external, _external(data, L, torso if push is not None else None))
            torque = max(torque, float((np.abs(data.actuator_force[L.act_rows]) / L.torque_limit).max()))
            body.track_slip(data, planted, slips)
            if data.xpos[L.pelvis, 2] < FALL_PELVIS_HEIGHT:
                fell = "the pelvis dropped below 0.6 m"
            cx, cy = data.subtree_com[L.pelvis, :2].tolist()
            off = math.hypot(cx - target[0], cy - target[1])
            close = off < ARRIVED
            if near_at is None and off < NEAR:
                near_at = float(data.time)
            if near_at is not None:
                overshoot = max(overshoot, off)
            still = body.stepper.state == "double" and math.hypot(*data.subtree_linvel[L.pelvis, :2].tolist()) < 0.05
            if arrived_at is None and close and still:
                arrived_at = float(data.time)
            elif not (close and still):
                arrived_at = None
            mujoco.mj_step2(model, data)
            i += 1
        if fell or (not standing and arrived_at is not None and data.time > arrived_at + 1.0):
            break
    com = data.subtree_com[L.pelvis]
    yaw_err = 0.0 if heading is None else math.degrees(
        (heading - body.yaw(data) + math.pi) % (2 * math.pi) - math.pi)
    times, pos, quat = (np.array(x) for x in zip(*frames))
    rest_pos, rest_quat = rest_frames(model)
    diagnostics = {
        "fell": bool(fell), "position_error": round(float(np.linalg.norm(com[:2] - target)), 4),
        "heading_error_deg": round(abs(yaw_err), 2),
        "time_to_arrive": arrived_at, "mean_stance_slip": round(float(np.mean(slips)) if slips else 0.0, 5),
        "steps": body.stepper.steps, "max_external_force": external, "max_torque_fraction": round(torque, 4),
        "push_force": None if push is None else float(np.linalg.norm(push[0])),
        "time_near": near_at, "overshoot": round(overshoot, 4),
        "sim_seconds": round(float(data.time), 4), "wall_seconds": round(time.perf_counter() - wall, 4),
    }
    outcome = "fell" if fell else "stood" if standing else "arrived" if arrived_at is not None else "not arrived"
    return EpisodeResult(
        fps=fps, times=times, body_names=BODY_NAMES, body_pos=pos, body_quat=quat, rest_pos=rest_pos,
        rest_quat=rest_quat, ball_pos=np.tile(data.qpos[L.ball_qpos:L.ball_qpos + 3], (len(times), 1)),
        phase=np.zeros(len(times), np.uint8), outcome=outcome, strategy="walk", reason=fell,
        interception_com=np.array([*target, 0.0]), diagnostics=diagnostics,
        throw={"walk_to": target.tolist(), "heading_deg": heading_deg}, policy="walk", version=__version__)


def _external(data, L, pushed_body) -> float:
    """Largest external force/torque on the character, leaving out the test push on ``pushed_body``."""
    if pushed_body is None and not data.xfrc_applied.any() and not data.qfrc_applied.any():
        return 0.0                       # the usual case, without a push: nothing applied anywhere
    xfrc = data.xfrc_applied[L.bodies].copy()
    if pushed_body is not None:
        xfrc[list(L.bodies).index(pushed_body)] = 0.0
    return max(float(np.abs(xfrc).max()), float(np.abs(data.qfrc_applied).max()))


def random_targets(rng: np.random.Generator, n: int, lo: float = 0.5, hi: float = 2.5,
                   with_heading: bool = False) -> list[tuple[np.ndarray, float | None]]:
    """``n`` targets lo..hi m from the standing COM in any direction; headings in +-90 deg if asked."""
    out = []
    for _ in range(n):
        r, a = rng.uniform(lo, hi), rng.uniform(-math.pi, math.pi)
        heading = float(rng.uniform(-90, 90)) if with_heading else None
        out.append((np.array([r * math.cos(a), -0.08 + r * math.sin(a)]), heading))
    return out


def evaluate_walks(n: int, seed: int, gains: dict | None = None, with_heading: bool = False) -> dict:
    """Walk to ``n`` random targets; the rates and figures of the locomotion issue."""
    rng = np.random.default_rng(seed)
    rows = []
    for target, heading in random_targets(rng, n, with_heading=with_heading):
        d = walk_to(target, heading, gains=gains).diagnostics
        ok = (not d["fell"] and d["time_to_arrive"] is not None and d["position_error"] <= ARRIVED
              and (heading is None or d["heading_error_deg"] <= 15.0))
        rows.append({**d, "target": target.round(3).tolist(), "heading": heading, "ok": ok})
    arrive = [r["time_to_arrive"] for r in rows if r["time_to_arrive"] is not None]
    return {"n": n, "seed": seed, "success_rate": float(np.mean([r["ok"] for r in rows])),
            "fall_rate": float(np.mean([r["fell"] for r in rows])),
            "mean_position_error": float(np.mean([r["position_error"] for r in rows])),
            "mean_time_to_arrive": float(np.mean(arrive)) if arrive else None,
            "longest_time_to_arrive": max(arrive) if arrive else None, "time_allowed": WALK_TIME,
            "mean_stance_slip": float(np.mean([r["mean_stance_slip"] for r in rows])),
            "max_external_force": max(r["max_external_force"] for r in rows),
            "max_torque_fraction": max(r["max_torque_fraction"] for r in rows),
            "episodes": rows}


def catch_walk_targets(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """``n`` standing points (2,) m of the kind a walk-tier catch walks to: 0.4-1.2 m to either side and
    up to 0.5 m forward or back of the standing COM."""
    side = rng.choice([-1.0, 1.0], n)
    return [np.array([s * rng.uniform(0.4, 1.2), -0.09 + rng.uniform(-0.5, 0.5)]) for s in side]


def evaluate_hurry(n: int, seed: int, gains: dict | None = None, max_time: float = 3.0) -> dict:
    """Hurried walks to ``n`` catch standing points (``catch_walk_targets``): how many come NEAR their
    target, how soon (s) and how far they stray after (m), and the falls."""
    rng = np.random.default_rng(seed)
    rows = [walk_to(t, max_time=max_time, gains=gains, hurry=True).diagnostics for t in catch_walk_targets(rng, n)]
    near = [r["time_near"] for r in rows if r["time_near"] is not None]
    return {"n": n, "seed": seed, "near_rate": len(near) / n,
            "fall_rate": float(np.mean([r["fell"] for r in rows])),
            "mean_time_near": float(np.mean(near)) if near else None,
            "mean_overshoot": float(np.mean([r["overshoot"] for r in rows])),
            "mean_stance_slip": float(np.mean([r["mean_stance_slip"] for r in rows])),
            "max_external_force": max(r["max_external_force"] for r in rows), "episodes": rows}


def push_survey(forces=range(50, 501, 25), duration: float = 0.2, gains: dict | None = None) -> dict:
    """The largest push (N, for ``duration`` s at the torso) survived from the front, back, left and right
    while standing: forces are tried in increasing order until the first fall."""
    directions = {"front": (0.0, 1.0), "back": (0.0, -1.0), "left": (-1.0, 0.0), "right": (1.0, 0.0)}
    out = {}
    for name, (dx, dy) in directions.items():      # "front": pushed from the front, toward +Y (backward)
        survived = 0
        for f in forces:
            d = walk_to(None, push=(np.array([dx * f, dy * f, 0.0]), 0.5, duration), max_time=4.0,
                        gains=gains).diagnostics
            if d["fell"]:
                break
            survived = f
        out[name] = survived
    return out
