"""Start the bpy module with Catch Motion installed as a development extension, away from the user's own
Blender: what ``tools/blender_cli.py``, the figure scripts under ``tools/figures/`` and the Blender tests
(``tests/blender/conftest.py``) do first.

- ``use_private_user_folder`` points ``BLENDER_USER_RESOURCES`` at a throwaway folder; it must run before
  bpy is imported, so nothing depends on (or changes) the user's preferences and extensions;
- ``register_dev_repository`` registers the checkout as the development extension repository "dev" (a
  folder holding a symlink ``catch_motion`` -> the checkout), so the add-on is imported as
  ``bl_ext.dev.catch_motion`` exactly as an installed extension would be;
- ``enable_addon`` / ``disable_addon`` switch it on and off, raising on any register error.

``start`` does all three. The module imports nothing from the add-on and works from a fresh clone.
"""

from __future__ import annotations

import os
import tempfile

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ADDON_MODULE = "bl_ext.dev.catch_motion"
REPOSITORY = "dev"


def use_private_user_folder(folder: str, *, keep_existing: bool = False) -> str:
    """Point ``BLENDER_USER_RESOURCES`` at ``folder``/user (unless ``keep_existing`` and it is already set);
    returns the value in use. Call before ``import bpy``."""
    path = os.path.join(folder, "user")
    if keep_existing:
        return os.environ.setdefault("BLENDER_USER_RESOURCES", path)
    os.environ["BLENDER_USER_RESOURCES"] = path
    return path


def register_dev_repository(bpy, folder: str) -> str:
    """Register the checkout as extension repository "dev" (once per process), through a symlink in
    ``folder``/repo; returns that repository folder."""
    repo_dir = os.path.join(folder, "repo")
    os.makedirs(repo_dir, exist_ok=True)
    link = os.path.join(repo_dir, "catch_motion")
    if not os.path.lexists(link):
        os.symlink(REPO_ROOT, link)
    repos = bpy.context.preferences.extensions.repos
    if not any(r.module == REPOSITORY for r in repos):
        repos.new(name=REPOSITORY, module=REPOSITORY, custom_directory=repo_dir, source='USER')
    return repo_dir


def enable_addon(module: str = ADDON_MODULE):
    """Enable an add-on (default: Catch Motion), raising RuntimeError on any register error; returns its
    module."""
    import addon_utils

    errors = []
    mod = addon_utils.enable(module, default_set=True, handle_error=errors.append)
    if errors or mod is None:
        raise RuntimeError(f"enabling {module} failed: {errors!r}")
    return mod


def disable_addon(module: str = ADDON_MODULE) -> None:
    """Disable an add-on (default: Catch Motion), raising RuntimeError on any unregister error."""
    import addon_utils

    errors = []
    addon_utils.disable(module, default_set=True, handle_error=errors.append)
    if errors:
        raise RuntimeError(f"disabling {module} failed: {errors!r}")


def start(folder: str | None = None, *, addons=(ADDON_MODULE,), keep_existing: bool = True):
    """bpy with a private user folder (in ``folder``, default a new temporary one), the dev repository
    and ``addons`` enabled (for example ``("rigify", ADDON_MODULE)``). Returns the bpy module."""
    folder = folder or tempfile.mkdtemp(prefix="catch_motion_bpy_")
    use_private_user_folder(folder, keep_existing=keep_existing)
    import bpy

    register_dev_repository(bpy, folder)
    for module in addons:
        enable_addon(module)
    return bpy
