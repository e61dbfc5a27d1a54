"""The catch request: the scene's Catch settings read into plain, checked sim_core data.

``catch_request(context)`` gives, for the active armature, the ``CatchRequest`` (``ThrowSpec``,
``CatchConfig``, seed) and, for a rig other than the bundled catcher, the ``RetargetTarget`` (bone map,
catcher frame, retarget options, the body). A foreign rig is simulated with a body of its own size and
proportions (``rig_body``: measured through its bone map, Height and Mass overridable in the panel), so
its take needs no kinematic lean; the bundled rig keeps the bundled body. Every check runs here, before
any Blender data is made, and a failed check raises ``CatchInputError`` (a ValueError) whose message uses
the panel's names and says what to do.
``describe_error`` turns any ValueError (sim_core's included) into the one line the panel shows.

The catcher frame is the armature's local space for the bundled rig (metres, Z up, the catcher at the
origin facing -Y, its left side +X) and ``retarget.apply.catcher_frame`` for any other rig. Every position
handed to sim_core is converted into it, so the armature may be moved, turned about Z or scaled uniformly.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

import bpy
import numpy as np
from mathutils import Vector

from ..sim_core.config import CatchConfig
from ..sim_core.model import BODY_NAMES, BallSpec
from ..sim_core.throws import ThrowSpec
from .scene_setup import CatchInputError, is_bundled_rig

MAX_DISTANCE = 1.0e4      # m: a Thrower or Target farther than this from the catcher is refused
UPRIGHT_TOLERANCE_DEG = 0.5   # how far the bundled catcher's up axis may lean from world +Z
SCALE_TOLERANCE = 1e-3        # relative spread allowed between the three scale factors


@dataclass(frozen=True)
class CatchRequest:
    """Everything one simulation needs, already checked."""

    throw: ThrowSpec
    config: CatchConfig
    seed: int


@dataclass(frozen=True)
class RetargetTarget:
    """How a foreign rig is baked: preset key, bones body -> rig bone, preset properties, the rig's
    catcher frame (world Matrix), retarget options, key tolerance and the BodySpec simulated (None: the
    bundled catcher's, when Body from Rig is off)."""

    key: str
    bones: dict
    properties: dict
    frame: object
    options: object
    key_tolerance: float
    body: object = None


# ---- the armature ---------------------------------------------------------------------------------

def _article(word: str) -> str:
    return f"an {word}" if word[:1] in "aeiou" else f"a {word}"


def check_transform(obj, *, upright: bool) -> None:
    """CatchInputError if ``obj``'s scale is zero, negative or non-uniform, or (``upright``) if its up
    axis is not world +Z (only a turn about Z is allowed): the catcher frame would tilt with it."""
    mw = obj.matrix_world
    scale = np.array(mw.to_scale()[:], dtype=float)
    fix = "select it and apply the scale (Ctrl+A > Scale) or set Scale to one value above 0 in Object Properties"
    if not np.all(np.isfinite(scale)) or scale.min() <= 1e-6 or mw.to_3x3().determinant() <= 0.0:
        raise CatchInputError(f"Armature '{obj.name}' has the scale ({', '.join(f'{s:.3g}' for s in scale)}); "
                              f"{fix}")
    if scale.max() > (1.0 + SCALE_TOLERANCE) * scale.min():
        raise CatchInputError(f"Armature '{obj.name}' has a non-uniform scale "
                              f"({', '.join(f'{s:.3g}' for s in scale)}); {fix}")
    up = mw.to_3x3().normalized() @ Vector((0.0, 0.0, 1.0))
    if upright and up.z < math.cos(math.radians(UPRIGHT_TOLERANCE_DEG)):
        raise CatchInputError(f"Armature '{obj.name}' does not stand upright: its up axis points "
                              f"({up.x:.2f}, {up.y:.2f}, {up.z:.2f}), not world +Z; the catcher may only be "
                              "turned about Z: apply the rotation (Ctrl+A > Rotation) or clear it (Alt+R)")


def check_armature(obj, *, require_bones: bool = True) -> bpy.types.Object:
    """``obj`` if it is an armature (with every bone in BODY_NAMES unless ``require_bones`` is False: a
    foreign rig that is retargeted) with a usable transform; else CatchInputError naming the problem."""
    if obj is None:
        raise CatchInputError("No active object: select the catcher armature (or click Add Catcher)")
    if obj.type != 'ARMATURE':
        raise CatchInputError(f"Active object '{obj.name}' is {_article(obj.type.lower())}, not an armature: "
                              "select the catcher armature")
    if obj.mode == 'EDIT':
        raise CatchInputError(f"Armature '{obj.name}' is in Edit Mode; switch to Object or Pose Mode")
    missing = [name for name in BODY_NAMES if name not in obj.data.bones]
    if missing and require_bones:
        raise CatchInputError(f"Armature '{obj.name}' lacks the bones {', '.join(missing)}; "
                              "use Add Catcher or rename its bones to the body names")
    check_transform(obj, upright=not missing)
    return obj


# ---- the throw ------------------------------------------------------------------------------------

def scene_fps(scene) -> float:
    """The scene's frame rate in frames/s (fps / fps_base)."""
    return scene.render.fps / scene.render.fps_base


def to_catcher_frame(armature, point, frame=None) -> np.ndarray:
    """World ``point`` (3,) -> (3,) in the catcher frame: the armature's local space, or the world matrix
    ``frame`` of a retargeted rig's catcher frame (``retarget.apply.catcher_frame``)."""
    frame = armature.matrix_world if frame is None else frame
    local = frame.inverted_safe() @ Vector(point)
    return np.round(np.array(local[:], dtype=float), 6)   # Blender stores float32: keep the JSON tidy


def _finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise CatchInputError(f"{name} is {value}; enter a number")
    return value


def object_place(armature, obj, role: str, frame=None) -> np.ndarray:
    """(3,) m position of the Thrower or Target ``obj`` (``role``) in the catcher frame (``frame``: see
    ``to_catcher_frame``); CatchInputError naming the object if it is not at a usable place."""
    world = np.array(obj.matrix_world.translation[:], dtype=float)
    local = to_catcher_frame(armature, world, frame) if np.all(np.isfinite(world)) else world
    if not np.all(np.isfinite(local)) or np.abs(local).max() > MAX_DISTANCE:
        shown = ", ".join(f"{v:.3g}" for v in world)
        raise CatchInputError(f"{role} '{obj.name}' is at ({shown}) m; move it within "
                              f"{MAX_DISTANCE / 1000:g} km of the catcher")
    return local


def throw_from_objects(armature, thrower, target, *, flight_time: float, ball_mass: float,
                       ball_radius: float, frame=None) -> ThrowSpec:
    """The throw from ``thrower``'s location through ``target``'s after ``flight_time`` s, catcher frame
    (``frame``: see ``to_catcher_frame``).

    Raises CatchInputError or ThrowError (both ValueError) with a message for the user.
    """
    if thrower is None or target is None:
        raise CatchInputError("Set a Thrower and a Target object in the Catch panel (Add Catcher makes both)")
    if thrower == target:
        raise CatchInputError(f"Thrower and Target are the same object '{thrower.name}'; pick two objects")
    ball = BallSpec(_finite("Ball mass", ball_mass), _finite("Ball radius", ball_radius))
    release = object_place(armature, thrower, "Thrower", frame)
    arrival = object_place(armature, target, "Target", frame)
    return ThrowSpec.aimed(release, arrival, _finite("Flight Time", flight_time), ball)


def resolved_path(path: str) -> str:
    """A property file path made absolute (Blender's // prefix is relative to the .blend file)."""
    return os.path.abspath(bpy.path.abspath(path)) if path else ""


def schedule_options(scene) -> dict:
    """The CatchConfig fields (``schedule``, ``policy``) of ``scene``'s Timing Policy selector; a policy
    file that does not load raises ValueError naming it (never a silent fallback to another schedule)."""
    from ..sim_core.policy import load_policy
    settings = getattr(scene, "catch_motion_policy", None)
    if settings is None:
        return {"schedule": CatchConfig.schedule, "policy": ""}
    path = resolved_path(settings.policy_path)
    if settings.schedule == 'POLICY':
        load_policy(path)
    return {"schedule": settings.schedule.lower(), "policy": path}


def _config_labels(scene, settings) -> dict:
    """CatchConfig field -> (value, how the panel names it with its value) for the fields the panel sets."""
    fps, f_max = scene_fps(scene), settings.f_max
    return {"fps": (fps, f"The scene frame rate ({fps:g} fps)", "; change it in Output Properties > Frame Rate"),
            "f_max": (f_max, f"Max Hand Force {f_max:.3g} N", ""),
            "strategy": (settings.strategy.lower(), f"Hands '{settings.strategy}'", "")}


def catch_config(scene, settings, **fields) -> CatchConfig:
    """The CatchConfig of the panel's settings (and ``fields``). A value sim_core refuses is named as the
    panel names it, with sim_core's requirement: "Max Hand Force 0 N must be above 0 and at most 1000 N"."""
    labels = _config_labels(scene, settings)
    for name, (value, label, hint) in labels.items():
        try:
            CatchConfig(**{name: value})
        except ValueError as e:
            text = str(e)
            requirement = text[text.find("must be"):] if "must be" in text else f"is refused: {text}"
            raise CatchInputError(f"{label} {requirement}{hint}") from None
    return CatchConfig(**{name: value for name, (value, _, _) in labels.items()}, **fields)


def request_from_settings(context, armature, *, frame=None, body=None) -> CatchRequest:
    """Read ``scene.catch_motion`` into a checked CatchRequest (raises ValueError with a user message).
    ``frame``: the catcher frame's world matrix for a retargeted rig (default: the armature's space);
    ``body``: the BodySpec to simulate (default: the bundled catcher's)."""
    scene = context.scene
    settings = scene.catch_motion
    context.view_layer.update()  # matrix_world of objects moved by scripts since the last redraw
    throw = throw_from_objects(armature, settings.thrower, settings.target,
                               flight_time=settings.flight_time, ball_mass=settings.ball_mass,
                               ball_radius=settings.ball_radius, frame=frame)
    config = catch_config(scene, settings, **schedule_options(scene), **({} if body is None else {"body": body}))
    return CatchRequest(throw=throw, config=config, seed=int(settings.seed))


# ---- a foreign rig ------------------------------------------------------------------------------

@dataclass(frozen=True)
class RigBody:
    """The body of a foreign rig: ``spec`` (BodySpec) and ``measured`` (``measure.RigMeasure``)."""

    spec: object
    measured: object

    @property
    def scale(self) -> float:
        """World metres per simulated metre: 1 for the height the rig measures; with Height overridden,
        measured / given, so the rig and the scene around it (thrower, target, ball) are read at the
        character's real size."""
        return 1.0 if self.spec.source.get("height") == "rig" else self.measured.height / self.spec.height

    @property
    def hand_ratio(self) -> float:
        """The rig's hand (wrist to fingertips, as measured, at the body's height) over the body's: 1 when
        the body took the rig's hand, else the ratio to Winter's (``solve.RetargetOptions.hand_ratio``)."""
        k = self.spec.height / self.measured.height
        return k * self.measured.lengths["hand"] / self.spec.length("hand")


def _body_labels(settings, armature, m) -> dict:
    """BodySpec field -> how the panel names it with its value."""
    labels = {"height": (f"Height {settings.body_height:.2f} m" if settings.use_body_height else
                         f"The height of '{armature.name}' ({m.height:.2f} m, head to sole)"),
              "mass": f"Mass {settings.body_mass:.1f} kg" if settings.use_body_mass else "Mass (BMI 22)"}
    for name, value in m.lengths.items():
        labels[name] = f"The {name.replace('_', ' ')} of '{armature.name}' ({value:.3f} m)"
    return labels


def rig_body(context, armature, bones: dict) -> RigBody:
    """Measure ``armature`` through ``bones`` (body -> rig bone) and build its BodySpec with the panel's
    Height and Mass overrides. CatchInputError in the panel's words: a bone of zero length, or a value
    out of the body's range ("The height of 'Hero' (2.61 m, head to sole) is outside 1.2-2.3 m; scale
    the armature or override Height in Catch > Body")."""
    from .retarget import apply, measure

    settings = context.scene.catch_motion
    try:
        m = measure.measure(apply.rig_points(armature, bones))
    except measure.RigBodyError as e:
        raise CatchInputError(f"Cannot measure the body of '{armature.name}': {e}; fix the rig or its bone map "
                              "in Catch > Retarget, or turn off Body from Rig") from None
    labels = _body_labels(settings, armature, m)
    try:
        spec = measure.body_spec(m, height=settings.body_height if settings.use_body_height else None,
                                 mass=settings.body_mass if settings.use_body_mass else None)
    except ValueError as e:
        text = str(e)                     # BodySpec's: "body height 2.6 m is outside 1.2-2.3 m ..."
        field = next((f for f in labels if text.startswith(f"body {f} ")), None)
        at = max(text.find(" is outside "), text.find(" must be "))
        requirement = text[at + 1:] if field and at >= 0 else f"is refused: {text}"
        label = labels.get(field, f"The body of '{armature.name}'")
        hint = ("; scale the armature or override Height in Catch > Body" if field != "mass"
                else "; override Mass in Catch > Body")
        raise CatchInputError(f"{label} {requirement}{hint}") from None
    return RigBody(spec=spec, measured=m)


def catcher_frame_of(context, armature):
    """(world Matrix of ``armature``'s catcher frame, RetargetTarget or None for the bundled rig). With
    Body from Rig (the default) the frame's floor is the rig's sole, its scale ``RigBody.scale``, and the
    target carries the rig's body, retargeted without a lean."""
    if is_bundled_rig(armature):
        return armature.matrix_world.copy(), None
    from .retarget import apply, rig_map
    key, bones, props = rig_map.resolve(armature)
    options, tolerance = rig_map.options_of(armature)
    context.view_layer.update()
    body = None
    if context.scene.catch_motion.body_from_rig:
        rb = rig_body(context, armature, bones)
        body = rb.spec
        frame = apply.catcher_frame(armature, bones, floor=rb.measured.sole, scale=rb.scale)
        options = dataclasses.replace(options, reach_assist=False, hand_ratio=rb.hand_ratio)
    else:
        frame = apply.catcher_frame(armature, bones)
    return frame, RetargetTarget(key, bones, props, frame, options, tolerance, body)


def catch_request(context):
    """(armature, CatchRequest, RetargetTarget or None) for the active armature: the bundled rig is the
    catcher itself (None); any other armature is retargeted through its preset, simulated with its own
    body. Raises ValueError with a user message (missing bones, a body out of range included) before
    anything is created."""
    armature = check_armature(context.view_layer.objects.active, require_bones=False)
    _, rig = catcher_frame_of(context, armature)
    frame = None if rig is None else rig.frame
    body = None if rig is None else rig.body
    return armature, request_from_settings(context, armature, frame=frame, body=body), rig
