"""Make the figure of docs/retargeting.md: a catch retargeted onto a Rigify character, as a strip of
Workbench renders (bpy module).

    .venv/bin/python tools/figures/retargeting.py [--out docs/img/retarget_rigify_strip.png]

A Rigify rig is generated from Blender's human metarig; a plain mannequin (one capsule per deform bone,
weighted to it) stands in for a character mesh. The throw is placed in the rig's catcher frame and the
catch is made with the panel's operator (``catch_motion.generate``), exactly as an animator would; the
stage and camera come from ``addon/render.py``. Prints one JSON line (take, outcome, frames rendered).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import bpy_bootstrap  # noqa: E402  (tools/bpy_bootstrap.py)

ROOT = Path(bpy_bootstrap.REPO_ROOT)
PKG = bpy_bootstrap.ADDON_MODULE
FACE = ("eye", "lid", "brow", "ear", "nose", "lip", "cheek", "jaw", "chin", "tongue", "teeth", "forehead",
        "temple", "breast")


def _setup_bpy():
    """bpy with Rigify and Catch Motion enabled (``tools/bpy_bootstrap.py``)."""
    return bpy_bootstrap.start(addons=("rigify", PKG))


def rigify_rig(bpy):
    """A generated Rigify rig (``bpy_bootstrap.rigify_rig``) with its widget shapes left out of renders."""
    rig = bpy_bootstrap.rigify_rig(bpy)
    for coll in bpy.data.collections:            # Rigify's widget shapes stay out of the picture
        if coll.name.startswith("WGTS"):
            coll.hide_render = True
    return rig


def mannequin(bpy, rig):
    """A mesh of capsules along the rig's deform bones (100 % weights), deformed by the rig."""
    import bmesh
    from mathutils import Matrix, Vector

    mesh = bpy.data.meshes.new("Mannequin")
    obj = bpy.data.objects.new("Mannequin", mesh)
    bm = bmesh.new()
    deform = bm.verts.layers.deform.verify()
    for bone in rig.data.bones:
        part = bone.name.removeprefix("DEF-")
        if not bone.use_deform or part.startswith(FACE) or part.startswith("palm"):
            continue
        head, tail = bone.head_local, bone.tail_local
        length = (tail - head).length
        if length < 1e-4:
            continue
        if "spine.006" in bone.name:        # the head: a sphere, below
            radius, depth = 0.0, 0.0
        elif "spine.00" in bone.name and bone.name[-1] in "45":   # neck
            radius, depth = 0.05, length
        elif "spine" in bone.name:
            radius, depth = 0.115, length
        elif "pelvis" in bone.name:
            radius, depth = 0.09, length
        elif "f_" in bone.name or "thumb" in bone.name:
            radius, depth = 0.009, length
        elif "hand" in bone.name:
            radius, depth = 0.03, length
        elif "foot" in bone.name or "toe" in bone.name:
            radius, depth = 0.04, length
        elif "shoulder" in bone.name:
            radius, depth = 0.045, length
        else:
            radius, depth = 0.055 if ("thigh" in bone.name or "shin" in bone.name) else 0.04, length
        group = obj.vertex_groups.new(name=bone.name).index
        axis = (tail - head).normalized()
        if radius == 0.0:
            verts = bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=10, radius=0.105,
                                              matrix=Matrix.Translation(head + axis * 0.45 * length))["verts"]
            for v in verts:
                v[deform][group] = 1.0
            continue
        rot = Vector((0, 0, 1)).rotation_difference(axis).to_matrix().to_4x4()
        centre = head + axis * (length / 2.0)
        m = Matrix.Translation(centre) @ rot
        verts = bmesh.ops.create_cone(bm, cap_ends=True, segments=12, radius1=radius, radius2=radius * 0.85,
                                      depth=depth, matrix=m)["verts"]
        verts += bmesh.ops.create_uvsphere(bm, u_segments=12, v_segments=6, radius=radius,
                                           matrix=Matrix.Translation(head))["verts"]
        for v in verts:
            v[deform][group] = 1.0
    bm.to_mesh(mesh)
    bm.free()
    for p in mesh.polygons:
        p.use_smooth = True
    mat = bpy.data.materials.new("Mannequin")
    mat.diffuse_color = (0.55, 0.62, 0.75, 1.0)
    mesh.materials.append(mat)
    bpy.context.scene.collection.objects.link(obj)
    obj.parent = rig
    obj.modifiers.new("Armature", 'ARMATURE').object = rig
    return obj


