"""``compare``: measure a simulated catch against reference mocap from the command line.

    compare --mocap FILE.bvh [--ball FILE.csv] [--take FILE.npz] [--reproduce] [--json]

Prints one JSON object as the last line of stdout (progress goes to stderr): ``catch_time_diff`` (s),
``mpjpe_cm``, ``hand_speed_at_catch`` / ``give_m`` / ``give_s`` / ``hand_height_at_catch`` as
{"sim", "mocap"}, per-joint mean errors, and with ``--reproduce`` the ``fit_residual_m`` of the fitted
throw and the reproduced take's ``outcome`` and ``strategy`` (without a ball track the throw is aimed at
the hands' catch point and ``fit_residual_m`` is null), and ``realism``: the realism measures
(sim_core/realism.py) of the take and of the person side by side, {"sim": {...}, "mocap": {...}}.
Without a take (no ``--take``, no ``--reproduce``) only the mocap figures are filled in ("sim" is null).

``compare_main(argv) -> int`` is the entry for the one command-line front end; ``run_compare(...) -> dict``
is the same without argument parsing. Neither needs the Blender scene: the BVH is read by ``bvh.py``
(the same joint positions as Blender's importer, checked by the tests).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from ...sim_core import mocap_fit, realism
from . import bonemap, bvh, metrics

MOCAP_UNMEASURED = ("reaction_time", "gaze_error_deg")   # a clip has no release on its clock, no gaze


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="compare", description="Compare a simulated catch with reference mocap.")
    p.add_argument("--mocap", required=True, help="reference BVH file")
    p.add_argument("--ball", help="ball-track CSV of the same clip (frame,t_s,ball_x_yup,ball_y_yup,ball_z_yup,contact)")
    p.add_argument("--take", help="a simulated take saved as EpisodeResult .npz")
    p.add_argument("--reproduce", action="store_true",
                   help="simulate a catch of the clip's throw (fitted from --ball; without a ball track, "
                        "a throw aimed at the detected catch point) and compare that take")
    p.add_argument("--flight-time", type=float, default=1.0,
                   help="s, flight of the aimed throw when --reproduce has no --ball")
    p.add_argument("--aim", choices=("catch", "start"), default="catch",
                   help="aimed throw: the catch point relative to the person at the catch (posture only) "
                        "or at the release (the catcher must also cover the ground)")
    p.add_argument("--units", choices=sorted(bvh.UNIT_PRESETS) + ["AUTO"], default="AUTO",
                   help="BVH units: CMU (x0.056444), METRES, ...; AUTO picks CMU for CMU joint names")
    p.add_argument("--map", default="auto", help="bone map: cmu, smpl, mixamo, a JSON file, or auto")
    p.add_argument("--scale-by-height", action="store_true", help="scale the mocap to the rig's body height")
    p.add_argument("--ball-mass", type=float, default=0.6, help="kg of the reproduced ball (basketball 0.6)")
    p.add_argument("--ball-radius", type=float, default=0.12, help="m of the reproduced ball (basketball 0.12)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--fps", type=float, default=30.0,
                   help="frames/s of the reproduced take (120 measures its hand speeds as eval does)")
    p.add_argument("--save-take", help="write the reproduced take (.npz) here")
    p.add_argument("--csv", help="write the per-frame metrics (one row per take frame) to this CSV file")
    p.add_argument("--json", action="store_true", help="print the JSON object (always printed as the last line)")
    return p


def pick_map(spec: str, joint_names) -> bonemap.BoneMap:
    """The bone map named by ``spec`` ("auto", a bundled key or a JSON path)."""
    if spec == "auto":
        return bonemap.guess_map(joint_names)[1]
    maps = bonemap.available_maps()
    if spec in maps:
        return maps[spec]
    if Path(spec).suffix == ".json":
        return bonemap.load_map(spec)
    raise ValueError(f"unknown bone map {spec!r}; use auto, {', '.join(maps)} or a .json file")


def guess_scale(units: str, clip: bvh.BvhClip, bone_map: bonemap.BoneMap) -> float:
    """Metres per BVH unit for ``units``. AUTO judges by size: a standing-height proxy (legs plus trunk,
    about 1.0-1.5 m for adults) of 0.5-3 file units means metres, 8-30 CMU units, 35-75 inches,
    80-300 centimetres."""
    if units != "AUTO":
        return bvh.UNIT_PRESETS[units]
    size = metrics.body_height(clip.positions(bone_map.sources(), scale=1.0)[0])
    for lo, hi, key in ((0.5, 3.0, "METRES"), (8.0, 30.0, "CMU"), (35.0, 75.0, "INCHES"),
                        (80.0, 300.0, "CENTIMETRES")):
        if lo <= size <= hi:
            return bvh.UNIT_PRESETS[key]
    raise ValueError(f"cannot tell the units of the BVH (body size {size:.3g} file units); "
                     f"pass --units {' or '.join(sorted(bvh.UNIT_PRESETS))}")


def load_mocap(path, *, units: str = "AUTO", map_spec: str = "auto"):
    """(clip, bone_map, positions (F, 15, 3) m Z up, scale) of a BVH; BvhError/ValueError name problems."""
    clip = bvh.parse_bvh(path)
    bone_map = pick_map(map_spec, clip.names)
    clip.require(bone_map.sources())
    scale = guess_scale(units, clip, bone_map)
    return clip, bone_map, clip.positions(bone_map.sources(), scale=scale), scale


def take_positions(result) -> np.ndarray:
    """(F, 15, 3) m body positions of an EpisodeResult in BODY_NAMES order."""
    names = list(result.body_names)
    missing = [n for n in metrics.BODY_NAMES if n not in names]
    if missing:
        raise ValueError(f"the take lacks the bodies {', '.join(missing)}")
    return np.asarray(result.body_pos)[:, [names.index(n) for n in metrics.BODY_NAMES]]


def take_event(result, pos: np.ndarray) -> metrics.CatchEvent:
    """The take's catch: its recorded catch_time, else detected from its hands."""
    if result.catch_time is not None:
        t = float(result.catch_time)
        k = int(np.argmin(np.abs(np.asarray(result.times) - t)))
        return metrics.CatchEvent(t, k, metrics.hands_for_strategy(result.strategy), "take")
    return metrics.detect_catch(pos, np.asarray(result.times))


