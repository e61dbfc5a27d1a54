"""The timing policy in Blender: the policy selector, a "Train Policy" operator and the "Timing Policy" sub-panel.

``scene.catch_motion_policy`` (CatchMotionPolicySettings) holds the phase schedule used by Generate (the
learned policy or the fixed thresholds), the policy file (empty = the bundled rigs/policies/default.npz)
and the training options. ``catch_motion.train_policy`` trains with sim_core.train: run from the UI it is
modal (one batch of episodes per timer tick, a progress bar in the panel and the status bar, Esc or the
Cancel button stops it and writes nothing); run from a script (``execute``) it trains in one go. When it
finishes it selects the new file. ``request.schedule_options(scene)`` gives the CatchConfig fields of the
selector, checked (a bad policy file raises ValueError naming it).

Own register()/unregister(); the add-on's register() calls them after the main panel (the sub-panel is a
child of CATCH_MOTION_PT_catch when that exists).
"""

from __future__ import annotations

import os
import tempfile

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

from .request import resolved_path
from .scene_setup import describe_error

PARENT_PANEL = "CATCH_MOTION_PT_catch"
SCHEDULE_ITEMS = (
    ('FIXED', "Fixed Thresholds", "Phase timing by the fixed thresholds of gains.toml (the default: it "
                                  "catches more throws than the bundled policy)"),
    ('POLICY', "Learned Policy", "Phase timing by a trained actor-critic policy (the bundled one arrives "
                                 "closer to just in time but catches fewer throws)"),
)
_RUNNING = {}       # scene name -> TrainingJob while a modal training runs
# File paths that may start with // (relative to the .blend file); Blender 4.x has no such option.
_BLEND_RELATIVE = {'PATH_SUPPORTS_BLEND_RELATIVE'} if bpy.app.version >= (5, 0, 0) else set()


def _default_schedule() -> str:
    from ..sim_core.config import CatchConfig
    return 'POLICY' if CatchConfig.schedule == "policy" else 'FIXED'


class CatchMotionPolicySettings(bpy.types.PropertyGroup):
    """The phase schedule of Generate and the options of Train Policy (``scene.catch_motion_policy``)."""

    schedule: EnumProperty(
        name="Timing", items=SCHEDULE_ITEMS, default=_default_schedule(),
        description="What decides when the catcher moves from one catching phase to the next")
    policy_path: StringProperty(
        name="Policy File", subtype='FILE_PATH', default="", options=_BLEND_RELATIVE,
        description="Trained policy (.npz); empty uses the bundled default policy")
    train_episodes: IntProperty(
        name="Episodes", default=600, min=1, soft_max=5000,
        description="Training throws (600 take about a minute)")
    train_seed: IntProperty(
        name="Seed", default=1, min=0,
        description="Suite seed of the training throws and of the exploration (same seed, same policy)")
    train_out: StringProperty(
        name="Save As", subtype='FILE_PATH', default="//catch_policy.npz", options=_BLEND_RELATIVE,
        description="Where Train Policy writes the policy (// is the .blend file's folder: save the file first)")
    train_progress: FloatProperty(name="Progress", default=0.0, min=0.0, max=1.0, subtype='FACTOR')
    train_status: StringProperty(name="Training", default="", description="Result of the last training")


