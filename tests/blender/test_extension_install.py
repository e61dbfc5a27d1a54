"""The built extension zip installs, enables and runs in Blender (the bpy module).

The zips are built once per test run with ``tools/build_extension.py`` (Blender's own
``blender_ext.py build --split-platforms`` from the bpy package of the interpreter running pytest, so
under .venv42 the 4.2 LTS builder is exercised too). Set ``CATCH_MOTION_EXTENSION_DIST`` to a folder
that already holds the zips to skip the build.

Every bpy process runs in a fresh subprocess with ``BLENDER_USER_RESOURCES`` pointing at a temporary
folder, so nothing touches the real user's Blender and each test run starts from a clean slate.
Inside it the test venv's own ``mujoco`` is hidden, so ``import mujoco`` can only succeed through the
wheel that the extension installed (as in a real Blender, which has no other copy).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import tomllib
import zipfile

import pytest

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD_SCRIPT = os.path.join(REPO_ROOT, "tools", "build_extension.py")
MANIFEST = os.path.join(REPO_ROOT, "blender_manifest.toml")
ADDON_KEY = "bl_ext.user_default.catch_motion"

with open(MANIFEST, "rb") as _fh:
    _MANIFEST = tomllib.load(_fh)
PLATFORMS = list(_MANIFEST["platforms"])


def _zip_name(platform: str) -> str:
    return f"{_MANIFEST['id']}-{_MANIFEST['version']}-{platform.replace('-', '_')}.zip"


# Runs inside a fresh bpy process: argv[1] = zip path. Prints one JSON object on the last line.
_PROBE = textwrap.dedent(r'''
    import importlib.machinery, json, os, site, sys, traceback

    ZIP, KEY = sys.argv[1], sys.argv[2]
    out = {"errors": []}

    # Hide the test venv's mujoco: only the extension's wheel may provide it.
    _HOST = {os.path.realpath(p) for p in site.getsitepackages() + [site.getusersitepackages()]}

    class _HideHostMujoco:
        @staticmethod
        def find_spec(name, path=None, target=None):
            if name != "mujoco":
                return None
            search = [p for p in sys.path if os.path.realpath(p or os.getcwd()) not in _HOST]
            spec = importlib.machinery.PathFinder.find_spec(name, search)
            if spec is None:
                raise ModuleNotFoundError("No module named 'mujoco' (outside the test venv)", name=name)
            return spec

    sys.meta_path.insert(0, _HideHostMujoco)

    import bpy
    import addon_utils

    def state():
        prefs = bpy.context.preferences
        return {
            "enabled": KEY in prefs.addons,
            "loaded": KEY in sys.modules,
            "scene_prop": "catch_motion" in bpy.types.Scene.bl_rna.properties,
            "scene_attr": hasattr(bpy.types.Scene, "catch_motion"),
            "operators": sorted(dir(bpy.ops.catch_motion)),
        }

    try:
        ret = bpy.ops.extensions.package_install_files(
            filepath=ZIP, repo="user_default", enable_on_install=True)
        out["install_result"] = sorted(ret)
    except Exception:
        out["install_result"] = None
        out["errors"].append("install: " + traceback.format_exc())
    out["after_install"] = state()
    out["addons"] = [a.module for a in bpy.context.preferences.addons]
    mod = sys.modules.get(KEY)
    out["module_file"] = getattr(mod, "__file__", None)

    try:
        import mujoco
        m = mujoco.MjModel.from_xml_string(
            "<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>")
        d = mujoco.MjData(m)
        for _ in range(10):
            mujoco.mj_step(m, d)
        out["mujoco"] = {"file": os.path.realpath(mujoco.__file__), "version": mujoco.__version__,
                         "z_after_10_steps": float(d.qpos[2])}
    except Exception:
        out["mujoco"] = None
        out["errors"].append("mujoco: " + traceback.format_exc())

    # Disable and enable twice; every register/unregister error is collected, not just printed.
    cycle_errors = []
    def handle_error(ex):
        cycle_errors.append("".join(traceback.format_exception(ex)))
    out["cycles"] = []
    if out["after_install"]["enabled"]:
        for _ in range(2):
            addon_utils.disable(KEY, default_set=True, handle_error=handle_error)
            off = state()
            addon_utils.enable(KEY, default_set=True, handle_error=handle_error)
            on = state()
            out["cycles"].append({"disabled": off, "enabled": on})
    out["cycle_errors"] = cycle_errors
    sys.stdout.flush()
    print("PROBE_RESULT " + json.dumps(out))
''')


@pytest.fixture(scope="session")
def dist_dir(tmp_path_factory) -> str:
    """A folder with the freshly built zips (built once per test run)."""
    given = os.environ.get("CATCH_MOTION_EXTENSION_DIST")
    if given:
        return given
    out = str(tmp_path_factory.mktemp("dist"))
    proc = subprocess.run(
        [sys.executable, BUILD_SCRIPT, "--output-dir", out],
        cwd=REPO_ROOT, capture_output=True, text=True, timeout=900,
    )
    assert proc.returncode == 0, f"build_extension.py failed:\n{proc.stdout}\n{proc.stderr}"
    return out


@pytest.fixture(scope="session")
def linux_zip(dist_dir) -> str:
    path = os.path.join(dist_dir, _zip_name("linux-x64"))
    assert os.path.isfile(path), f"no {path} after the build"
    return path


def _run_probe(zip_path: str, user_resources: str) -> dict:
    env = dict(os.environ, BLENDER_USER_RESOURCES=user_resources)
    proc = subprocess.run(
        [sys.executable, "-c", _PROBE, zip_path, ADDON_KEY],
        cwd=user_resources, env=env, capture_output=True, text=True, timeout=600,
    )
    lines = [l for l in proc.stdout.splitlines() if l.startswith("PROBE_RESULT ")]
    assert proc.returncode == 0 and lines, (
        f"bpy probe failed (exit {proc.returncode}):\nstdout:\n{proc.stdout[-4000:]}\nstderr:\n{proc.stderr[-4000:]}"
    )
    result = json.loads(lines[-1][len("PROBE_RESULT "):])
    result["stderr"] = proc.stderr
    return result


@pytest.fixture(scope="session")
def installed(linux_zip, tmp_path_factory) -> dict:
    """Install the linux zip into a temporary user folder in a fresh bpy process; its findings."""
    res = str(tmp_path_factory.mktemp("blender_user"))
    result = _run_probe(linux_zip, res)
    result["user_resources"] = os.path.realpath(res)
    return result


# --- the zips --------------------------------------------------------------------------------------

def test_manifest_fields():
    m = _MANIFEST
    assert m["schema_version"] == "1.0.0"
    assert m["id"] == "catch_motion" and m["id"].isidentifier()
    assert m["type"] == "add-on"
    assert m["blender_version_min"] == "4.2.0"
    for text in (m["tagline"], *m.get("permissions", {}).values()):
        assert len(text) <= 64 and text[-1].isalnum(), text
    wheels = m["wheels"]
    assert len(wheels) == 6
    assert all(os.path.basename(w).startswith("mujoco_core-4.0.1-") for w in wheels)
    build = m["build"]
    assert "paths" not in build  # never both
    assert not any(p.strip("/") == "wheels" for p in build["paths_exclude_pattern"])


@pytest.mark.parametrize("platform", PLATFORMS)
def test_zip_holds_only_its_platform_wheels_and_no_dev_files(dist_dir, platform):
    path = os.path.join(dist_dir, _zip_name(platform))
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
        manifest = tomllib.loads(zf.read("blender_manifest.toml").decode())
    assert "__init__.py" in names
    assert any(n.startswith("sim_core/") for n in names)
    wheels = sorted(n for n in names if n.endswith(".whl"))
    # cp311 (Blender 4.2-5.0) and cp313 (5.1+) for this platform only.
    assert [w.split("-")[2] for w in wheels] == ["cp311", "cp313"], wheels
    marker = {"linux-x64": "x86_64", "windows-x64": "win_amd64", "macos-arm64": "macosx_11_0_arm64"}[platform]
    assert all(w.startswith("wheels/mujoco_core-4.0.1-") and marker in w for w in wheels), wheels
    # The builder records the split in [build.generated], which Blender reads over the top-level lists.
    generated = manifest["build"]["generated"]
    assert generated["platforms"] == [platform]
    assert sorted(w.removeprefix("./") for w in generated["wheels"]) == wheels
    dev = ("tests/", "docs/", "tools/", "requirements/", ".ci/", ".git", ".venv", "out/", "dist/",
           "Makefile", "README.md")
    leaked = [n for n in names if n.startswith(dev) or "__pycache__" in n or n.endswith(".pyc")]
    assert not leaked, leaked


# --- installing in Blender -------------------------------------------------------------------------

def test_install_enables_the_addon(installed):
    assert not [e for e in installed["errors"] if e.startswith("install")], "\n".join(installed["errors"])
    assert installed["install_result"] == ["FINISHED"]
    # package_install_files returns FINISHED even when enabling failed: check the preferences.
    assert installed["after_install"]["enabled"], (
        f"{ADDON_KEY} not in preferences.addons {installed['addons']}\n{installed['stderr'][-3000:]}"
    )
    assert installed["after_install"]["loaded"]
    module_file = os.path.realpath(installed["module_file"])
    assert module_file.startswith(installed["user_resources"]), module_file


def test_mujoco_imports_from_the_bundled_wheel(installed):
    assert installed["mujoco"] is not None, "\n".join(installed["errors"])
    mj = installed["mujoco"]
    assert mj["version"] == "4.0.1"
    # Not the test venv's copy: the one Blender unpacked from wheels/ into the user folder.
    assert mj["file"].startswith(installed["user_resources"]), mj["file"]
    assert mj["z_after_10_steps"] < 0.0  # the free body fell under gravity


def test_operators_are_registered(installed):
    ops = installed["after_install"]["operators"]
    if not ops:
        pytest.skip("the add-on registers no bpy.ops.catch_motion operators yet")
    assert all(op.isidentifier() for op in ops), ops


def test_disable_enable_twice_is_clean(installed):
    assert installed["after_install"]["enabled"], "the add-on did not enable on install"
    assert not installed["cycle_errors"], "\n".join(installed["cycle_errors"])
    assert len(installed["cycles"]) == 2
    first = installed["after_install"]
    for cycle in installed["cycles"]:
        off, on = cycle["disabled"], cycle["enabled"]
        assert not off["enabled"]
        assert off["operators"] == [], f"operators left after disable: {off['operators']}"
        assert on["enabled"]
        assert on["operators"] == first["operators"]
        assert on["scene_prop"] == first["scene_prop"]


def test_scene_property_removed_on_disable(installed):
    if not installed["after_install"]["scene_prop"]:
        pytest.skip("the add-on does not define scene.catch_motion yet")
    for cycle in installed["cycles"]:
        assert not cycle["disabled"]["scene_prop"], "bpy.types.Scene.catch_motion left after disable"
        assert not cycle["disabled"]["scene_attr"], "bpy.types.Scene.catch_motion attribute left after disable"
        assert cycle["enabled"]["scene_prop"]
