"""Scene objects of Catch Motion and the messages the panel shows.

- ``add_catcher``: the bundled rig at a location: an armature whose bones are the 15 bodies of
  ``rigs/catcher/catcher.xml`` (named as the bodies), a mannequin mesh built from the model's geoms
  (each part weighted 100 % to its bone, Armature modifier), a thrower empty and a target empty placed so
  that the default throw arrives within reach.
- ``add_throw_objects``: a thrower and a target empty placed in any catcher frame (a foreign rig's too).
- ``CatchInputError`` / ``describe_error``: input the add-on cannot use, and the one-line message the
  panel shows for it.

The request read from the scene (throw, catch options, checks) is built in ``request``.
"""

from __future__ import annotations

from dataclasses import dataclass

import bmesh
import bpy
import numpy as np
from mathutils import Matrix, Quaternion, Vector

from ..sim_core.model import BODY_NAMES, load_model, rest_frames, skeleton

THROWER_NAME = "Catch Thrower"
TARGET_NAME = "Catch Target"
# Default aim, catcher frame (m): thrower 6 m in front at release height, target beside the right
# shoulder at chest height in the frontal plane (Y = 0), well within arm's reach.
THROWER_OFFSET = (0.0, -6.0, 1.6)
TARGET_OFFSET = (-0.35, 0.0, 1.25)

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


def is_bundled_rig(obj) -> bool:
    """True if the armature ``obj`` has every bone in BODY_NAMES (it is baked without retargeting)."""
    return all(name in obj.data.bones for name in BODY_NAMES)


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

    thrower, target = add_throw_objects(context, Matrix.Translation(Vector(location)))
    for obj in context.view_layer.objects:
        obj.select_set(False)
    armature.select_set(True)
    context.view_layer.objects.active = armature
    return CatcherObjects(armature, mannequin, thrower, target)


def add_throw_objects(context, frame: Matrix) -> tuple:
    """(thrower, target): empties at the default aim (THROWER_OFFSET, TARGET_OFFSET) of the catcher frame
    whose world matrix is ``frame``, in the active collection; they become the scene's Thrower and Target."""
    collection = context.collection or context.scene.collection
    thrower = _empty(THROWER_NAME, frame @ Vector(THROWER_OFFSET), 'SPHERE', 0.1, collection)
    target = _empty(TARGET_NAME, frame @ Vector(TARGET_OFFSET), 'PLAIN_AXES', 0.15, collection)
    settings = context.scene.catch_motion
    settings.thrower, settings.target = thrower, target
    return thrower, target


def remove_objects(objects) -> None:
    """Delete ``objects`` (empties made by ``add_throw_objects``) and clear the scene settings naming them."""
    settings = bpy.context.scene.catch_motion
    for obj in objects:
        if settings.thrower == obj:
            settings.thrower = None
        if settings.target == obj:
            settings.target = None
        bpy.data.objects.remove(obj)


def describe_error(e: Exception) -> str:
    """The one-line message the panel shows for a ValueError of the add-on's checks or of sim_core."""
    text = str(e)
    return text[:1].upper() + text[1:]