def output_path(save_as: str) -> str:
    """The absolute path Train Policy writes for the Save As value ``save_as`` (``//`` is relative to the
    .blend file). Checked before training starts: ValueError in plain words when the path is empty, not a
    .npz, relative in an unsaved .blend, a folder, or in a folder that cannot be made or written to."""
    if not save_as.strip():
        raise ValueError("choose where to save the policy (Save As)")
    if save_as.startswith("//") and not bpy.data.filepath:
        raise ValueError(f"Save As '{save_as}' is relative to the .blend file, which is not saved yet: "
                         "save the .blend file first or choose an absolute path")
    out = resolved_path(save_as)
    if not out.endswith(".npz"):
        raise ValueError(f"the policy file {out} must end in .npz")
    if os.path.isdir(out):
        raise ValueError(f"Save As {out} is a folder; add a file name ending in .npz")
    folder = os.path.dirname(out)
    while not os.path.isdir(folder):
        if os.path.exists(folder):
            raise ValueError(f"cannot save the policy as {out}: {folder} is a file, not a folder; "
                             "choose another Save As")
        folder = os.path.dirname(folder)
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as e:
        raise ValueError(f"cannot save the policy in {folder} ({e.strerror or e}); choose a folder you can "
                         "write to in Save As") from None
    return out


class TrainingJob:
    """One training run stepped from outside: ``tick()`` runs one batch and returns False when done;
    ``cancel()`` stops without writing; ``finish()`` writes the policy file and returns its path.
    ``out``: the Save As value (see ``output_path``; ValueError before training if it cannot be written)."""

    def __init__(self, episodes: int, seed: int, out: str):
        from ..sim_core.train import Trainer
        self.out = output_path(out)          # checked before any training
        self.trainer = Trainer(episodes, seed, jobs=1)     # in Blender's process: no worker processes
        self.cancelled = False

    @property
    def fraction(self) -> float:
        return self.trainer.completed / max(self.trainer.total, 1)

    def tick(self) -> bool:
        """Run the next batch of episodes; False when all are done or the job was cancelled."""
        if self.cancelled:
            return False
        self.trainer.step()
        return not self.trainer.finished

    def status(self) -> str:
        t = self.trainer
        h = t.history[-50:]
        if not h:
            return "starting"
        arrived = sum(e["arrived"] for e in h) / len(h)
        text = f"{t.done}/{t.episodes} episodes, hands on time in {arrived:.0%} of the last {len(h)}"
        if t.calibration and t.done >= t.episodes:
            if t.finished:
                text += f"; switching quantile {t.quantile():g} (calibrated)"
            else:
                text += f"; calibrating {len(t.calibration_rewards)}/{len(t.calibration)}"
        return text

    def cancel(self) -> None:
        self.cancelled = True
        self.trainer.close()

    def finish(self) -> str:
        self.trainer.close()
        os.makedirs(os.path.dirname(self.out) or ".", exist_ok=True)
        return str(self.trainer.policy().save(self.out))


class CATCH_MOTION_OT_train_policy(bpy.types.Operator):
    """Train the timing policy (actor-critic over training throws) and select it; Esc cancels"""

    bl_idname = "catch_motion.train_policy"
    bl_label = "Train Policy"
    bl_options = {'REGISTER'}

    episodes: IntProperty(name="Episodes", default=0, min=0,
                          description="Training episodes (0 = the scene's setting)")

    _timer = None
    _job = None

    @classmethod
    def poll(cls, context):
        return context.scene.name not in _RUNNING

    def _start(self, context) -> TrainingJob | None:
        s = context.scene.catch_motion_policy
        try:
            return TrainingJob(self.episodes or s.train_episodes, s.train_seed, s.train_out)
        except ValueError as e:
            self.report({'ERROR'}, describe_error(e))
            return None

    def _done(self, context, job: TrainingJob) -> None:
        s = context.scene.catch_motion_policy
        path = job.finish()
        s.policy_path, s.schedule, s.train_progress = path, 'POLICY', 1.0
        s.train_status = f"Trained: {job.status()}; saved {os.path.basename(path)}"
        self.report({'INFO'}, s.train_status)

    def execute(self, context):
        job = self._start(context)
        if job is None:
            return {'CANCELLED'}
        wm = context.window_manager
        wm.progress_begin(0, 100)
        try:
            while job.tick():
                wm.progress_update(int(100 * job.fraction))
        finally:
            wm.progress_end()
        self._done(context, job)
        return {'FINISHED'}

    def invoke(self, context, event):
        job = self._start(context)
        if job is None:
            return {'CANCELLED'}
        self._job = job
        _RUNNING[context.scene.name] = job
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.05, window=context.window)
        wm.progress_begin(0, 100)
        wm.modal_handler_add(self)
        context.scene.catch_motion_policy.train_status = "Training: starting"
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        job, s = self._job, context.scene.catch_motion_policy
        if event.type == 'ESC' or job.cancelled:
            job.cancel()
            self._stop(context)
            s.train_status, s.train_progress = "Training cancelled; no file written", 0.0
            self.report({'WARNING'}, s.train_status)
            return {'CANCELLED'}
        if event.type != 'TIMER':
            return {'PASS_THROUGH'}
        more = job.tick()
        s.train_progress = job.fraction
        s.train_status = f"Training: {job.status()}"
        context.window_manager.progress_update(int(100 * job.fraction))
        for area in context.screen.areas if context.screen else ():
            area.tag_redraw()
        if more:
            return {'RUNNING_MODAL'}
        self._stop(context)
        self._done(context, job)
        return {'FINISHED'}

    def _stop(self, context) -> None:
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        _RUNNING.pop(context.scene.name, None)


