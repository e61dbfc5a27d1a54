"""Rendering a take with Blender's own renderer: a stage (floor, world, light), a camera that frames the
catcher and the ball, frames or a video, and the "strip" picture of a few frames side by side.

Used by the command line (``cli.py``: ``demo``, ``batch --render``); it only adds objects, it never
changes the take. Positions are in the catcher frame (the armature's local space); the stage is built
around the armature's world matrix, so a moved catcher is framed too.

Workbench is the default engine (fast and headless-safe: about 1 s a frame at small sizes); ``EEVEE``
(through software EGL, slow headless) and ``CYCLES`` (CPU) are on request. Materials made by the add-on
carry only a viewport colour; for EEVEE/Cycles it is copied into the node tree's base colour.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import bmesh
import bpy
import numpy as np
from mathutils import Matrix, Vector

from .scene_setup import fill_mesh, material

ENGINES = {"WORKBENCH": "BLENDER_WORKBENCH", "EEVEE": None, "CYCLES": "CYCLES"}
STAGE_TAG = "catch_motion_stage"
CAMERA_NAME = "Catch Camera"
FLOOR_NAME = "Catch Floor"
SUN_NAME = "Catch Sun"
CAPTION_NAME = "Catch Caption"
# Camera direction from the subject, catcher frame: from the catcher's right (-X), a little in front
# (-Y, where the ball comes from) and above, so the ball flies across the picture from left to right.
VIEW_DIRECTION = (-1.0, -0.75, 0.16)
BALL_SPAN = 2.5      # m: ball positions farther than this (horizontally) from the pelvis are not framed
MARGIN = 1.1         # framing margin
FLOOR_RADIUS = 5.0   # m, the floor disc around the catcher
TRAIL_NAME = "Catch Ball Trail"


def engine_id(name: str) -> str:
    """Blender's engine identifier for WORKBENCH, EEVEE or CYCLES (EEVEE's id changed in 4.2/5.0)."""
    key = name.upper()
    if key not in ENGINES:
        raise ValueError(f"engine {name!r} must be one of {', '.join(ENGINES)}")
    if key == "EEVEE":                     # 4.2-4.4: BLENDER_EEVEE_NEXT; 5.0: BLENDER_EEVEE again
        r = bpy.context.scene.render
        old = r.engine
        for candidate in ("BLENDER_EEVEE_NEXT", "BLENDER_EEVEE"):
            try:
                r.engine = candidate
            except TypeError:
                continue
            r.engine = old
            return candidate
        raise ValueError("this Blender has no EEVEE engine")
    return ENGINES[key]


@dataclass
class Stage:
    camera: bpy.types.Object
    floor: bpy.types.Object
    caption: bpy.types.Object | None


def _tag(obj, scene) -> bpy.types.Object:
    obj[STAGE_TAG] = True
    scene.collection.objects.link(obj)
    return obj


def framing_points(armature, result, frames=None, span: float = BALL_SPAN) -> np.ndarray:
    """(n, 3) world points the camera must see: every body over the take (or over result ``frames``),
    padded by the limbs' thickness, the floor under the feet, and the ball while it is within
    ``span`` m of the pelvis."""
    sel = slice(None) if frames is None else np.asarray(frames, int)
    body = np.asarray(result.body_pos, float)[sel].reshape(-1, 3)
    pad = np.array([[dx, dy, dz] for dx in (-0.15, 0.15) for dy in (-0.15, 0.15) for dz in (-0.12, 0.12)])
    pts = (body[:, None, :] + pad[None]).reshape(-1, 3)
    floor = body.copy()
    floor[:, 2] = 0.0
    ball = np.asarray(result.ball_pos, float)[sel]
    pelvis = np.asarray(result.body_pos, float)[sel, 0]
    near = np.hypot(*(ball - pelvis)[:, :2].T) <= span
    pts = np.vstack([pts, floor, ball[near]])
    m = np.array(armature.matrix_world, dtype=float)
    return pts @ m[:3, :3].T + m[:3, 3]


def frame_camera(camera, points: np.ndarray, aspect: float, direction=VIEW_DIRECTION, rotation=None) -> None:
    """Aim orthographic ``camera`` along -``direction`` (world) so that ``points`` (n, 3) fill the view.

    aspect: width / height of the picture. rotation: a 3x3 world rotation applied to ``direction``
    (the armature's), or None.
    """
    d = np.asarray(direction, float)
    if rotation is not None:
        d = np.asarray(rotation, float) @ d
    d /= np.linalg.norm(d)
    up0 = np.array([0.0, 0.0, 1.0])
    right = np.cross(-d, up0)
    right /= np.linalg.norm(right)
    up = np.cross(right, -d)
    u, v, w = points @ right, points @ up, points @ d
    cu, cv = (u.min() + u.max()) / 2, (v.min() + v.max()) / 2
    width, height = (u.max() - u.min()) * MARGIN, (v.max() - v.min()) * MARGIN
    centre = cu * right + cv * up + (w.max() + 10.0) * d
    rot = np.column_stack([right, up, d])        # camera looks along its -Z = -d
    camera.matrix_world = Matrix.Translation(Vector(centre)) @ Matrix(rot.tolist()).to_4x4()
    cam = camera.data
    cam.type = 'ORTHO'
    cam.sensor_fit = 'AUTO'
    # With sensor fit AUTO the ortho scale spans the picture's longer side.
    scale = max(width, height * aspect) if aspect >= 1.0 else max(height, width / aspect)
    cam.ortho_scale = float(max(scale, 0.5))
    cam.clip_start = 0.1
    cam.clip_end = float(w.max() - w.min() + 30.0)


def _copy_colours_to_nodes() -> None:
    """For EEVEE/Cycles: each material's viewport colour becomes its Principled BSDF base colour."""
    for mat in bpy.data.materials:
        if mat.node_tree is None:
            if hasattr(mat, "use_nodes"):
                mat.use_nodes = True
            if mat.node_tree is None:
                continue
        for node in mat.node_tree.nodes:
            if node.type == 'BSDF_PRINCIPLED':
                node.inputs["Base Color"].default_value = tuple(mat.diffuse_color)


def ball_trail(scene, armature, result, *, end_frame: int | None = None) -> bpy.types.Object:
    """A thin curve along the simulated ball track from release to result frame ``end_frame`` (default:
    the catch, or the whole take), parented to the armature."""
    pts = np.asarray(result.ball_pos, float)
    end = len(pts) if end_frame is None else int(end_frame) + 1
    pts = pts[:max(end, 2)]
    curve = bpy.data.curves.new(TRAIL_NAME, 'CURVE')
    curve.dimensions = '3D'
    curve.bevel_depth = 0.006
    spline = curve.splines.new('POLY')
    spline.points.add(len(pts) - 1)
    co = np.ones((len(pts), 4))
    co[:, :3] = pts
    spline.points.foreach_set("co", co.ravel())
    curve.materials.append(material("Catch Ball Trail", (1.0, 0.55, 0.1, 1.0)))
    obj = _tag(bpy.data.objects.new(TRAIL_NAME, curve), scene)
    obj.parent = armature
    return obj


def setup_stage(scene, armature, result, *, engine: str = "WORKBENCH", resolution=(960, 540),
                caption: bool = False, samples: int = 16, frames=None, trail: bool = True,
                span: float = BALL_SPAN) -> Stage:
    """Floor, world, light, render settings and a camera framing ``result`` baked on ``armature``.

    Replaces an earlier stage of this scene. resolution: (width, height) px. caption: add a text
    object in the camera's view (``set_caption`` fills it per frame). frames: result frames to frame
    (default: all). trail: draw the ball's track up to the catch.
    """
    remove_stage(scene)
    width, height = int(resolution[0]), int(resolution[1])
    r = scene.render
    r.engine = engine_id(engine)
    r.resolution_x, r.resolution_y, r.resolution_percentage = width, height, 100
    r.film_transparent = False
    if r.engine == "BLENDER_WORKBENCH":
        shading = scene.display.shading
        shading.light = 'STUDIO'
        try:
            shading.studio_light = 'outdoor.sl'        # lights the floor from above (bundled with Blender)
        except TypeError:
            pass
        shading.color_type = 'MATERIAL'
        shading.show_shadows = True
        shading.shadow_intensity = 0.3
        shading.show_cavity = False
        scene.display.render_aa = '8'
    elif r.engine == "CYCLES":
        scene.cycles.samples = samples
        scene.cycles.device = 'CPU'
    else:
        if hasattr(scene, "eevee") and hasattr(scene.eevee, "taa_render_samples"):
            scene.eevee.taa_render_samples = samples
    world = scene.world or bpy.data.worlds.new("Catch World")
    scene.world = world
    world.color = (0.80, 0.84, 0.90)
    scene.view_settings.view_transform = 'Standard'
    scene.view_settings.look = 'None' 
    if r.engine != "BLENDER_WORKBENCH":
        _copy_colours_to_nodes()
        if world.node_tree is None and hasattr(world, "use_nodes"):
            world.use_nodes = True
        bg = world.node_tree.nodes.get("Background") if world.node_tree else None
        if bg is not None:
            bg.inputs["Color"].default_value = (*world.color, 1.0)
            bg.inputs["Strength"].default_value = 0.6
        sun = _tag(bpy.data.objects.new(SUN_NAME, bpy.data.lights.new(SUN_NAME, 'SUN')), scene)
        sun.data.energy = 2.0
        sun.rotation_euler = (math.radians(40), 0.0, math.radians(-60))

    mesh = bpy.data.meshes.new(FLOOR_NAME)
    bm = bmesh.new()
    bmesh.ops.create_circle(bm, cap_ends=True, segments=64, radius=FLOOR_RADIUS)
    fill_mesh(mesh, bm, material("Catch Floor", (0.8, 0.8, 0.78, 1.0)))
    floor = _tag(bpy.data.objects.new(FLOOR_NAME, mesh), scene)
    floor.matrix_world = armature.matrix_world.copy()
    floor.location.z = armature.matrix_world.translation.z

    camera = _tag(bpy.data.objects.new(CAMERA_NAME, bpy.data.cameras.new(CAMERA_NAME)), scene)
    scene.camera = camera
    rot = np.array(armature.matrix_world.to_3x3().normalized(), dtype=float)
    frame_camera(camera, framing_points(armature, result, frames, span), width / height, rotation=rot)
    if trail:
        from .keys import catch_frame_index
        ball_trail(scene, armature, result, end_frame=catch_frame_index(result))


    text = None
    if caption:
        curve = bpy.data.curves.new(CAPTION_NAME, 'FONT')
        curve.body = ""
        curve.materials.append(material("Catch Caption", (0.05, 0.05, 0.08, 1.0)))
        text = _tag(bpy.data.objects.new(CAPTION_NAME, curve), scene)
        scale = camera.data.ortho_scale
        view_h = scale * min(1.0, height / width)
        view_w = scale * min(1.0, width / height)
        curve.size = 0.055 * view_h
        text.parent = camera
        text.location = (-0.46 * view_w, 0.5 * view_h - 0.08 * view_h, -1.0)
    return Stage(camera, floor, text)


def remove_stage(scene) -> None:
    """Delete the objects an earlier ``setup_stage`` made in ``scene``."""
    for obj in [o for o in scene.objects if STAGE_TAG in o]:
        data = obj.data
        bpy.data.objects.remove(obj)
        if data is not None and data.users == 0:
            for kind, coll in ((bpy.types.Mesh, bpy.data.meshes), (bpy.types.Camera, bpy.data.cameras),
                               (bpy.types.Light, bpy.data.lights), (bpy.types.Curve, bpy.data.curves)):
                if isinstance(data, kind):
                    coll.remove(data)
                    break


def set_caption(stage: Stage, text: str) -> None:
    if stage.caption is not None:
        stage.caption.data.body = text


def render_frames(scene, frames, directory, *, prefix: str = "frame_", caption=None, stage=None) -> list[str]:
    """Render scene ``frames`` (ints) as PNG files ``directory/<prefix><frame:04d>.png``; returns the paths.

    caption: optional callable frame -> text shown by the stage's caption object.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    r = scene.render
    if hasattr(r.image_settings, "media_type"):
        r.image_settings.media_type = 'IMAGE'
    r.image_settings.file_format = 'PNG'
    r.image_settings.color_mode = 'RGB'
    paths = []
    for f in frames:
        scene.frame_set(int(f))
        if caption is not None and stage is not None:
            set_caption(stage, caption(int(f)))
        path = directory / f"{prefix}{int(f):04d}.png"
        r.filepath = str(path)
        bpy.ops.render.render(write_still=True, scene=scene.name)
        paths.append(str(path))
    return paths


def render_video(scene, path, *, frame_step: int = 1) -> str:
    """Render the scene's frame range as an MPEG-4 (H.264) video at ``path``; returns the path."""
    r = scene.render
    if hasattr(r.image_settings, "media_type"):          # Blender 5.0+: video is a media type of its own
        r.image_settings.media_type = 'VIDEO'
    r.image_settings.file_format = 'FFMPEG'
    r.ffmpeg.format = 'MPEG4'
    r.ffmpeg.codec = 'H264'
    r.ffmpeg.constant_rate_factor = 'MEDIUM'
    r.filepath = str(path)
    old_step = scene.frame_step
    scene.frame_step = max(1, int(frame_step))
    try:
        bpy.ops.render.render(animation=True, scene=scene.name)
    finally:
        scene.frame_step = old_step
    # Blender appends the frame range to the name unless the path has an extension it recognises.
    return str(path)


def strip_image(paths: list[str], out_path, *, gap: int = 6, background=(1.0, 1.0, 1.0)) -> str:
    """Put the PNG files ``paths`` side by side (``gap`` px apart) into one PNG at ``out_path``."""
    images = []
    for p in paths:
        img = bpy.data.images.load(str(p), check_existing=False)
        w, h = img.size
        px = np.empty(w * h * 4, dtype=np.float32)
        img.pixels.foreach_get(px)
        images.append(px.reshape(h, w, 4))
        bpy.data.images.remove(img)
    h = max(i.shape[0] for i in images)
    w = sum(i.shape[1] for i in images) + gap * (len(images) - 1)
    canvas = np.ones((h, w, 4), dtype=np.float32)
    canvas[..., :3] = background
    x = 0
    for i in images:
        canvas[h - i.shape[0]:, x:x + i.shape[1]] = i
        x += i.shape[1] + gap
    return save_png(canvas, out_path, name="Catch Strip")


def save_png(pixels: np.ndarray, out_path, *, name: str = "Catch Image") -> str:
    """Write ``pixels`` (h, w, 4) float RGBA, bottom row first (Blender's order) as a PNG file."""
    h, w = pixels.shape[:2]
    img = bpy.data.images.new(name, width=w, height=h, alpha=False)
    try:
        img.pixels.foreach_set(np.ascontiguousarray(pixels, dtype=np.float32).ravel())
        img.filepath_raw = str(out_path)
        img.file_format = 'PNG'
        img.save()
    finally:
        bpy.data.images.remove(img)
    return str(out_path)
