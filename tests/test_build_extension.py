"""Unit tests of tools/build_extension.py that need neither Blender nor the network."""

from __future__ import annotations

import importlib.util
import os
import tomllib
import zipfile

import pytest

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

_spec = importlib.util.spec_from_file_location("build_extension", os.path.join(REPO_ROOT, "tools", "build_extension.py"))
be = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(be)

with open(os.path.join(REPO_ROOT, "blender_manifest.toml"), "rb") as _fh:
    MANIFEST = tomllib.load(_fh)
WHEELS = MANIFEST["wheels"]


def test_manifest_wheels_cover_every_platform_and_python():
    seen = set()
    for w in WHEELS:
        info = be.parse_wheel_name(w)
        assert info["dist"] == "mujoco-core" and info["version"] == "4.0.1"
        seen.add((info["python_version"], be.pip_platform_for(info["platform_tag"])))
    assert seen == {
        (py, plat)
        for py in ("3.11", "3.13")
        for plat in ("manylinux_2_28_x86_64", "macosx_11_0_arm64", "win_amd64")
    }


def test_parse_wheel_name_rejects_bad_names():
    with pytest.raises(be.BuildError, match="does not end with .whl"):
        be.parse_wheel_name("wheels/mujoco_core-4.0.1.tar.gz")
    with pytest.raises(be.BuildError, match="name-version-python-abi-platform"):
        be.parse_wheel_name("wheels/mujoco_core-4.0.1.whl")
    with pytest.raises(be.BuildError, match="not a CPython tag"):
        be.parse_wheel_name("wheels/x-1.0-py3-none-any.whl")


def test_fetch_skips_wheels_already_present(tmp_path, monkeypatch):
    for w in WHEELS:
        p = tmp_path / w
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(b"x")

    def no_network(*a, **k):
        raise AssertionError("pip must not run when every wheel is present")

    monkeypatch.setattr(be.subprocess, "run", no_network)
    be.fetch_wheels(str(tmp_path), WHEELS)


def _make_zip(path, names):
    with zipfile.ZipFile(path, "w") as zf:
        for n in names:
            zf.writestr(n, "")


def _platform_wheels(marker):
    return [w.removeprefix("./") for w in WHEELS if marker in w]


def test_check_zip_accepts_a_good_linux_zip(tmp_path):
    z = tmp_path / "good.zip"
    _make_zip(z, ["blender_manifest.toml", "__init__.py", "sim_core/__init__.py", *_platform_wheels("x86_64")])
    be.check_zip(str(z), "linux-x64", WHEELS)


@pytest.mark.parametrize("extra, message", [
    (["tests/test_x.py"], "development file tests/test_x.py"),
    (["docs/guide.md"], "development file docs/guide.md"),
    (["sim_core/__pycache__/a.pyc"], "development file"),
    (["wheels/mujoco_core-4.0.1-cp311-cp311-win_amd64.whl"], "!= expected"),
])
def test_check_zip_rejects_dev_files_and_foreign_wheels(tmp_path, extra, message):
    z = tmp_path / "bad.zip"
    _make_zip(z, ["blender_manifest.toml", "__init__.py", *_platform_wheels("x86_64"), *extra])
    with pytest.raises(be.BuildError, match=message):
        be.check_zip(str(z), "linux-x64", WHEELS)


def test_check_zip_rejects_missing_wheels(tmp_path):
    z = tmp_path / "nowheels.zip"
    _make_zip(z, ["blender_manifest.toml", "__init__.py"])
    with pytest.raises(be.BuildError, match="!= expected"):
        be.check_zip(str(z), "macos-arm64", WHEELS)


def test_build_refuses_stray_files_in_wheels_dir(tmp_path, monkeypatch):
    (tmp_path / "blender_manifest.toml").write_text(
        'id = "x"\nversion = "0.1.0"\nplatforms = ["linux-x64"]\n'
        'wheels = ["./wheels/mujoco_core-4.0.1-cp311-cp311-win_amd64.whl"]\n'
    )
    (tmp_path / "wheels").mkdir()
    (tmp_path / "wheels" / "mujoco_core-4.0.1-cp311-cp311-win_amd64.whl").write_bytes(b"x")
    (tmp_path / "wheels" / "stray-1.0-py3-none-any.whl").write_bytes(b"x")
    with pytest.raises(be.BuildError, match="stray-1.0-py3-none-any.whl"):
        be.build(str(tmp_path), str(tmp_path / "dist"))
