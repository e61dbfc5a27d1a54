"""Retargeting presets: which bone of a rig carries each simulated body. No bpy here.

A preset is a bone map file of the mocap maps' form (``rigs/bonemaps/README.md``):
``{"name": ..., "bones": {body: rig_bone}}`` with all 15 bodies, plus optional keys read only here:

- ``priority`` (int): breaks ties when two presets cover a rig equally (the Rigify FK preset wins over the
  Rigify deform preset on a generated rig, whose deform bones follow the controls through constraints);
- ``properties``: ``{pose_bone: {custom_property: value}}`` set and keyed (constant) in every take, e.g.
  Rigify's ``IK_FK`` = 1.0 so the limbs follow their FK controls;
- ``description``.

Bundled presets are the JSON files of ``rigs/bonemaps`` (bundled rig, Rigify FK and deform, Mixamo, CMU,
SMPL); the user's presets are JSON files in a folder given by the caller (the extension's user folder).
Bone names match exactly, or, for names with a namespace such as ``mixamorig:Hips``, by the part after
the colon (``mixamorig1:Hips``, ``Hips``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from ...sim_core.model import BODY_NAMES
from ..mocap import bonemap

BUNDLED = bonemap.BUNDLED
USER_PREFIX = "user:"


@dataclass(frozen=True)
class Preset:
    """key: "rigify_fk", "user:<stem>", ...; bones: body -> rig bone name as written in the file."""

    key: str
    name: str
    bones: dict
    priority: int = 0
    properties: dict = field(default_factory=dict)
    description: str = ""
    path: str = ""


@dataclass(frozen=True)
class Match:
    """A preset applied to one rig: bones body -> the rig's actual bone name (None if absent)."""

    preset: Preset
    bones: dict

    @property
    def missing(self) -> list:
        """The bones the rig lacks, as "bone (body)" (just "bone" where it is named as the body)."""
        return [bone_label(self.preset.bones[b], b) for b in BODY_NAMES if self.bones.get(b) is None]

    @property
    def found(self) -> int:
        return sum(self.bones.get(b) is not None for b in BODY_NAMES)

    @property
    def complete(self) -> bool:
        return self.found == len(BODY_NAMES)


def bone_label(bone: str, body: str) -> str:
    return bone if bone == body else f"{bone} ({body})"


def preset_from_data(data, *, key: str, where: str) -> Preset:
    """A Preset from parsed JSON (ValueError naming ``where`` and what is wrong)."""
    m = bonemap.check_map(data, where)
    props = data.get("properties") or {}
    if not isinstance(props, dict) or not all(isinstance(v, dict) for v in props.values()):
        raise ValueError(f"{where}: 'properties' must map pose bone names to {{property: value}}")
    try:
        priority = int(data.get("priority", 0))
    except (TypeError, ValueError) as e:
        raise ValueError(f"{where}: 'priority' must be an integer") from e
    return Preset(key=key, name=m.name, bones=dict(m.bones), priority=priority, properties=props,
                  description=str(data.get("description", "")), path=str(where))


def load_preset(path, key: str | None = None) -> Preset:
    path = Path(path)
    return preset_from_data(bonemap.read_json(path, "preset"), key=key or path.stem, where=str(path))


def available_presets(user_dir=None) -> dict:
    """{key: Preset}: the bundled files (keys = file stems), then the user's (keys "user:<stem>");
    unreadable user files are skipped."""
    presets = {p.stem: load_preset(p) for p in sorted(BUNDLED.glob("*.json"))}
    if user_dir and Path(user_dir).is_dir():
        for p in sorted(Path(user_dir).glob("*.json")):
            try:
                presets[USER_PREFIX + p.stem] = load_preset(p, USER_PREFIX + p.stem)
            except ValueError:
                continue
    return presets


def _base(name: str) -> str:
    return name.rsplit(":", 1)[-1]


def match(preset: Preset, bone_names) -> Match:
    """Apply ``preset`` to a rig with ``bone_names``: the actual bone for each body (or None)."""
    names = list(bone_names)
    exact = set(names)
    by_base = {}
    for n in names:
        by_base.setdefault(_base(n), n)
    bones = {}
    for body in BODY_NAMES:
        want = preset.bones[body]
        if want in exact:
            bones[body] = want
        elif ":" in want and _base(want) in by_base:
            bones[body] = by_base[_base(want)]
        else:
            bones[body] = None
    return Match(preset, bones)


def detect(bone_names, presets: dict) -> Match:
    """The preset covering most of ``bone_names``; ties go to the higher priority, then to bundled presets
    before the user's (in file order)."""
    if not presets:
        raise ValueError("no retargeting presets are available")
    names = list(bone_names)
    ranked = sorted(presets.values(), key=lambda p: (-match(p, names).found, -p.priority,
                                                      p.key.startswith(USER_PREFIX)))
    return match(ranked[0], names)


def save_user_preset(name: str, bones: dict, user_dir, *, properties=None) -> Path:
    """Write a user preset ``<user_dir>/<name>.json`` (checked first); returns its path."""
    data = {"name": name, "bones": {b: bones.get(b, "") for b in BODY_NAMES}}
    if properties:
        data["properties"] = properties
    preset_from_data(data, key=USER_PREFIX + name, where=f"preset '{name}'")
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in name).strip("_") or "preset"
    path = Path(user_dir) / f"{safe}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return path
