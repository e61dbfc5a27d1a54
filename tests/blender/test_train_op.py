"""The timing policy in Blender: selector, Train Policy (execute runs in the bpy module), cancel, bad files."""

from __future__ import annotations

import importlib

import pytest

from conftest import ADDON_MODULE


@pytest.fixture
def train_op(catch_addon):
    return importlib.import_module(ADDON_MODULE + ".addon.train_op")


def test_selector_defaults_follow_the_core(context, core):
    s = context.scene.catch_motion_policy
    assert s.schedule == ('POLICY' if core.config.CatchConfig.schedule == "policy" else 'FIXED')
    assert s.policy_path == ""
    assert hasattr(context.scene, "catch_motion")          # the main settings are untouched


def test_train_policy_writes_and_selects_the_file(context, core, tmp_path):
    s = context.scene.catch_motion_policy
    s.schedule, s.train_episodes, s.train_seed = 'FIXED', 12, 2     # 12 episodes: 2 calibration throws
    s.train_out = str(tmp_path / "trained.npz")
    import bpy
    assert bpy.ops.catch_motion.train_policy() == {'FINISHED'}
    assert (tmp_path / "trained.npz").exists()
    policy = core.policy.load_policy(str(tmp_path / "trained.npz"))
    assert policy.meta["episodes_done"] == 12 and policy.meta["seed"] == 2
    assert str(policy.quantile) in policy.meta["calibration"]["mean_reward"]
    assert s.schedule == 'POLICY' and s.policy_path == str(tmp_path / "trained.npz")
    assert s.train_progress == 1.0 and "12/12 episodes" in s.train_status
    assert f"switching quantile {policy.quantile:g} (calibrated)" in s.train_status
    from bl_ext.dev.catch_motion.addon.request import schedule_options
    assert schedule_options(context.scene) == {"schedule": "policy", "policy": str(tmp_path / "trained.npz")}


def test_cancelled_training_writes_nothing(context, train_op, tmp_path):
    job = train_op.TrainingJob(3, 0, str(tmp_path / "never.npz"))
    assert job.tick() is True and 0 < job.fraction < 1
    job.cancel()
    assert job.tick() is False
    assert not (tmp_path / "never.npz").exists()
    import bpy
    assert not bpy.ops.catch_motion.cancel_training.poll()     # nothing is running


def test_bad_policy_file_is_an_error_not_a_fallback(context, catch_addon, tmp_path):
    request = importlib.import_module(ADDON_MODULE + ".addon.request")
    bad = tmp_path / "broken.npz"
    bad.write_bytes(b"not a policy")
    s = context.scene.catch_motion_policy
    s.schedule, s.policy_path = 'POLICY', str(bad)
    with pytest.raises(ValueError, match="broken.npz"):
        request.schedule_options(context.scene)
    s.schedule = 'FIXED'                                  # the fixed schedule does not read the file
    assert request.schedule_options(context.scene)["schedule"] == "fixed"


def test_bad_output_path_is_reported(context, tmp_path):
    s = context.scene.catch_motion_policy
    s.train_out = str(tmp_path / "policy.txt")
    import bpy
    with pytest.raises(RuntimeError, match="must end in .npz"):
        bpy.ops.catch_motion.train_policy(episodes=1)