def strip_frames(scene, result, catch: int, before_catch: tuple = ()) -> tuple[list, dict]:
    """(frames, labels) of a strip: the first frame, the start of the reaching phase, half way from there
    to ``catch`` (the catch frame), the frames ``before_catch`` frames before it, the catch, and 12 frames
    on; labels name the throw, the reach and the catch."""
    start = scene.frame_start
    reach = start + int(round(next(p["start"] for p in result.phases if p["phase"] == "reaching") * result.fps))
    frames = [start, reach, (reach + catch) // 2, *(catch - k for k in before_catch), catch,
              min(catch + 12, scene.frame_end)]
    return frames, {start: "throw", reach: "reaching", catch: "catch"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "img" / "retarget_rigify_strip.png"))
    ap.add_argument("--arrival", type=float, nargs=3, default=(-0.35, 0.0, 1.3),
                    help="arrival point of the throw in the rig's catcher frame (m)")
    args = ap.parse_args(argv)
    bpy = _setup_bpy()
    from mathutils import Matrix, Vector

    render = importlib.import_module(PKG + ".addon.render")
    episode = importlib.import_module(PKG + ".sim_core.episode")
    request_builder = importlib.import_module(PKG + ".addon.request")

    rig = rigify_rig(bpy)
    mannequin(bpy, rig)
    context = bpy.context
    scene = context.scene
    scene.render.fps = 30
    frame, _ = request_builder.catcher_frame_of(context, rig)
    for name, p in (("Thrower", (0.0, -6.0, 1.7)), ("Target", args.arrival)):
        e = bpy.data.objects.new(name, None)
        e.location = frame @ Vector(p)
        scene.collection.objects.link(e)
        setattr(scene.catch_motion, name.lower(), e)
    scene.catch_motion.flight_time = 1.0
    context.view_layer.objects.active = rig
    assert bpy.ops.catch_motion.generate() == {'FINISHED'}
    info = json.loads(rig.animation_data.action["catch_motion_result"])

    # The same simulation again (deterministic) for the stage's framing.
    _, request, _ = request_builder.catch_request(context)
    result = episode.simulate(request.throw, request.config, seed=request.seed)
    scale = info["retarget"]["root_scale"]
    framer = bpy.data.objects.new("Catch Frame (scaled)", None)
    scene.collection.objects.link(framer)
    framer.matrix_world = frame @ Matrix.Diagonal((scale, scale, scale, 1.0))
    unit = bpy.data.objects.new("Catch Frame", None)
    scene.collection.objects.link(unit)
    unit.matrix_world = frame
    context.view_layer.update()
    width, height = 480, 640
    stage = render.setup_stage(scene, framer, result, resolution=(width, height), caption=True, trail=False,
                               span=0.9)
    # A more frontal view than the default, from the catching side, so the hand and ball are in front.
    side = -1.0 if info["strategy"] != "left" else 1.0
    rot = np.array(frame.to_3x3(), dtype=float)
    render.frame_camera(stage.camera, render.framing_points(framer, result, None, 0.9), width / height,
                        direction=(0.55 * side, -1.0, 0.22), rotation=rot)
    view = stage.camera.data.ortho_scale
    stage.caption.data.size = 0.055 * view
    stage.caption.location = (-0.46 * view * width / height, 0.42 * view, -1.0)
    render.ball_trail(scene, unit, result, end_frame=result.catch_frame)

    frames, labels = strip_frames(scene, result, info["catch_frame"], before_catch=(3,))
    tmp = Path(tempfile.mkdtemp(prefix="catch_motion_strip_"))
    paths = render.render_frames(scene, frames, tmp, stage=stage,
                                 caption=lambda f: f"frame {f}" + (f"  {labels[f]}" if f in labels else ""))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    render.strip_image(paths, args.out)
    print(json.dumps({"take": info["take"], "outcome": info["outcome"], "strategy": info["strategy"],
                      "catch_frame": info["catch_frame"], "frames": frames, "root_scale": scale, "out": args.out}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
