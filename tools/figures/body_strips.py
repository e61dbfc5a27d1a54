"""Make the body strips of docs/retargeting.md: a Rigify character scaled to a height catches with a body
built from it, as a strip of Workbench renders (bpy module).

    .venv/bin/python tools/figures/body_strips.py --height 1.55 --out docs/img/body_155_strip.png
    .venv/bin/python tools/figures/body_strips.py --height 1.95 --out docs/img/body_195_strip.png

A Rigify rig is generated from Blender's human metarig and scaled (object scale) so that it stands
``--height`` m tall; a plain mannequin stands in for its mesh (``retargeting.mannequin``). The throw's
arrival point is the bundled catcher's ``--arrival`` scaled by height / 1.75 m (as the standard suite
scales it) and placed in the rig's catcher frame; the catch is made with the panel's operator
(``catch_motion.generate``), so the body is measured from the rig (Body from Rig, the default). A 1.75 m
reference catcher (the bundled rig, grey) stands beside the character for scale. Prints one JSON line
(take, outcome, body height, largest lean, frames rendered).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import bpy_bootstrap  # noqa: E402  (tools/bpy_bootstrap.py)
import retargeting  # noqa: E402  (tools/figures/retargeting.py: the Rigify rig and its mannequin)

ROOT = Path(bpy_bootstrap.REPO_ROOT)
PKG = bpy_bootstrap.ADDON_MODULE
BUNDLED_HEIGHT = 1.75
REFERENCE_SIDEWAYS = 1.2    # m, the reference catcher beside the character, on the side away from the ball
REFERENCE_BEHIND = 0.5      # m, and behind it


def rig_height(rig) -> float:
    """m: the highest deform bone point above the lowest bone point (world z)."""
    mw = rig.matrix_world
    tops = [(mw @ p).z for b in rig.data.bones if b.use_deform for p in (b.head_local, b.tail_local)]
    lows = [(mw @ p).z for b in rig.data.bones for p in (b.head_local, b.tail_local)]
    return max(tops) - min(lows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--height", type=float, required=True, help="the character's height in m")
    ap.add_argument("--out", required=True, help="PNG to write")
    ap.add_argument("--arrival", type=float, nargs=3, default=(-0.3, 0.0, 1.25),
                    help="arrival point for the 1.75 m catcher (m, catcher frame); scaled by height / 1.75")
    ap.add_argument("--flight-time", type=float, default=1.0, help="s")
    args = ap.parse_args(argv)
    bpy = retargeting._setup_bpy()
    from mathutils import Vector

    render = importlib.import_module(PKG + ".addon.render")
    episode = importlib.import_module(PKG + ".sim_core.episode")
    request_builder = importlib.import_module(PKG + ".addon.request")

    rig = retargeting.rigify_rig(bpy)
    retargeting.mannequin(bpy, rig)
    k = args.height / rig_height(rig)
    rig.scale = (k, k, k)
    context = bpy.context
    scene = context.scene
    scene.render.fps = 30
    context.view_layer.objects.active = rig
    context.view_layer.update()
    frame, target = request_builder.catcher_frame_of(context, rig)
    arrival = np.asarray(args.arrival, float) * (args.height / BUNDLED_HEIGHT)
    for name, p in (("Thrower", (0.0, -6.0, 1.7)), ("Target", arrival)):
        e = bpy.data.objects.new(name, None)
        e.location = frame @ Vector(tuple(p))
        scene.collection.objects.link(e)
        setattr(scene.catch_motion, name.lower(), e)
    scene.catch_motion.flight_time = args.flight_time
    assert bpy.ops.catch_motion.generate() == {'FINISHED'}
    info = json.loads(rig.animation_data.action["catch_motion_result"])

    # The same simulation again (deterministic) for the stage's framing.
    _, request, _ = request_builder.catch_request(context)
    result = episode.simulate(request.throw, request.config, seed=request.seed)
    unit = bpy.data.objects.new("Catch Frame", None)
    scene.collection.objects.link(unit)
    unit.matrix_world = frame
    context.view_layer.update()

    # The bundled 1.75 m catcher beside the character, at rest, for scale.
    scene_setup = importlib.import_module(PKG + ".addon.scene_setup")
    side = -1.0 if info["strategy"] != "left" else 1.0
    ref_at = Vector((-side * REFERENCE_SIDEWAYS, REFERENCE_BEHIND, 0.0))     # catcher frame, m
    ref = scene_setup.add_catcher(context, location=tuple(frame @ ref_at), name="Reference")
    for obj in (ref.thrower, ref.target):
        bpy.data.objects.remove(obj)
    ref.armature.rotation_euler = frame.to_euler()
    scene.catch_motion.thrower = bpy.data.objects["Thrower"]
    scene.catch_motion.target = bpy.data.objects["Target"]
    context.view_layer.objects.active = rig
    context.view_layer.update()

    width, height = 480, 640
    stage = render.setup_stage(scene, unit, result, resolution=(width, height), caption=True, trail=False,
                               span=0.9)
    rot = np.array(frame.to_3x3(), dtype=float)
    points = render.framing_points(unit, result, None, 0.9)
    points = np.vstack([points, [list(frame @ (ref_at + Vector((dx, 0.0, h)))) for dx in (-0.35, 0.35)
                                 for h in (0.0, BUNDLED_HEIGHT + 0.1)]])
    render.frame_camera(stage.camera, points, width / height, direction=(0.55 * side, -1.0, 0.22), rotation=rot)
    view = stage.camera.data.ortho_scale
    stage.caption.data.size = 0.05 * view
    stage.caption.location = (-0.46 * view * width / height, 0.42 * view, -1.0)
    render.ball_trail(scene, unit, result, end_frame=result.catch_frame)

    frames, labels = retargeting.strip_frames(scene, result, info["catch_frame"])
    body = info["body"]
    tmp = Path(tempfile.mkdtemp(prefix="catch_motion_strip_"))
    paths = render.render_frames(
        scene, frames, tmp, stage=stage,
        caption=lambda f: f"{body['height']:.2f} m body  frame {f}" + (f"  {labels[f]}" if f in labels else ""))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    render.strip_image(paths, args.out)
    print(json.dumps({"take": info["take"], "outcome": info["outcome"], "strategy": info["strategy"],
                      "catch_frame": info["catch_frame"], "frames": frames, "body_height": body["height"],
                      "body_mass": body["mass"], "max_lean_deg": info["retarget"]["max_lean_deg"],
                      "arrival": [round(float(v), 3) for v in arrival], "out": args.out}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
