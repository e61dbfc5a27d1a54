"""Run a Catch Motion command-line command with the bpy module: ``python tools/blender_cli.py <command> ...``.

The same entry as ``blender -b -c catch_motion <command> ...`` in a real Blender (``addon/cli.py``'s
``main(argv)``); the bpy module has no ``-c`` dispatch, so this script does what Blender would do first
(``tools/bpy_bootstrap.py``): a throwaway ``BLENDER_USER_RESOURCES`` folder before bpy is imported, the
repository registered as the development extension repository "dev", ``bl_ext.dev.catch_motion``
enabled. Then it calls ``main(argv)`` and exits with its code (0 ok, 1 some takes failed, 2 usage error,
130 interrupted by SIGINT, 143 stopped by SIGTERM). The throwaway folder (``catch_motion_cli_*``) is
removed however the command ends.

Used by ``make demo``, ``make bench`` and ``make blender ARGS="..."``.
"""

from __future__ import annotations

import os
import shutil
import signal
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy_bootstrap  # noqa: E402


def _stop(signum, frame):
    """SIGTERM handler while bpy starts (the command installs its own): exit through every ``finally``."""
    raise SystemExit(128 + signum)


def main(argv: list[str]) -> int:
    tmp = tempfile.mkdtemp(prefix="catch_motion_cli_")
    signal.signal(signal.SIGTERM, _stop)
    try:
        try:
            bpy_bootstrap.start(tmp, keep_existing=False)
        except RuntimeError as e:
            print(f"error: could not enable the Catch Motion add-on: {e}", file=sys.stderr)
            return 1
        from importlib import import_module

        return int(import_module(bpy_bootstrap.ADDON_MODULE + ".addon.cli").main(argv))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except SystemExit as e:
        return int(e.code or 0)
    finally:
        sys.stdout.flush()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    code = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)   # skip bpy's slow atexit teardown; everything is written and flushed
