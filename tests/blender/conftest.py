"""Fixtures for the Blender tests that run in this process with the bpy module.

bpy can be imported only once per process, so:

- ``BLENDER_USER_RESOURCES`` is pointed at a throwaway folder when this file is imported, before any
  test module imports bpy, so nothing touches the real user's Blender;
- ``bpy_session`` (session) imports bpy and registers the repository as a development extension
  repository: a temporary folder holding a symlink ``catch_motion`` -> the repository root, so the add-on
  is imported as ``bl_ext.dev.catch_motion`` exactly as an installed extension would be;
- ``catch_addon`` (per test module) enables the add-on and disables it again afterwards, so other test
  modules (for example the zip install test, which runs its own bpy subprocesses) start clean;
- ``context`` (per test) loads an empty file (``read_homefile(use_empty=True)``) and returns bpy.context.
"""

from __future__ import annotations

import os
import tempfile

import pytest

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ADDON_MODULE = "bl_ext.dev.catch_motion"

_TMP = tempfile.mkdtemp(prefix="catch_motion_bpy_")
os.environ.setdefault("BLENDER_USER_RESOURCES", os.path.join(_TMP, "user"))


@pytest.fixture(scope="session")
def bpy_session():
    """The bpy module with the repository registered as the extension repository "dev"."""
    import bpy

    repo_dir = os.path.join(_TMP, "repo")
    os.makedirs(repo_dir, exist_ok=True)
    link = os.path.join(repo_dir, "catch_motion")
    if not os.path.exists(link):
        os.symlink(REPO_ROOT, link)
    repos = bpy.context.preferences.extensions.repos
    if not any(r.module == "dev" for r in repos):
        repos.new(name="dev", module="dev", custom_directory=repo_dir, source='USER')
    return bpy


def enable_addon(bpy):
    """Enable the add-on, raising on any register error; returns its module."""
    import addon_utils

    errors = []
    mod = addon_utils.enable(ADDON_MODULE, default_set=True, handle_error=errors.append)
    if errors or mod is None:
        raise RuntimeError(f"enabling {ADDON_MODULE} failed: {errors!r}")
    return mod


def disable_addon(bpy):
    """Disable the add-on, raising on any unregister error."""
    import addon_utils

    errors = []
    addon_utils.disable(ADDON_MODULE, default_set=True, handle_error=errors.append)
    if errors:
        raise RuntimeError(f"disabling {ADDON_MODULE} failed: {errors!r}")


@pytest.fixture(scope="module")
def catch_addon(bpy_session):
    """The enabled add-on module for the tests of one module."""
    mod = enable_addon(bpy_session)
    yield mod
    if ADDON_MODULE in bpy_session.context.preferences.addons:
        disable_addon(bpy_session)


@pytest.fixture
def context(bpy_session, catch_addon):
    """bpy.context after loading an empty file (a fresh scene for every test)."""
    bpy_session.ops.wm.read_homefile(use_empty=True)
    return bpy_session.context


@pytest.fixture
def core(catch_addon):
    """The add-on's own sim_core package (``bl_ext.dev.catch_motion.sim_core``)."""
    import importlib

    return importlib.import_module(ADDON_MODULE + ".sim_core")


def pytest_report_header(config):
    return f"catch_motion Blender tests: BLENDER_USER_RESOURCES={os.environ['BLENDER_USER_RESOURCES']}"



_EXIT_STATUS = 0


def pytest_sessionfinish(session, exitstatus):
    global _EXIT_STATUS
    _EXIT_STATUS = int(exitstatus)


def pytest_unconfigure(config):
    """Leave without the interpreter's teardown once pytest has reported: the bpy 4.2 module crashes
    (segmentation fault) while Python shuts down after a passing run, which would fail the run."""
    import os
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_EXIT_STATUS)
