"""Viewport preview of a throw: the predicted ball path and the planned interception.

Objects (all parented to the catcher armature, so their coordinates are in the catcher frame, and tagged
with the custom property ``catch_motion_preview`` so a new preview replaces them):

- ``Catch Preview Path``: the ballistic path as a dashed green curve, from release until a little after
  the planned interception;
- ``Catch Preview Hand``: a small red sphere at the planned hand interception point;
- ``Catch Preview COM``: a flat disc at the planned centre of mass, seen from above.
"""

from __future__ import annotations

from dataclasses import dataclass

import bmesh
import bpy
import numpy as np

from .scene_setup import material

TAG = "catch_motion_preview"
PATH_NAME = "Catch Preview Path"
HAND_NAME = "Catch Preview Hand"
COM_NAME = "Catch Preview COM"
GREEN = (0.1, 0.9, 0.2, 1.0)
RED = (0.95, 0.1, 0.1, 1.0)
BLUE = (0.2, 0.45, 1.0, 1.0)


@dataclass
class Preview:
    """The preview objects made by ``draw_preview``."""

    path: bpy.types.Object
    hand: bpy.types.Object
    com: bpy.types.Object


def path_points(throw, end_time: float, *, step: float = 1.0 / 60.0) -> np.ndarray:
    """(n, 3) m predicted ball centres from release to ``end_time`` s, stopping at the floor (z = 0)."""
    t = np.arange(0.0, max(end_time, step) + 1e-9, step)
    pts = throw.position(t)
    above = np.nonzero(pts[:, 2] < 0.0)[0]
    return pts[: above[0] + 1] if len(above) else pts


def remove_preview() -> int:
    """Delete every preview object (and its unused data); returns how many objects were removed."""
    objs = [o for o in bpy.data.objects if TAG in o]
    for obj in objs:
        data = obj.data
        bpy.data.objects.remove(obj)
        if data is not None and data.users == 0:
            (bpy.data.curves if isinstance(data, bpy.types.Curve) else bpy.data.meshes).remove(data)
    return len(objs)


def _finish(obj, armature, color, mat_name: str) -> bpy.types.Object:
    obj.data.materials.append(material(mat_name, color))
    obj.color = color
    obj.parent = armature
    obj[TAG] = armature.name
    obj.hide_render = True
    collections = armature.users_collection or (bpy.context.scene.collection,)
    collections[0].objects.link(obj)
    return obj


def _dashed_curve(name: str, points: np.ndarray, *, dash: int = 3) -> bpy.types.Curve:
    """A 3D poly curve through ``points`` (n, 3), drawn as dashes of ``dash`` segments with equal gaps."""
    curve = bpy.data.curves.new(name, 'CURVE')
    curve.dimensions = '3D'
    curve.bevel_depth = 0.008
    for start in range(0, len(points) - 1, 2 * dash):
        seg = points[start: start + dash + 1]
        if len(seg) < 2:
            break
        spline = curve.splines.new('POLY')
        spline.points.add(len(seg) - 1)
        co = np.ones((len(seg), 4))
        co[:, :3] = seg
        spline.points.foreach_set("co", co.ravel())
    return curve


def _mesh(name: str, build) -> bpy.types.Mesh:
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    build(bm)
    bm.to_mesh(mesh)
    bm.free()
    return mesh


def draw_preview(armature, throw, plan, *, ball_radius: float = 0.033) -> Preview:
    """Replace the preview objects with ones for ``throw`` (ThrowSpec) and ``plan`` (sim_core Plan).

    The path runs until 0.4 s after the planned interception (or 2 s for a declined plan).
    """
    remove_preview()
    t_end = float(plan.interception_time) + 0.4 if np.isfinite(plan.interception_time) else 2.0
    path = bpy.data.objects.new(PATH_NAME, _dashed_curve(PATH_NAME, path_points(throw, t_end)))
    _finish(path, armature, GREEN, "Catch Preview Green")

    def sphere(bm):
        bmesh.ops.create_uvsphere(bm, u_segments=12, v_segments=6, radius=max(ball_radius, 0.03))

    def disc(bm):
        bmesh.ops.create_cone(bm, cap_ends=True, segments=24, radius1=0.12, radius2=0.12, depth=0.01)

    hand = bpy.data.objects.new(HAND_NAME, _mesh(HAND_NAME, sphere))
    hand.location = _finite_or_zero(plan.interception_point)
    _finish(hand, armature, RED, "Catch Preview Red")
    com = bpy.data.objects.new(COM_NAME, _mesh(COM_NAME, disc))
    com.location = _finite_or_zero(plan.interception_com)
    _finish(com, armature, BLUE, "Catch Preview Blue")
    hand.hide_viewport = not np.all(np.isfinite(plan.interception_point))
    com.hide_viewport = not np.all(np.isfinite(plan.interception_com))
    return Preview(path, hand, com)


def _finite_or_zero(p) -> tuple:
    p = np.asarray(p, dtype=float)
    return tuple(p) if p.shape == (3,) and np.all(np.isfinite(p)) else (0.0, 0.0, 0.0)


def plan_summary(plan, body=None) -> str:
    """One line for the panel, e.g. "right hand, interception in 0.92 s" (", after a lunge" or ", after
    walking 0.80 m" when the body moves first: from the standing COM of ``body``, the BodySpec planned
    with, default the bundled one)."""
    if plan.declined:
        return f"Declined: {plan.reason}" if plan.reason else "Declined: the ball is out of reach"
    hands = "both hands" if plan.strategy == "both" else f"{plan.strategy} hand"
    move = ""
    if plan.step is not None:
        move = ", after a lunge"
    elif plan.walk_to is not None:
        from ..sim_core.bodyspec import BodySpec
        from ..sim_core.planner import geometry
        standing = geometry(BodySpec.bundled() if body is None else body).standing_com
        move = f", after walking {float(np.linalg.norm(plan.walk_to - standing[:2])):.2f} m"
    return f"{hands}, interception in {plan.interception_time:.2f} s{move}"