class CATCH_MOTION_OT_cancel_training(bpy.types.Operator):
    """Stop the running policy training; nothing is written"""

    bl_idname = "catch_motion.cancel_training"
    bl_label = "Cancel Training"
    bl_options = {'REGISTER'}

    @classmethod
    def poll(cls, context):
        return context.scene.name in _RUNNING

    def execute(self, context):
        _RUNNING[context.scene.name].cancelled = True
        return {'FINISHED'}


class CATCH_MOTION_PT_policy(bpy.types.Panel):
    """Timing policy: which schedule Generate uses, and training a new policy."""

    bl_label = "Timing Policy"
    bl_idname = "CATCH_MOTION_PT_policy"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Catch"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        s = context.scene.catch_motion_policy
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(s, "schedule")
        if s.schedule == 'POLICY' and not s.policy_path:
            layout.label(text="The bundled policy catches fewer throws than Fixed Thresholds", icon='INFO')
        row = layout.row()
        row.enabled = s.schedule == 'POLICY'
        row.prop(s, "policy_path")
        box = layout.box()
        box.label(text="Train a Policy", icon='GRAPH')
        box.prop(s, "train_episodes")
        box.prop(s, "train_seed")
        box.prop(s, "train_out")
        if context.scene.name in _RUNNING:
            if hasattr(box, "progress"):
                box.progress(factor=s.train_progress, type='BAR', text=f"{s.train_progress:.0%}")
            box.operator("catch_motion.cancel_training", icon='CANCEL')
        else:
            box.operator("catch_motion.train_policy", icon='PLAY')
        if s.train_status:
            box.label(text=s.train_status)


CLASSES = (CatchMotionPolicySettings, CATCH_MOTION_OT_train_policy, CATCH_MOTION_OT_cancel_training,
           CATCH_MOTION_PT_policy)


def register():
    # A sub-panel of the main "Catch Motion" panel when that exists (register this after it).
    if hasattr(bpy.types, PARENT_PANEL):
        CATCH_MOTION_PT_policy.bl_parent_id = PARENT_PANEL
    elif "bl_parent_id" in CATCH_MOTION_PT_policy.__dict__:
        del CATCH_MOTION_PT_policy.bl_parent_id
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.catch_motion_policy = PointerProperty(type=CatchMotionPolicySettings)


def unregister():
    for job in list(_RUNNING.values()):
        job.cancel()
    _RUNNING.clear()
    if hasattr(bpy.types.Scene, "catch_motion_policy"):
        del bpy.types.Scene.catch_motion_policy
    for cls in reversed(CLASSES):
        if getattr(cls, "is_registered", False):
            bpy.utils.unregister_class(cls)
