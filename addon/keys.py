"""Keys and takes in Blender: the F-curve writing of Blender 4.2-5.x, and the parts of a take that both
bakes (``bake.bake_take`` onto the bundled catcher, ``retarget.apply.bake_retargeted_take`` onto a
foreign rig) share.

Blender 4.4+ keeps an action's F-curves in a slot's channelbag (``bpy_extras.anim_utils``), 4.2/4.3 in
``action.fcurves``; every function here works with both. Keys are written in bulk with ``foreach_set``.

A take named ``Catch.NNN`` is a new Action ``Catch.NNN`` (fake user, custom property
``catch_motion_result`` holding ``result_info`` as JSON), the ball ``Ball.Catch.NNN`` (a sphere parented
to the armature, with its own location action) and timeline markers ``Catch.NNN throw``,
``Catch.NNN <phase>`` at each phase change and ``Catch.NNN catch``. Result frame 0 (the release) lands on
scene frame ``frame_start``; the scene frame range is set to the take.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import bmesh
import bpy
import numpy as np

from ..sim_core.model import BODY_NAMES
from ..sim_core.realism import episode_measures
from ..sim_core.result import PHASES
from .scene_setup import fill_mesh, material

TAKE_PREFIX = "Catch"
RESULT_PROPERTY = "catch_motion_result"
TAKE_PROPERTY = "catch_motion_take"     # on a take's ball: the take's name
SLOTTED = bpy.app.version >= (4, 4, 0)
_MANIFEST = Path(__file__).resolve().parent.parent / "blender_manifest.toml"


# ---- F-curves -------------------------------------------------------------------------------------

def new_fcurves(action, obj):
    """(slot or None, new(data_path, index, group) -> FCurve): where ``obj``'s curves go in ``action``
    (a new slot for ``obj`` on Blender 4.4+)."""
    if SLOTTED:
        from bpy_extras.anim_utils import action_ensure_channelbag_for_slot
        slot = action.slots.new(id_type='OBJECT', name=obj.name)
        fcurves = action_ensure_channelbag_for_slot(action, slot).fcurves
        return slot, lambda path, i, group: fcurves.new(path, index=i, group_name=group)
    fcurves = action.fcurves
    return None, lambda path, i, group: fcurves.new(path, index=i, action_group=group)


def object_fcurves(obj):
    """(F-curve collection, new(data_path, group) -> FCurve at index 0) of ``obj``'s own action, which is
    created (``<name>.metrics``), with its slot on 4.4+, when ``obj`` has none."""
    ad = obj.animation_data or obj.animation_data_create()
    if ad.action is None:
        ad.action = bpy.data.actions.new(f"{obj.name}.metrics")
    action = ad.action
    if not SLOTTED:
        return action.fcurves, lambda path, group: action.fcurves.new(path, index=0, action_group=group)
    from bpy_extras.anim_utils import action_ensure_channelbag_for_slot
    if ad.action_slot is None:
        ad.action_slot = action.slots.new(id_type='OBJECT', name=obj.name)
    fcurves = action_ensure_channelbag_for_slot(action, ad.action_slot).fcurves
    return fcurves, lambda path, group: fcurves.new(path, index=0, group_name=group)


def action_fcurves(action) -> list:
    """All F-curves of ``action`` (every slot's channelbag on 4.4+)."""
    if SLOTTED and getattr(action, "layers", None):
        return [fc for layer in action.layers for strip in layer.strips
                for bag in strip.channelbags for fc in bag.fcurves]
    return list(action.fcurves)


def set_keys(fc, frames, values, *, linear: bool = True) -> None:
    """Fill the empty F-curve ``fc`` with keys (frames (K,), values (K,)) in bulk."""
    co = np.empty((len(frames), 2), dtype=np.float32)
    co[:, 0], co[:, 1] = frames, values
    fc.keyframe_points.add(len(co))
    fc.keyframe_points.foreach_set("co", co.ravel())
    if linear:
        value = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items["LINEAR"].value
        fc.keyframe_points.foreach_set("interpolation", [value] * len(co))
    fc.update()


def write_action(action, obj, frames: np.ndarray, curves, *, linear: bool = True) -> None:
    """Key ``curves`` into ``action`` and assign it to ``obj``.

    curves: [(data_path, index, group, values)] keyed at ``frames`` (F,), values (F,); an entry may carry
    its own key frames as a fifth item, (data_path, index, group, values (K,), frames (K,)), for curves
    with fewer keys (reduced keys, constants). Keys are linear (Blender's default with ``linear=False``)
    and written in bulk. ``obj`` gets the action (and its slot on Blender 4.4+).
    """
    slot, new_fcurve = new_fcurves(action, obj)
    for curve in curves:
        path, i, group, values = curve[:4]
        set_keys(new_fcurve(path, i, group), frames if len(curve) < 5 else curve[4], values, linear=linear)
    ad = obj.animation_data or obj.animation_data_create()
    ad.action = action
    if slot is not None:
        ad.action_slot = slot


# ---- what a take is -------------------------------------------------------------------------------

@dataclass
class Take:
    """What a bake made. Frames are scene frames."""

    name: str
    action: bpy.types.Action
    ball: bpy.types.Object
    ball_action: bpy.types.Action
    frame_start: int
    frame_end: int
    catch_frame: int | None
    markers: list = field(default_factory=list)


@dataclass(frozen=True)
class TakePlan:
    """Where a take goes, decided before anything is created. frames: (F,) scene frame of each result
    frame; catch_frame: scene frame of the catch or None."""

    name: str
    frame_start: int
    frames: np.ndarray
    catch_frame: int | None

    @property
    def frame_end(self) -> int:
        return self.frame_start + len(self.frames) - 1


def addon_version() -> str:
    """The extension's version from its manifest ("unknown" if it cannot be read)."""
    try:
        with open(_MANIFEST, "rb") as f:
            return str(tomllib.load(f)["version"])
    except (OSError, KeyError, tomllib.TOMLDecodeError):
        return "unknown"


def next_take_name() -> str:
    """``Catch.NNN`` one above the highest take number among the file's actions and ball objects."""
    pattern = re.compile(rf"(?:Ball\.)?{TAKE_PREFIX}\.(\d+)")
    names = [a.name for a in bpy.data.actions] + [o.name for o in bpy.data.objects]
    numbers = [int(m.group(1)) for n in names if (m := pattern.fullmatch(n))]
    return f"{TAKE_PREFIX}.{max(numbers, default=0) + 1:03d}"


def check_result(result) -> None:
    """ValueError if ``result`` cannot be baked (missing bodies, wrong shapes, non-finite values)."""
    missing = [n for n in BODY_NAMES if n not in result.body_names]
    if missing:
        raise ValueError(f"the result lacks the bodies {', '.join(missing)}")
    n = len(result.times)
    nb = len(result.body_names)
    if n < 1:
        raise ValueError("the result has no frames")
    shapes = {"body_pos": (n, nb, 3), "body_quat": (n, nb, 4), "rest_quat": (nb, 4), "ball_pos": (n, 3)}
    for key, shape in shapes.items():
        arr = np.asarray(getattr(result, key))
        if arr.shape != shape:
            raise ValueError(f"result.{key} has shape {arr.shape}, expected {shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"result.{key} has non-finite values")


def catch_frame_index(result) -> int | None:
    """Result frame of the catch: the first output frame at or after the catch time (the ball is in the
    hand there; rounding to the nearest frame can land just before contact). None if not caught."""
    if result.catch_time is None:
        return None
    return min(int(math.ceil(result.catch_time * result.fps - 1e-6)), len(result.times) - 1)


def plan_take(result, scene, *, frame_start: int | None = None, name: str | None = None) -> TakePlan:
    """Check ``result`` (ValueError if it cannot be baked) and place its take: result frame 0 on scene
    frame ``frame_start`` (default ``scene.frame_start``), named ``name`` (default the next ``Catch.NNN``)."""
    check_result(result)
    frame_start = scene.frame_start if frame_start is None else int(frame_start)
    frames = frame_start + np.arange(len(result.times), dtype=float)
    catch_index = catch_frame_index(result)
    return TakePlan(name=name or next_take_name(), frame_start=frame_start, frames=frames,
                    catch_frame=None if catch_index is None else frame_start + catch_index)


def result_info(result, plan: TakePlan, body=None) -> dict:
    """The ``catch_motion_result`` object stored on the take's action; ``body``: the BodySpec the catch
    was simulated with (None: the bundled catcher), stored as ``body`` (``BodySpec.summary``)."""
    from ..sim_core.bodyspec import BodySpec

    return {
        "take": plan.name,
        "outcome": result.outcome,
        "reason": result.reason,
        "strategy": result.strategy,
        "catch_frame": plan.catch_frame,
        "catch_time": result.catch_time,
        "frame_start": plan.frame_start,
        "fps": float(result.fps),
        "throw": result.throw,
        "seed": int(result.seed),
        "policy": result.policy,
        "version": addon_version(),
        "sim_version": result.version,
        "body": (BodySpec.bundled() if body is None else body).summary(),
        "realism": episode_measures(result),          # sim_core/realism.py, from the take's frames
    }


# ---- making a take --------------------------------------------------------------------------------

def keep_previous_action(armature):
    """Give the armature's current action (the previous take) a fake user so it survives being replaced;
    returns (action or None, its slot or None)."""
    ad = armature.animation_data
    previous = ad.action if ad else None
    if previous is not None:
        previous.use_fake_user = True
    return previous, (getattr(ad, "action_slot", None) if previous is not None else None)


def new_take_action(plan: TakePlan, armature, curves) -> bpy.types.Action:
    """The take's action ``plan.name`` (fake user) keyed with ``curves`` (see ``write_action``) at
    ``plan.frames`` and assigned to ``armature``."""
    action = bpy.data.actions.new(plan.name)
    action.use_fake_user = True
    write_action(action, armature, plan.frames, curves)
    return action


def _ball_object(name: str, radius: float, armature) -> bpy.types.Object:
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=8, radius=radius)
    fill_mesh(mesh, bm, material("Catch Ball", (0.85, 0.9, 0.2, 1.0)), smooth=True)
    ball = bpy.data.objects.new(name, mesh)
    ball.parent = armature            # positions are in the catcher frame = armature space
    ball[TAKE_PROPERTY] = name.removeprefix("Ball.")
    collections = armature.users_collection or (bpy.context.scene.collection,)
    collections[0].objects.link(ball)
    return ball


def add_take_ball(name: str, result, armature, frames, *, parent_inverse=None):
    """(ball object, its action): the take's ball parented to ``armature``, keyed at ``frames`` (F,) from
    ``result.ball_pos`` (catcher frame, m). ``parent_inverse`` (4x4 Matrix) maps the catcher frame into
    the armature's space when the two differ (a retargeted rig); default identity."""
    radius = float(result.throw.get("ball", {}).get("radius", 0.033)) if result.throw else 0.033
    ball = _ball_object(f"Ball.{name}", radius, armature)
    if parent_inverse is not None:
        ball.matrix_parent_inverse = parent_inverse
    ball_action = bpy.data.actions.new(f"Ball.{name}")
    write_action(ball_action, ball, frames,
                 [("location", k, "Ball", np.asarray(result.ball_pos)[:, k]) for k in range(3)])
    return ball, ball_action


def _phase_changes(result) -> list[tuple[int, str]]:
    """[(result frame, phase name)] where the phase differs from the previous frame."""
    phase = np.asarray(result.phase, dtype=int)
    return [(f, PHASES[phase[f]]) for f in range(1, len(phase)) if phase[f] != phase[f - 1]]


def add_take_markers(scene, name: str, result, frame_start: int, catch_frame) -> list[str]:
    """Timeline markers of the take (throw, phase changes, catch); returns their labels."""
    markers = [(frame_start, f"{name} throw")]
    markers += [(frame_start + f, f"{name} {phase}") for f, phase in _phase_changes(result)]
    if catch_frame is not None:
        markers.append((catch_frame, f"{name} catch"))
    for frame, label in markers:
        scene.timeline_markers.new(label, frame=int(frame))
    return [m[1] for m in markers]


def finish_take(scene, armature, result, plan: TakePlan, action, info: dict, *, parent_inverse=None) -> Take:
    """The wrap-up of a bake: ``info`` stored on ``action`` as ``catch_motion_result``, the ball and the
    markers added, the scene frame range set to the take. Returns the Take."""
    action[RESULT_PROPERTY] = json.dumps(info)
    ball, ball_action = add_take_ball(plan.name, result, armature, plan.frames, parent_inverse=parent_inverse)
    markers = add_take_markers(scene, plan.name, result, plan.frame_start, plan.catch_frame)
    scene.frame_start = plan.frame_start
    scene.frame_end = plan.frame_end
    return Take(name=plan.name, action=action, ball=ball, ball_action=ball_action, frame_start=plan.frame_start,
                frame_end=plan.frame_end, catch_frame=plan.catch_frame, markers=markers)
