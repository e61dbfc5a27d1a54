"""``tools/blender_cli.py`` (what ``make blender ARGS=...``, ``make demo`` and ``make bench`` run) as a
separate process: its own throwaway user folder, the add-on enabled as an extension, the exit code of
``main(argv)``, and a stdout that holds nothing but the command's JSON line (Blender's own messages go
to stderr)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from conftest import REPO_ROOT

SCRIPT = os.path.join(REPO_ROOT, "tools", "blender_cli.py")


def run_entry(*argv, cwd=None):
    env = dict(os.environ)
    env.pop("BLENDER_USER_RESOURCES", None)          # the script makes its own
    p = subprocess.run([sys.executable, SCRIPT, *map(str, argv)], capture_output=True, text=True, env=env,
                       cwd=cwd, timeout=600)
    return p.returncode, p.stdout, p.stderr


def test_generate_through_the_entry_script(tmp_path):
    code, out, err = run_entry("generate", "--out", tmp_path, "--fps", 10, "--name", "entry")
    assert code == 0, err
    lines = out.splitlines()
    assert len(lines) == 1, f"stdout should hold only the JSON line:\n{out}"
    info = json.loads(lines[0])
    assert info["status"] == "ok" and info["outcome"] in ("caught", "missed", "fell", "declined")
    assert (tmp_path / "entry.blend").is_file() and (tmp_path / "entry.json").is_file()
    assert "Saved" in err          # Blender's "Saved ..." message went to stderr


def test_usage_error_through_the_entry_script(tmp_path):
    code, out, err = run_entry("batch", "--count", "-3", "--out", tmp_path)
    assert code == 2
    assert json.loads(out.splitlines()[-1])["error"]
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("error: ")