def catcher_frame(pos: np.ndarray, frame: int, facing_frame: int):
    """(origin (3,), rotation 3x3) taking clip positions into the catcher frame: the person's pelvis
    ground point at ``frame`` goes to the origin, and the way they face at ``facing_frame`` to -Y."""
    h = metrics.heading(pos[facing_frame])
    a = -math.pi / 2 - h
    c, s = math.cos(a), math.sin(a)
    origin = np.array([pos[frame, metrics.J["pelvis"], 0], pos[frame, metrics.J["pelvis"], 1], 0.0])
    return origin, np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def reproduce_throw(fit: mocap_fit.ThrowFit, pos: np.ndarray, times: np.ndarray, *, mass: float, radius: float):
    """The ThrowSpec of the fitted real throw (from its release, ``fit.release_time``) in the catcher
    frame, for sim_core.episode.simulate: the origin is where the person stood at the first fitted sample,
    -Y the way they faced at the contact (people turn towards the ball while it flies; the simulated
    catcher starts facing it)."""
    from ...sim_core.model import BallSpec
    from ...sim_core.throws import ThrowSpec
    k0 = int(np.argmin(np.abs(times - fit.fit.t0)))
    kc = int(np.argmin(np.abs(times - fit.contact_time)))
    origin, rot = catcher_frame(pos, k0, kc)
    release = rot @ (fit.release - origin)
    velocity = rot @ fit.velocity
    return ThrowSpec(tuple(release), tuple(velocity), BallSpec(mass=mass, radius=radius))


def rig_height() -> float:
    """The bundled rig's standing-height proxy (m, metrics.body_height of its rest pose)."""
    from ...sim_core.model import load_model, rest_frames
    return metrics.body_height(rest_frames(load_model())[0])


def aimed_throw(pos: np.ndarray, times: np.ndarray, event: metrics.CatchEvent, *, flight_time: float,
                distance: float = 5.0, height: float = 1.6, relative_to: str = "catch", scale: float = 1.0,
                mass: float, radius: float):
    """A throw for a clip without a ball track: from ``distance`` m straight in front at ``height`` m to
    where the hands caught (the catch point at ``event``), arriving after ``flight_time`` s.

    relative_to "catch": the catch point relative to the person's pelvis and facing at the catch (the
    catch posture, without any steps or lunge that led there); "start": relative to where they stood at
    the release (flight_time before the catch), so the simulated catcher has to cover the same ground.
    scale: the catch point is scaled by this (the rig's height over the person's, for --scale-by-height).
    Returns (ThrowSpec, release clip time s)."""
    if relative_to not in ("catch", "start"):
        raise ValueError(f"relative_to {relative_to!r} must be 'catch' or 'start'")
    from ...sim_core.model import BallSpec
    from ...sim_core.throws import ThrowSpec
    t_release = event.time - flight_time
    if t_release < times[0]:
        raise ValueError(f"flight time {flight_time:.2f} s is longer than the clip before the catch "
                         f"({event.time - times[0]:.2f} s); use a shorter --flight-time")
    k0 = int(np.argmin(np.abs(times - t_release)))
    origin, rot = catcher_frame(pos, k0 if relative_to == "start" else event.frame, event.frame)
    arrival = scale * (rot @ (pos[event.frame, list(event.hands)].mean(axis=0) - origin))
    throw = ThrowSpec.aimed((0.0, -distance, height), tuple(arrival), flight_time, BallSpec(mass=mass, radius=radius))
    return throw, float(times[k0])


