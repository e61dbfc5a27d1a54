"""Run a Catch Motion command-line command with the bpy module: ``python tools/blender_cli.py <command> ...``.

The same entry as ``blender -b -c catch_motion <command> ...`` in a real Blender (``addon/cli.py``'s
``main(argv)``); the bpy module has no ``-c`` dispatch, so this script does what Blender would do first:

- points ``BLENDER_USER_RESOURCES`` at a throwaway folder before importing bpy, so nothing depends on (or
  changes) the user's own Blender preferences and extensions;
- registers the repository as a development extension repository "dev" (a temporary folder holding a
  symlink ``catch_motion`` -> the repository root) and enables ``bl_ext.dev.catch_motion``, so the add-on
  is imported exactly as an installed extension would be;
- calls ``main(argv)`` and exits with its code (0 ok, 1 some takes failed, 2 usage error).

Used by ``make demo``, ``make bench`` and ``make blender ARGS="..."``.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ADDON_MODULE = "bl_ext.dev.catch_motion"


def main(argv: list[str]) -> int:
    tmp = tempfile.mkdtemp(prefix="catch_motion_cli_")
    try:
        os.environ["BLENDER_USER_RESOURCES"] = os.path.join(tmp, "user")
        import bpy  # noqa: F401  (after BLENDER_USER_RESOURCES)
        import addon_utils

        repo_dir = os.path.join(tmp, "repo")
        os.makedirs(repo_dir)
        os.symlink(REPO_ROOT, os.path.join(repo_dir, "catch_motion"))
        bpy.context.preferences.extensions.repos.new(name="dev", module="dev", custom_directory=repo_dir,
                                                     source='USER')
        errors = []
        mod = addon_utils.enable(ADDON_MODULE, default_set=True, handle_error=errors.append)
        if errors or mod is None:
            print(f"error: could not enable the Catch Motion add-on: {errors!r}", file=sys.stderr)
            return 1
        from importlib import import_module

        return int(import_module(ADDON_MODULE + ".addon.cli").main(argv))
    finally:
        sys.stdout.flush()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    code = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)   # skip bpy's slow atexit teardown; everything is written and flushed
