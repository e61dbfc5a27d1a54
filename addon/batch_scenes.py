"""The Blender side of a batch take: a file with the bundled catcher, the throw objects aimed and the
panel settings set as the job says, the result baked, the stage (floor, camera) set, rendered and saved."""

from __future__ import annotations

import hashlib
import shutil
import tempfile
from pathlib import Path

import bpy
import numpy as np

from . import bake, keys, render, scene_setup
from .batch_jobs import RenderOptions, TakeJob


def fresh_file() -> None:
    """An empty file from the factory startup (no user startup file), keeping preferences and add-ons."""
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)


def _aim_target(job: TakeJob, result) -> tuple:
    """Where the scene's target empty goes: the aim's arrival, else the ball where it crosses Y = 0."""
    if job.arrival is not None:
        return tuple(job.arrival)
    t = job.throw.time_at_plane(0.0)
    return tuple(job.throw.position(t if np.isfinite(t) else 1.0))


class CatcherTemplate:
    """A file holding just the bundled catcher (built once with ``add_catcher``), reopened for every take:
    building the mannequin costs about 0.3 s, reopening the file a few milliseconds."""

    def __init__(self):
        self.folder = Path(tempfile.mkdtemp(prefix="catch_motion_template_"))   # private: shards may share out
        self.path = self.folder / "catcher.blend"
        self.ready = False

    def prepare(self) -> None:
        """Build and save the template (once)."""
        if not self.ready:
            fresh_file()
            scene_setup.add_catcher(bpy.context, location=(0.0, 0.0, 0.0))
            bpy.ops.wm.save_as_mainfile(filepath=str(self.path), copy=True, check_existing=False)
            self.ready = True

    def open(self, context) -> "scene_setup.CatcherObjects":
        """A file with only the catcher, its thrower and target; returns them (the armature is active)."""
        self.prepare()
        bpy.ops.wm.open_mainfile(filepath=str(self.path), load_ui=False)
        context = bpy.context
        settings = context.scene.catch_motion
        arm = context.view_layer.objects.active
        return scene_setup.CatcherObjects(arm, bpy.data.objects[f"{arm.name} Mannequin"], settings.thrower,
                                          settings.target)

    def remove(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)


def build_take(context, job: TakeJob, result, *, fps: int, take_name: str | None = None, objs=None):
    """In ``context.scene``: the catcher (``objs``, or a new one from ``add_catcher``) with its
    thrower/target aimed as ``job``, the panel settings of the job, and ``result`` baked.
    Returns (armature, keys.Take)."""
    scene = context.scene
    scene.render.fps, scene.render.fps_base = int(fps), 1.0
    scene.frame_start = 1
    if objs is None:
        objs = scene_setup.add_catcher(context, location=(0.0, 0.0, 0.0))
    objs.thrower.location = job.throw.release
    objs.target.location = _aim_target(job, result)
    settings = scene.catch_motion
    if job.flight_time is not None:
        settings.flight_time = job.flight_time
    settings.ball_mass, settings.ball_radius = job.throw.ball.mass, job.throw.ball.radius
    settings.strategy = job.strategy.upper()
    settings.seed = int(job.seed) if 0 <= job.seed < 2**31 else 0
    take = bake.bake_take(objs.armature, result, scene=scene, name=take_name or f"{keys.TAKE_PREFIX}.{job.name}")
    from .operators import take_summary
    settings.last_result = take_summary(take, result)
    return objs.armature, take


def key_hash(*actions) -> str:
    """SHA-1 of every key (frame, value) of ``actions`` with its data path: equal takes, equal hashes."""
    h = hashlib.sha1()
    for action in actions:
        for fc in sorted(keys.action_fcurves(action), key=lambda c: (c.data_path, c.array_index)):
            co = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
            fc.keyframe_points.foreach_get("co", co)
            h.update(f"{fc.data_path}[{fc.array_index}]".encode())
            h.update(co.tobytes())
    return h.hexdigest()


def stage_take(scene, armature, result, opts: RenderOptions | None) -> None:
    """Floor, camera framing the catcher and the ball, render settings (defaults without --render)."""
    opts = opts or RenderOptions()
    render.setup_stage(scene, armature, result, engine=opts.engine, resolution=opts.resolution,
                       samples=opts.samples)


def render_take(scene, armature, take, result, frames_dir: Path, video_path: Path, opts: RenderOptions) -> list[str]:
    """Render one take whose stage is set (``stage_take``): PNG frames or a video. Returns the files."""
    if opts.video:
        video_path.parent.mkdir(parents=True, exist_ok=True)
        return [render.render_video(scene, video_path, frame_step=opts.frame_step)]
    frames = range(take.frame_start, take.frame_end + 1, max(1, opts.frame_step))
    return render.render_frames(scene, frames, frames_dir)


def save_blend(path: Path) -> None:
    """Save the open file as ``path`` (replacing it without a .blend1 backup)."""
    path = Path(path)
    if path.exists():
        path.unlink()
    bpy.ops.wm.save_as_mainfile(filepath=str(path), check_existing=False)


class scene_context:
    """Make ``scene`` the window's scene (or override the context) while building it."""

    def __init__(self, scene):
        self.scene = scene
        self.override = None

    def __enter__(self):
        win = bpy.context.window
        if win is not None:
            win.scene = self.scene
            return bpy.context
        self.override = bpy.context.temp_override(scene=self.scene, view_layer=self.scene.view_layers[0],
                                                  collection=self.scene.collection)
        self.override.__enter__()
        return bpy.context

    def __exit__(self, *exc):
        if self.override is not None:
            self.override.__exit__(*exc)
        return False

