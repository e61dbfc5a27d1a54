"""The bone map of a foreign rig, read from its Retarget settings (``object.catch_motion_retarget``).

``resolve`` gives the preset key, the bones (catcher body -> rig bone) and the preset's properties: the
edited mapping when it has rows, else the chosen preset (Auto detects it from the bone names);
``options_of`` gives the retarget options and the key tolerance. User presets (JSON) live in the
extension's user folder, ``presets/`` (``user_preset_dir``).
"""

from __future__ import annotations

import bpy

from ...sim_core.model import BODY_NAMES
from ..scene_setup import CatchInputError
from . import presets, solve

AUTO = 'AUTO'


def user_preset_dir() -> str:
    """The folder of the user's retarget presets: ``presets`` in the extension's user folder, or, when the
    add-on does not run as an extension, ``presets/catch_motion`` in Blender's user scripts folder."""
    package = __package__.split(".addon")[0]
    try:
        return bpy.utils.extension_path_user(package, path="presets", create=True)
    except (ValueError, AttributeError, KeyError):
        return bpy.utils.user_resource('SCRIPTS', path="presets/catch_motion", create=True)


def all_presets() -> dict:
    """Preset key -> Preset: the bundled presets and the user's."""
    return presets.available_presets(user_preset_dir())


def resolve(armature) -> tuple:
    """(preset key, bones body -> rig bone, properties) for ``armature``; CatchInputError lists the bones
    it lacks."""
    s = armature.catch_motion_retarget
    names = [b.name for b in armature.data.bones]
    available = all_presets()
    if len(s.bones):
        bones = {row.body: row.bone.strip() for row in s.bones}
        source = available.get(s.source_preset)
        key, label = "edited", "the edited mapping"
        props = source.properties if source else {}
        missing = [presets.bone_label(bones.get(b) or "(none)", b) for b in BODY_NAMES
                   if not bones.get(b) or bones[b] not in armature.data.bones]
    else:
        if s.preset == AUTO or s.preset not in available:
            m = presets.detect(names, available)
        else:
            m = presets.match(available[s.preset], names)
        key, label, props = m.preset.key, f"preset '{m.preset.name}'", m.preset.properties
        bones = m.bones
        missing = m.missing
    if missing:
        raise CatchInputError(f"Armature '{armature.name}' lacks the bones {', '.join(missing)} ({label}); "
                              "choose another preset or map the bones in Catch > Retarget")
    return key, bones, props


def options_of(armature) -> tuple:
    """(solve.RetargetOptions, key tolerance) from the rig's Retarget settings."""
    s = armature.catch_motion_retarget
    opts = solve.RetargetOptions(pin_feet=s.pin_feet, hand_to_ball=s.hand_to_ball)
    return opts, (s.key_tolerance if s.reduce_keys else 0.0)