def mocap_catch(out: dict, mpos: np.ndarray, times: np.ndarray, ball):
    """(ThrowFit or None, CatchEvent) of the mocap: from the ball-track CSV ``ball`` when given (its fit
    and the catch detected from the hands are added to ``out``), else detected from the hands."""
    if not ball:
        return None, metrics.detect_catch(mpos, times)
    track = mocap_fit.read_ball_csv(ball)
    fit = mocap_fit.fit_throw(track)
    mevent = metrics.catch_from_ball(mpos, times, track.contact_time, track.pos[track.contact_index])
    out["fit_residual_m"] = round(fit.residual_m, 4)
    out["fit"] = fit.to_dict()
    try:
        out["detected_catch_time"] = round(metrics.detect_catch(mpos, times).time, 4)
    except metrics.CatchNotFound:
        out["detected_catch_time"] = None
    return fit, mevent


def reproduce_take(out: dict, fit, mpos: np.ndarray, times: np.ndarray, mevent, *, flight_time: float,
                   aim: str, scale_by_height: bool, ball_mass: float, ball_radius: float, seed: int, save_take,
                   fps: float = 30.0):
    """(EpisodeResult, take time offset s): a simulated catch of the clip's throw (fitted to the ball track,
    else aimed at the detected catch point); the throw and where it came from are added to ``out``."""
    from ...sim_core.config import CatchConfig
    from ...sim_core.episode import simulate
    if fit is not None:
        throw = reproduce_throw(fit, mpos, times, mass=ball_mass, radius=ball_radius)
        offset = fit.release_time
        out["throw_source"] = "fitted to the ball track" + (
            f" after its bounce at {fit.bounce_time:.3f} s, released at the bounce" if fit.bounce_time is not None
            else f", extended back {fit.lead:.3f} s to where it rose through {mocap_fit.RELEASE_HEIGHT:g} m"
            if fit.lead > 0 else "")
    else:
        scale_aim = rig_height() / metrics.body_height(mpos[0]) if scale_by_height else 1.0
        throw, offset = aimed_throw(mpos, times, mevent, flight_time=flight_time, relative_to=aim,
                                    scale=scale_aim, mass=ball_mass, radius=ball_radius)
        out["throw_source"] = (f"aimed at the detected catch point relative to the person at the {aim}, "
                               f"flight {flight_time:g} s (no ball track)")
        out["fit_residual_m"] = None
    out["throw"] = throw.to_dict()
    log(f"compare: simulating the throw (release {np.round(throw.release, 2)}, "
        f"velocity {np.round(throw.velocity, 2)} m/s)")
    result = simulate(throw, CatchConfig(fps=fps), seed=seed)
    if save_take:
        result.save(save_take)
    return result, offset


def yaw_quats(pos: np.ndarray) -> np.ndarray:
    """(F, 4) quaternions (w, x, y, z) turning the catcher's rest facing (-Y) to each pose's heading
    (metrics.heading, from the hips) about Z: the pelvis frame of a clip without joint orientations."""
    half = 0.5 * (np.array([metrics.heading(p) for p in pos]) + math.pi / 2)
    return np.stack([np.cos(half), np.zeros_like(half), np.zeros_like(half), np.sin(half)], axis=1)


def mocap_realism(mpos: np.ndarray, times: np.ndarray, catch_time: float, ball=None) -> dict:
    """The realism measures (sim_core/realism.py) of the person in a clip: positions (F, 15, 3) m at
    ``times`` (F,) s, the catch at ``catch_time`` s, the ball from the track CSV ``ball`` if given (else
    the hands' midpoint stands in for it). Reaction time and gaze are None: the clip's clock has no
    release, and a BVH's head joint gives no gaze."""
    pos = np.asarray(mpos, float)
    quat = np.repeat(yaw_quats(pos)[:, None], pos.shape[1], axis=1)
    if ball:
        track = mocap_fit.read_ball_csv(ball)
        ball_pos = np.stack([np.interp(times, track.times, track.pos[:, k]) for k in range(3)], axis=1)
    else:
        ball_pos = pos[:, list(metrics.HANDS)].mean(axis=1)
    measures = realism.take_measures(times, metrics.BODY_NAMES, pos, quat, ball_pos, catch_time)
    return {k: (None if k in MOCAP_UNMEASURED else v) for k, v in measures.items()}


