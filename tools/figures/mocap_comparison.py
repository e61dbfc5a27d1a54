"""Make the figures of docs/mocap_comparison.md: the metric table of both reference clips and the
side-by-side picture (Workbench render with the bpy module).

    .venv/bin/python tools/figures/mocap_comparison.py            # prints the JSON of each run and the table

It runs the same ``compare`` function as the command line (``addon/mocap/cli.py``) and, for the
picture, the same scene functions as the panel's operators.
"""

from __future__ import annotations

import importlib
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import bpy_bootstrap  # noqa: E402  (tools/bpy_bootstrap.py)

ROOT = Path(bpy_bootstrap.REPO_ROOT)
DATA = ROOT / "tests" / "data" / "mocap"
IMG = ROOT / "docs" / "img"
PKG = bpy_bootstrap.ADDON_MODULE

RUNS = {
    "SkillMimic 013 (ball track, throw fitted and reproduced)":
        ["--mocap", str(DATA / "skillmimic_catch_013.bvh"), "--ball", str(DATA / "skillmimic_catch_013_ball.csv"),
         "--reproduce", "--json"],
    "CMU 141_11 (no ball: throw aimed at the detected catch point, scaled by height)":
        ["--mocap", str(DATA / "cmu_141_11_throw_catch_60fps.bvh"), "--reproduce", "--flight-time", "1.0",
         "--ball-mass", "0.3", "--ball-radius", "0.09", "--scale-by-height", "--json"],
}


