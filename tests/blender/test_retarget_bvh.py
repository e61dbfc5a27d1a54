"""Retargeting onto armatures imported from BVH (Blender's importer): the CMU and SMPL-style presets.

Such rigs have Euler rotation modes (the file's channel order), rest poses with splayed legs or arms
out, unmapped joints in between (CMU ``LowerBack``, ``Spine1``, ``Neck``; zero-length hip joints) that
keep the mocap's pose, and a mocap action already assigned, which must survive.
"""

from __future__ import annotations

import pytest

from conftest import REPO_ROOT
from test_retarget_rigs import check_take, generate_on, keyed_paths, place_throw

DATA = f"{REPO_ROOT}/tests/data/mocap"


@pytest.mark.parametrize("name, scale, preset", [
    ("cmu_141_11_throw_catch_60fps.bvh", 0.056444, "cmu"),
    ("skillmimic_catch_013.bvh", 1.0, "smpl"),
])
def test_bvh_import_as_target(bpy_session, catch_addon, name, scale, preset):
    bpy = bpy_session
    bpy.ops.wm.read_homefile(use_empty=True)
    context = bpy.context
    bpy.ops.import_anim.bvh(filepath=f"{DATA}/{name}", global_scale=scale, axis_forward='-Z', axis_up='Y',
                            rotate_mode='NATIVE', use_fps_scale=False, update_scene_fps=False)
    rig = context.view_layer.objects.active
    mocap = rig.animation_data.action
    context.scene.frame_set(1)
    place_throw(context, rig, (-0.35, 0.0, 1.25))
    take = generate_on(context, rig)
    info = take["info"]["retarget"]
    assert info["preset"] == preset
    assert info["max_joint_error"] < 0.005, info
    m = info["bones"]
    check_take(context, take, hand_bones={"L": m["hand.L"], "R": m["hand.R"]},
               foot_bones=(m["foot.L"], m["foot.R"]), mapped=m)
    assert mocap.name in bpy.data.actions and mocap.use_fake_user
    paths = keyed_paths(take["action"])
    assert rig.pose.bones[m["hand.R"]].rotation_mode != 'QUATERNION'
    assert (f'pose.bones["{m["hand.R"]}"].rotation_euler', 0) in paths
