"""Joint correspondence maps (rig bone -> mocap joint) as JSON data: bundled, guessed, user presets.

A map file is ``{"name": "...", "bones": {"pelvis": "Hips", ...}}`` with the rig's 15 bone names as keys
(see ``rigs/bonemaps/README.md``). No bpy here; the user-preset folder is passed in by the caller.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from .metrics import BODY_NAMES

BUNDLED = Path(__file__).resolve().parents[2] / "rigs" / "bonemaps"


@dataclass(frozen=True)
class BoneMap:
    """name: shown in the panel; bones: dict rig bone -> source joint; path: the file it came from."""

    name: str
    bones: dict
    path: str = ""

    def sources(self, bodies=BODY_NAMES) -> list:
        """Source joint names in the order of ``bodies``."""
        return [self.bones[b] for b in bodies]

    def to_json(self) -> str:
        return json.dumps({"name": self.name, "bones": dict(self.bones)}, indent=2) + "\n"


def check_map(data, where: str = "bone map") -> BoneMap:
    """A BoneMap from parsed JSON, or ValueError naming what is missing or wrong."""
    if not isinstance(data, dict) or not isinstance(data.get("bones"), dict):
        raise ValueError(f"{where} must be a JSON object {{\"name\": ..., \"bones\": {{rig_bone: source_joint}}}}")
    bones = data["bones"]
    missing = [b for b in BODY_NAMES if not isinstance(bones.get(b), str) or not bones[b].strip()]
    if missing:
        raise ValueError(f"{where} maps no source joint for {', '.join(missing)}")
    unknown = sorted(set(bones) - set(BODY_NAMES))
    if unknown:
        raise ValueError(f"{where} has keys that are not bones of the rig: {', '.join(unknown)}")
    return BoneMap(str(data.get("name") or Path(where).stem), {b: bones[b].strip() for b in BODY_NAMES}, where)


def read_json(path: Path, what: str):
    """The JSON content of ``path``; ValueError says which ``what`` (e.g. "bone map") could not be read."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise ValueError(f"cannot read {what} {path}: {e.strerror or e}") from e
    except json.JSONDecodeError as e:
        raise ValueError(f"{what} {path} is not valid JSON: {e}") from e


def load_map(path) -> BoneMap:
    """Read one map file; ValueError names the file and the problem."""
    path = Path(path)
    return check_map(read_json(path, "bone map"), str(path))


def available_maps(user_dir=None) -> dict:
    """{key: BoneMap} of the bundled maps (keys "cmu", "smpl", "mixamo") and the user's presets
    (keys "user:<file stem>") found in ``user_dir``; unreadable user files are skipped."""
    maps = {p.stem: load_map(p) for p in sorted(BUNDLED.glob("*.json"))}
    if user_dir and Path(user_dir).is_dir():
        for p in sorted(Path(user_dir).glob("*.json")):
            try:
                maps[f"user:{p.stem}"] = load_map(p)
            except ValueError:
                continue
    return maps


def guess_map(joint_names, user_dir=None) -> tuple:
    """(key, BoneMap) of the available map that covers most of ``joint_names``; ties prefer bundled maps."""
    names = set(joint_names)
    maps = available_maps(user_dir)
    key = max(maps, key=lambda k: sum(v in names for v in maps[k].bones.values()))
    return key, maps[key]


def save_user_map(bone_map: BoneMap, user_dir, stem: str) -> Path:
    """Write ``bone_map`` as ``<user_dir>/<stem>.json`` (checked first) and return the path."""
    check_map({"name": bone_map.name, "bones": bone_map.bones}, stem)
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in stem).strip("_") or "bonemap"
    path = Path(user_dir) / f"{safe}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(bone_map.to_json(), encoding="utf-8")
    return path
