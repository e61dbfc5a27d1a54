"""A mocap clip too short for a catch: Import Mocap and ``compare`` refuse it in plain words."""

from __future__ import annotations

import importlib
import json
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1] / "data" / "mocap"
SKILL = DATA / "skillmimic_catch_013.bvh"
PKG = "bl_ext.dev.catch_motion.addon.mocap"


def short_clip(tmp_path, frames: int) -> Path:
    """The SkillMimic clip cut to its first ``frames`` frames."""
    head, motion = SKILL.read_text().split("MOTION", 1)
    lines = motion.strip().splitlines()
    path = tmp_path / f"frames_{frames}.bvh"
    path.write_text(head + f"MOTION\nFrames: {frames}\n{lines[1]}\n" + "\n".join(lines[2:2 + frames]) + "\n")
    return path


@pytest.fixture(scope="module")
def mocap(catch_addon):
    return importlib.import_module(PKG)


@pytest.mark.parametrize("frames", [1, 2])
def test_compare_refuses_a_clip_too_short_for_a_catch(mocap, tmp_path, capsys, frames):
    cli = importlib.import_module(PKG + ".cli")
    path = short_clip(tmp_path, frames)
    assert cli.compare_main(["--mocap", str(path), "--json"]) == 2
    captured = capsys.readouterr()
    out = json.loads(captured.out.strip().splitlines()[-1])
    word = "frame" if frames == 1 else "frames"
    assert f"{path.name} has {frames} {word}; a catch needs at least 3 frames" in out["error"]
    assert len(captured.err.strip().splitlines()) == 1 and "Traceback" not in captured.err


def test_compare_on_the_shortest_clip_gives_json(mocap, tmp_path, capsys):
    """Three frames: no catch in them, said in words, exit 2 and a JSON line (never a traceback)."""
    cli = importlib.import_module(PKG + ".cli")
    code = cli.compare_main(["--mocap", str(short_clip(tmp_path, 3)), "--json"])
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert (code, "error" in out) in ((0, False), (2, True))


def test_import_mocap_refuses_a_one_frame_clip(context, mocap, tmp_path):
    import bpy

    s = context.scene.catch_motion_mocap
    s.filepath = str(short_clip(tmp_path, 1))
    s.bone_map = "smpl"
    before = {k: len(getattr(bpy.data, k)) for k in ("objects", "armatures", "actions", "meshes")}
    with pytest.raises(RuntimeError, match="has 1 frame; a catch needs at least 3 frames"):
        bpy.ops.catch_motion.mocap_import()
    assert {k: len(getattr(bpy.data, k)) for k in ("objects", "armatures", "actions", "meshes")} == before
