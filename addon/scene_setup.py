"""Scene objects of Catch Motion and the request read from the scene.

- ``add_catcher``: the bundled rig at a location: an armature whose bones are the 15 bodies of
  ``rigs/catcher/catcher.xml`` (named as the bodies), a mannequin mesh built from the model's geoms
  (each part weighted 100 % to its bone, Armature modifier), a thrower empty and a target empty placed so
  that the default throw arrives within reach.
- ``check_armature``: the armature a take is baked onto, with all bones the simulation drives.
- ``throw_from_objects`` / ``request_from_settings``: the throw and catch options in the catcher frame.

The catcher frame is the armature's local space: metres, Z up, the catcher at the origin facing -Y, its
left side +X. Every position handed to sim_core is converted into it, so the armature may be moved,
rotated or scaled in the scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import bmesh
import bpy
import numpy as np
from mathutils import Matrix, Quaternion, Vector

from ..sim_core.config import CatchConfig
from ..sim_core.model import BODY_NAMES, BallSpec, load_model, rest_frames, skeleton
from ..sim_core.throws import ThrowSpec

THROWER_NAME = "Catch Thrower"
TARGET_NAME = "Catch Target"
# Default aim, catcher frame (m): thrower 6 m in front at release height, target beside the right
# shoulder at chest height in the frontal plane (Y = 0), well within arm's reach.
THROWER_OFFSET = (0.0, -6.0, 1.6)
TARGET_OFFSET = (-0.35, 0.0, 1.25)
MAX_HAND_FORCE = 1000.0   # N: larger "max hand force" values are refused as absurd

# MuJoCo geom type codes (mjtGeom) used by the mannequin.
_SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX = 2, 3, 4, 5, 6


class CatchInputError(ValueError):
    """Input the add-on cannot use; the message says what is wrong and how to fix it."""


@dataclass
class CatcherObjects:
    """What ``add_catcher`` made."""

    armature: bpy.types.Object
    mannequin: bpy.types.Object
    thrower: bpy.types.Object
    target: bpy.types.Object


@dataclass(frozen=True)
class CatchRequest:
    """Everything one simulation needs, already checked."""

    throw: ThrowSpec
    config: CatchConfig
    seed: int


# ---- checks and the request -----------------------------------------------------------------------

def check_armature(obj, *, require_bones: bool = True) -> bpy.types.Object:
    """``obj`` if it is an armature (with every bone in BODY_NAMES unless ``require_bones`` is False: a
    foreign rig that is retargeted); else CatchInputError naming the problem."""
    if obj is None:
        raise CatchInputError("No active object: select the catcher armature (or click Add Catcher)")
    if obj.type != 'ARMATURE':
        raise CatchInputError(f"Active object '{obj.name}' is a {obj.type.lower()}, not an armature: "
                              "select the catcher armature")
    if obj.mode == 'EDIT':
        raise CatchInputError(f"Armature '{obj.name}' is in Edit Mode; switch to Object or Pose Mode")
    missing = [name for name in BODY_NAMES if name not in obj.data.bones]
    if missing and require_bones:
        raise CatchInputError(f"Armature '{obj.name}' lacks the bones {', '.join(missing)}; "
                              "use Add Catcher or rename its bones to the body names")
    return obj


def scene_fps(scene) -> float:
    """The scene's frame rate in frames/s (fps / fps_base)."""
    return scene.render.fps / scene.render.fps_base


def is_bundled_rig(obj) -> bool:
    """True if the armature ``obj`` has every bone in BODY_NAMES (it is baked without retargeting)."""
    return all(name in obj.data.bones for name in BODY_NAMES)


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
    try:
        ball = BallSpec(_finite("Ball mass", ball_mass), _finite("Ball radius", ball_radius))
    except ValueError as e:
        raise CatchInputError(f"{str(e)[0].upper()}{str(e)[1:]}") from e
    release = to_catcher_frame(armature, thrower.matrix_world.translation, frame)
    arrival = to_catcher_frame(armature, target.matrix_world.translation, frame)
    return ThrowSpec.aimed(release, arrival, float(flight_time), ball)