def mocap_only(mfig) -> dict:
    """The figures of a comparison without a take: the mocap's, with "sim" null."""
    figures = (("hand_speed_at_catch", mfig.hand_speed), ("peak_hand_speed", mfig.peak_hand_speed),
               ("hand_height_at_catch", mfig.hand_height), ("give_m", mfig.give_m), ("give_s", mfig.give_s))
    return {"catch_time_diff": None, "mpjpe_cm": None,
            **{k: {"sim": None, "mocap": round(v, 4)} for k, v in figures}}


def run_compare(*, mocap, ball=None, take=None, reproduce=False, units="AUTO", map_spec="auto",
                scale_by_height=False, ball_mass=0.6, ball_radius=0.12, seed=0, save_take=None,
                csv=None, flight_time=1.0, aim="catch", fps=30.0) -> dict:
    """The ``compare`` figures as a dict (see the module docstring). Raises ValueError with a message
    that says what is wrong (bad files, a clip too short for a catch, --take with --reproduce, ...)."""
    if reproduce and take:
        raise ValueError("give either --take or --reproduce, not both")
    clip, bone_map, mpos, scale = load_mocap(mocap, units=units, map_spec=map_spec)
    times = clip.times
    out = {"mocap": Path(mocap).name, "bone_map": bone_map.name, "units_scale": scale,
           "mocap_frames": clip.n_frames, "mocap_fps": round(clip.fps, 3)}
    fit, mevent = mocap_catch(out, mpos, times, ball)
    out["mocap_catch_time"] = round(mevent.time, 4)
    out["mocap_catch_method"] = mevent.method
    mfig = metrics.catch_figures(mpos, times, mevent)

    result, offset = None, 0.0
    if take:
        from ...sim_core.result import EpisodeResult
        result = EpisodeResult.load(take)
    elif reproduce:
        result, offset = reproduce_take(out, fit, mpos, times, mevent, flight_time=flight_time, aim=aim,
                                        scale_by_height=scale_by_height, ball_mass=ball_mass,
                                        ball_radius=ball_radius, seed=seed, save_take=save_take, fps=fps)
    if result is None:
        out.update(mocap_only(mfig))
        return out

    out["outcome"] = result.outcome
    out["reason"] = result.reason
    out["strategy"] = result.strategy
    out["realism"] = {"sim": realism.episode_measures(result),
                      "mocap": mocap_realism(mpos, times, mevent.time, ball)}
    tpos = take_positions(result)
    try:
        if result.catch_time is None and result.outcome != "caught":
            raise metrics.CatchNotFound(f"the simulated catcher {result.outcome} the ball: {result.reason}")
        tevent = take_event(result, tpos)
    except metrics.CatchNotFound as e:
        out.update({"catch_time_diff": None, "mpjpe_cm": None, "note": f"the take has no catch to align: {e}",
                    "hand_speed_at_catch": {"sim": None, "mocap": round(mfig.hand_speed, 4)},
                    "give_m": {"sim": None, "mocap": round(mfig.give_m, 4)}})
        return out
    cmp = metrics.compare(tpos, np.asarray(result.times), tevent, mpos, times, mevent,
                          scale_by_height=scale_by_height, take_time_offset=offset)
    out.update(cmp.summary())
    out["sim_catch_time"] = round(tevent.time, 4)
    if csv:
        metrics.write_csv(csv, metrics.per_frame_columns(cmp))
        out["csv"] = str(csv)
    return out


def options(argv) -> dict:
    """The keyword arguments of ``run_compare`` for a ``compare`` command line (list of str)."""
    a = build_parser().parse_args(argv)
    return dict(mocap=a.mocap, ball=a.ball, take=a.take, reproduce=a.reproduce, units=a.units, map_spec=a.map,
                scale_by_height=a.scale_by_height, ball_mass=a.ball_mass, ball_radius=a.ball_radius,
                seed=a.seed, save_take=a.save_take, csv=a.csv, flight_time=a.flight_time, aim=a.aim, fps=a.fps)


def compare_main(argv=None) -> int:
    """Parse ``argv`` (list of str, without the program name), run, print the JSON line. Returns 0, or
    2 with {"error": ...} printed when an input is wrong."""
    kwargs = options(argv)
    try:
        out = run_compare(**kwargs)
    except ValueError as e:
        log(f"compare: {e}")
        print(json.dumps({"error": str(e)}))
        return 2
    print(json.dumps(out))
    return 0


main = compare_main
