"""Make the figures of docs/results.md's walking section: a forward walk, a sidestep and a turn on the
spot, each baked with the panel's "Walk to Target" operator on the bundled catcher and rendered as a strip
of Workbench frames (bpy module).

    .venv/bin/python tools/figures/walking.py [--out-dir docs/img]

Each walk moves the target empty (and, for the turn, rotates it and asks the operator to end facing it),
exactly as an animator would. The same walk is simulated again (it is deterministic) to frame the camera.
Prints one JSON line per walk (name, outcome, position error, heading error, steps, slip, file).
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from retargeting import PKG, ROOT, _setup_bpy  # noqa: E402  (the figure scripts share the bpy setup)

WALKS = {   # name: (target x, y in the catcher frame m, heading deg or None, camera direction)
    "walk_forward": ((0.0, -1.5), None, (1.0, 0.0, 0.15)),      # seen from its left side
    "walk_sidestep": ((-1.0, -0.08), None, (0.0, -1.0, 0.15)),  # seen from the front
    "walk_turn": ((0.0, -0.08), 90.0, (0.7, -1.0, 0.25)),
}


SIZE = (480, 540)   # px, one frame of a strip


def catcher_scene(bpy):
    """An empty file with the bundled catcher added from the panel; returns (context, armature)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    assert bpy.ops.catch_motion.add_catcher() == {'FINISHED'}
    arm = bpy.data.objects["Catcher"]
    context.view_layer.objects.active = arm
    return context, arm


def stage_strip(render, scene, arm, result, direction, *, rows=None, trail: bool = False):
    """Floor, lights, captions and an orthographic camera from ``direction`` framing the catcher over the
    result rows ``rows`` (None: all) at SIZE; returns the stage."""
    width, height = SIZE
    stage = render.setup_stage(scene, arm, result, resolution=SIZE, caption=True, trail=trail)
    render.frame_camera(stage.camera, render.framing_points(arm, result, rows), width / height,
                        direction=direction)
    view = stage.camera.data.ortho_scale
    stage.caption.data.size = 0.05 * view
    stage.caption.location = (-0.46 * view * width / height, 0.42 * view, -1.0)
    return stage


def strip(bpy, name: str, xy, heading, direction, out: Path) -> dict:
    render = importlib.import_module(f"{PKG}.addon.render")
    walking = importlib.import_module(f"{PKG}.sim_core.walking")
    context, arm = catcher_scene(bpy)
    target = context.scene.catch_motion.target
    target.location = (xy[0], xy[1], 0.0)
    target.rotation_euler = (0.0, 0.0, math.radians(heading or 0.0))
    context.view_layer.update()
    assert bpy.ops.catch_motion.walk_to_target(face_target=heading is not None) == {'FINISHED'}
    info = json.loads(arm.animation_data.action["catch_motion_result"])
    target.hide_render = True
    scene = context.scene
    result = walking.walk_to(xy, heading, fps=scene.render.fps)
    stage = stage_strip(render, scene, arm, result, direction)
    d = result.diagnostics
    end = scene.frame_start + len(result.times) - 1
    frames = [int(round(f)) for f in np.linspace(scene.frame_start, end, 5)]
    tmp = Path(tempfile.mkdtemp(prefix="catch_motion_walk_"))
    paths = render.render_frames(scene, frames, tmp, stage=stage,
                                 caption=lambda f: f"{(f - scene.frame_start) / scene.render.fps:.1f} s")
    png = render.strip_image(paths, out / f"{name}.png")
    return {"walk": name, "outcome": info["outcome"], "position_error_m": d["position_error"],
            "heading_error_deg": d["heading_error_deg"], "steps": d["steps"],
            "mean_stance_slip_m": d["mean_stance_slip"], "png": png}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out-dir", default=str(ROOT / "docs" / "img"))
    args = p.parse_args(argv)
    bpy = _setup_bpy()
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for name, (xy, heading, direction) in WALKS.items():
        print(json.dumps(strip(bpy, name, xy, heading, direction, out)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