def request_from_settings(context, armature, *, frame=None) -> CatchRequest:
    """Read ``scene.catch_motion`` into a checked CatchRequest (raises ValueError with a user message).
    ``frame``: the catcher frame's world matrix for a retargeted rig (default: the armature's space)."""
    scene = context.scene
    settings = scene.catch_motion
    context.view_layer.update()  # matrix_world of objects moved by scripts since the last redraw
    throw = throw_from_objects(armature, settings.thrower, settings.target,
                               flight_time=settings.flight_time, ball_mass=settings.ball_mass,
                               ball_radius=settings.ball_radius, frame=frame)
    try:
        f_max = _finite("Max hand force", settings.f_max)
        if f_max > MAX_HAND_FORCE:
            raise CatchInputError(f"Max hand force {f_max:.3g} N is absurd; use at most {MAX_HAND_FORCE:.0f} N")
        from .train_op import schedule_options   # the Timing Policy selector (a bad policy file: ValueError)
        config = CatchConfig(fps=scene_fps(scene), strategy=settings.strategy.lower(), f_max=f_max,
                             **schedule_options(scene))
    except ValueError as e:
        raise CatchInputError(f"{str(e)[0].upper()}{str(e)[1:]}") from e
    return CatchRequest(throw=throw, config=config, seed=int(settings.seed))


# ---- the bundled rig ------------------------------------------------------------------------------

def _frame(pos, quat_wxyz) -> Matrix:
    """4x4 matrix of a frame at ``pos`` (3,) with orientation ``quat_wxyz`` (4,)."""
    return Matrix.Translation(Vector(pos)) @ Quaternion(quat_wxyz).to_matrix().to_4x4()


def _add_geom(bm, deform, group: int, gtype: int, size, matrix: Matrix) -> None:
    """Add one MuJoCo geom's shape (size as MuJoCo gives it) to ``bm``, weighted 1.0 to ``group``."""
    verts = []
    if gtype == _BOX:
        verts += bmesh.ops.create_cube(bm, size=1.0, matrix=matrix @ Matrix.Diagonal((*(2 * size[:3]), 1.0)))["verts"]
    elif gtype in (_SPHERE, _ELLIPSOID):
        scale = (size[0],) * 3 if gtype == _SPHERE else size[:3]
        verts += bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=8, radius=1.0,
                                           matrix=matrix @ Matrix.Diagonal((*scale, 1.0)))["verts"]
    elif gtype in (_CAPSULE, _CYLINDER):
        radius, half = float(size[0]), float(size[1])
        verts += bmesh.ops.create_cone(bm, cap_ends=True, segments=12, radius1=radius, radius2=radius,
                                       depth=2 * half, matrix=matrix)["verts"]
        if gtype == _CAPSULE:
            for end in (-half, half):
                verts += bmesh.ops.create_uvsphere(bm, u_segments=12, v_segments=6, radius=radius,
                                                   matrix=matrix @ Matrix.Translation((0, 0, end)))["verts"]
    for v in verts:
        v[deform][group] = 1.0


def material(name: str, color) -> bpy.types.Material:
    """The file's material ``name`` (made if missing) with viewport/Workbench colour ``color`` (RGBA, linear)."""
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    mat.diffuse_color = color
    return mat


def fill_mesh(mesh: bpy.types.Mesh, bm, mat: bpy.types.Material, *, smooth: bool = False) -> bpy.types.Mesh:
    """Write ``bm`` into ``mesh`` (and free it), shade it smooth if asked, and give it ``mat``."""
    bm.to_mesh(mesh)
    bm.free()
    if smooth:
        for poly in mesh.polygons:
            poly.use_smooth = True
    mesh.materials.append(mat)
    return mesh


