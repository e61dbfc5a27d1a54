"""Fixtures for the Blender tests that run in this process with the bpy module.

bpy can be imported only once per process, so (with ``tools/bpy_bootstrap.py``):

- ``BLENDER_USER_RESOURCES`` is pointed at a throwaway folder when this file is imported, before any
  test module imports bpy, so nothing touches the real user's Blender;
- ``bpy_session`` (pytest session scope) imports bpy and registers the repository as the development
  extension repository "dev", so the add-on is imported as ``bl_ext.dev.catch_motion`` exactly as an
  installed extension would be;
- ``catch_addon`` (per test module) enables the add-on and disables it again afterwards, so other test
  modules (for example the zip install test, which runs its own bpy subprocesses) start clean;
- ``context`` (per test) loads an empty file (``read_homefile(use_empty=True)``) and returns bpy.context.
"""

from __future__ import annotations

import os
import sys
import tempfile

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                                "tools"))
import bpy_bootstrap  # noqa: E402  (from tools/, before bpy)

REPO_ROOT = bpy_bootstrap.REPO_ROOT
ADDON_MODULE = bpy_bootstrap.ADDON_MODULE

_TMP = tempfile.mkdtemp(prefix="catch_motion_bpy_")
bpy_bootstrap.use_private_user_folder(_TMP, keep_existing=True)


@pytest.fixture(scope="session")
def bpy_session():
    """The bpy module with the repository registered as the extension repository "dev"."""
    import bpy

    bpy_bootstrap.register_dev_repository(bpy, _TMP)
    return bpy


def enable_addon(bpy):
    """Enable the add-on, raising on any register error; returns its module."""
    return bpy_bootstrap.enable_addon()


def disable_addon(bpy):
    """Disable the add-on, raising on any unregister error."""
    bpy_bootstrap.disable_addon()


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
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_EXIT_STATUS)