def table(results: dict) -> str:
    """Markdown table: one column per clip."""
    rows = [
        ("catch found by", lambda d: d["mocap_catch_method"]),
        ("mocap catch time (s, clip clock)", lambda d: d["mocap_catch_time"]),
        ("throw fit residual RMS (m)", lambda d: d.get("fit_residual_m")),
        ("simulated outcome", lambda d: d.get("outcome")),
        ("catch-time difference sim - mocap (s)", lambda d: d.get("catch_time_diff")),
        ("MPJPE over the take (cm)", lambda d: d.get("mpjpe_cm")),
        ("MPJPE at the catch (cm)", lambda d: d.get("mpjpe_at_catch_cm")),
        ("hand speed at catch, sim / mocap (m/s)", lambda d: _pair(d, "hand_speed_at_catch")),
        ("peak hand speed 0.5 s before, sim / mocap (m/s)", lambda d: _pair(d, "peak_hand_speed")),
        ("hand height at catch, sim / mocap (m)", lambda d: _pair(d, "hand_height_at_catch")),
        ("give: hand travel, sim / mocap (m)", lambda d: _pair(d, "give_m")),
        ("give: time, sim / mocap (s)", lambda d: _pair(d, "give_s")),
        ("frames compared", lambda d: d.get("frames_compared")),
    ]
    names = list(results)
    out = ["| figure | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for label, get in rows:
        cells = []
        for n in names:
            try:
                v = get(results[n])
            except (KeyError, TypeError):
                v = None
            cells.append("-" if v is None else str(v))
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def _pair(d, key):
    v = d.get(key) or {}
    fmt = lambda x: "-" if x is None else f"{x:.2f}"  # noqa: E731
    return f"{fmt(v.get('sim'))} / {fmt(v.get('mocap'))}"


def render_side_by_side(bpy, path: Path) -> dict:
    """Bake the reproduced SkillMimic take, import the mocap beside it with its ball, render the catch
    frame and a frame before it with Workbench into one picture. Returns the comparison summary."""
    cli = importlib.import_module(PKG + ".addon.mocap.cli")
    scene_mod = importlib.import_module(PKG + ".addon.mocap.scene")
    bonemap = importlib.import_module(PKG + ".addon.mocap.bonemap")
    setup = importlib.import_module(PKG + ".addon.scene_setup")
    bake = importlib.import_module(PKG + ".addon.bake")

    bvh, ball = DATA / "skillmimic_catch_013.bvh", DATA / "skillmimic_catch_013_ball.csv"
    take_file = Path(tempfile.mkdtemp()) / "take.npz"
    cli.run_compare(mocap=bvh, ball=ball, reproduce=True, save_take=take_file)
    result = importlib.import_module(PKG + ".sim_core.result").EpisodeResult.load(take_file)

    bpy.ops.wm.read_homefile(use_empty=True)
    ctx = bpy.context
    sc = ctx.scene
    sc.render.fps = int(result.fps)
    arm = setup.add_catcher(ctx).armature
    take = bake.bake_take(arm, result, scene=sc, frame_start=1)
    mocap = scene_mod.import_mocap(ctx, bvh, bone_map=bonemap.available_maps()["smpl"], placement="BESIDE",
                                   offset=1.4, take=arm, ball_csv=str(ball))
    scene_mod.add_stick_figure(mocap, bones=set(bonemap.available_maps()["smpl"].bones.values()) | {
        "Spine", "Spine2", "Chest", "Head", "L_Thorax", "R_Thorax", "L_Toe", "R_Toe"})
    scene_mod.add_ball_track(ctx, mocap, ball, radius=0.12)
    for o in sc.objects:          # helpers of the catcher setup stay out of the picture
        if o.type == 'EMPTY':
            o.hide_render = True
    cmp, _ = scene_mod.compare_in_scene(ctx, mocap, arm)

    bpy.ops.mesh.primitive_plane_add(size=12, location=(0, 0, 0))
    floor = ctx.object
    mat = bpy.data.materials.new("Floor")
    mat.diffuse_color = (0.82, 0.84, 0.8, 1.0)
    floor.data.materials.append(mat)
    cam_data = bpy.data.cameras.new("Camera")
    cam_data.lens = 40
    cam = bpy.data.objects.new("Camera", cam_data)
    sc.collection.objects.link(cam)
    sc.camera = cam
    target = bpy.data.objects.new("Look", None)
    sc.collection.objects.link(target)
    target.location = (-0.7, 0.0, 0.95)
    cam.location = (1.6, -5.2, 1.7)
    con = cam.constraints.new('TRACK_TO')
    con.target = target
    r = sc.render
    r.engine = 'BLENDER_WORKBENCH'
    r.resolution_x, r.resolution_y, r.resolution_percentage = 960, 720, 100
    sc.display.shading.light = 'STUDIO'
    sc.display.shading.color_type = 'MATERIAL'
    sc.display.shading.show_shadows = True
    sc.display.shading.show_cavity = True
    r.image_settings.file_format = 'PNG'

    import numpy as np
    catch = take.catch_frame
    frames = [catch - 6, catch, catch + 6]
    tiles = []
    for f in frames:
        sc.frame_set(f)
        tile = Path(tempfile.mkdtemp()) / f"f{f}.png"
        r.filepath = str(tile)
        bpy.ops.render.render(write_still=True)
        img = bpy.data.images.load(str(tile))
        px = np.array(img.pixels[:], dtype=np.float32).reshape(img.size[1], img.size[0], 4)
        tiles.append(px[:, 160:-160])          # trim the empty sides
        bpy.data.images.remove(img)
    strip = np.concatenate(tiles, axis=1)
    out = bpy.data.images.new("side_by_side", strip.shape[1], strip.shape[0], alpha=True)
    out.pixels.foreach_set(strip.ravel())
    out.filepath_raw = str(path)
    out.file_format = 'PNG'
    out.save()
    return {"frames": frames, "catch_frame": catch, "scene_mpjpe_cm": cmp.summary()["mpjpe_cm"]}


def main() -> int:
    bpy = bpy_bootstrap.start()
    cli = importlib.import_module(PKG + ".addon.mocap.cli")
    results = {}
    for name, argv in RUNS.items():
        print(f"$ compare {' '.join(Path(a).name if '/' in a else a for a in argv)}", file=sys.stderr)
        results[name] = cli.run_compare(**cli.options(argv))
        print(json.dumps(results[name]))
    print(table(results))
    IMG.mkdir(parents=True, exist_ok=True)
    print(json.dumps(render_side_by_side(bpy, IMG / "mocap_side_by_side.png")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