def mannequin_object(model, name: str, armature) -> bpy.types.Object:
    """A mesh object of the character's geoms at rest, one vertex group per bone, deformed by ``armature``."""
    rest_pos, rest_quat = rest_frames(model)
    body_index = {model.body(name).id: i for i, name in enumerate(BODY_NAMES)}
    mesh = bpy.data.meshes.new(name)
    obj = bpy.data.objects.new(name, mesh)
    for bone in BODY_NAMES:
        obj.vertex_groups.new(name=bone)
    bm = bmesh.new()
    deform = bm.verts.layers.deform.verify()
    for g in range(model.ngeom):
        i = body_index.get(int(model.geom_bodyid[g]))
        if i is None:  # floor, ball
            continue
        matrix = _frame(rest_pos[i], rest_quat[i]) @ _frame(model.geom_pos[g], model.geom_quat[g])
        _add_geom(bm, deform, i, int(model.geom_type[g]), np.asarray(model.geom_size[g], dtype=float), matrix)
    fill_mesh(mesh, bm, material("Catch Mannequin", (0.75, 0.72, 0.68, 1.0)), smooth=True)
    obj.parent = armature
    mod = obj.modifiers.new("Armature", 'ARMATURE')
    mod.object = armature
    return obj


def _build_bones(context, armature) -> None:
    """Create the bones of ``skeleton()`` in ``armature`` (enters and leaves edit mode)."""
    bones = skeleton(load_model())
    view_layer = context.view_layer
    view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        edit_bones = armature.data.edit_bones
        for b in bones:
            eb = edit_bones.new(b["name"])
            eb.head = Vector(b["head"])
            eb.tail = Vector(b["tail"])
            eb.roll = 0.0
            eb.use_connect = False
        for b in bones:
            if b["parent"]:
                edit_bones[b["name"]].parent = edit_bones[b["parent"]]
    finally:
        bpy.ops.object.mode_set(mode='OBJECT')
    for pb in armature.pose.bones:
        pb.rotation_mode = 'QUATERNION'


def _empty(name: str, location, display: str, size: float, collection) -> bpy.types.Object:
    obj = bpy.data.objects.new(name, None)
    obj.empty_display_type = display
    obj.empty_display_size = size
    obj.location = location
    collection.objects.link(obj)
    return obj


def add_catcher(context, *, location=(0.0, 0.0, 0.0), name: str = "Catcher") -> CatcherObjects:
    """Build the bundled catcher at ``location`` (world, m), facing -Y; it becomes the active object.

    Also sets ``scene.catch_motion.thrower`` / ``.target`` to the new empties.
    """
    if context.mode != 'OBJECT' and context.view_layer.objects.active is not None:
        bpy.ops.object.mode_set(mode='OBJECT')
    collection = context.collection or context.scene.collection
    model = load_model()
    armature = bpy.data.objects.new(name, bpy.data.armatures.new(name))
    armature.location = location
    armature.show_in_front = True
    collection.objects.link(armature)
    _build_bones(context, armature)
    mannequin = mannequin_object(model, f"{armature.name} Mannequin", armature)
    collection.objects.link(mannequin)

    origin = Vector(location)
    thrower = _empty(THROWER_NAME, origin + Vector(THROWER_OFFSET), 'SPHERE', 0.1, collection)
    target = _empty(TARGET_NAME, origin + Vector(TARGET_OFFSET), 'PLAIN_AXES', 0.15, collection)

    for obj in context.view_layer.objects:
        obj.select_set(False)
    armature.select_set(True)
    context.view_layer.objects.active = armature
    settings = context.scene.catch_motion
    settings.thrower = thrower
    settings.target = target
    return CatcherObjects(armature, mannequin, thrower, target)


def describe_error(e: Exception) -> str:
    """A one-line message for the UI from a ValueError raised by the checks above or by sim_core."""
    text = str(e)
    return text[:1].upper() + text[1:]
