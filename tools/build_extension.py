"""Build the Catch Motion extension zips (one per platform) with Blender's own builder.

Usage (from the repository root; ``make extension`` runs this with the .venv interpreter)::

    python tools/build_extension.py [--output-dir dist] [--source-dir .] [--no-validate]

Steps:

1. Fetch the wheels that ``blender_manifest.toml`` lists into ``./wheels`` with ``pip download``
   (pinned version, no dependencies, binaries only; a wheel already present is not fetched again).
2. Run ``blender_ext.py build --split-platforms`` from the bpy package that this interpreter imports
   (or ``--blender-ext PATH``), giving ``{id}-{version}-{platform}.zip`` for every platform of the
   manifest, e.g. ``dist/catch_motion-0.1.0-linux_x64.zip``.
3. Run ``blender_ext.py validate`` on each zip and check its contents: the manifest and the add-on's
   ``__init__.py`` are there, the wheels are exactly that platform's ones, and nothing from the
   development-only folders (tests/, docs/, tools/, ...) slipped in.

The paths of the zips are printed one per line on stdout; progress goes to stderr. Exit status 0 on
success, 1 on any failure (with a message naming what went wrong).

Runs on plain Python 3.11+ (it does not import bpy; it only locates the bpy package on disk).
"""

from __future__ import annotations

import argparse
import glob
import importlib.util
import os
import re
import subprocess
import sys
import tomllib
import zipfile

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Top-level entries that must never be shipped in a zip (development-only material).
FORBIDDEN_TOP_LEVEL = (
    "tests/", "docs/", "tools/", "requirements/", "out/", "dist/", "build/", ".ci/", ".git",
    ".venv", ".pytest_cache/", "Makefile", "README.md",
)

# Wheel platform tag -> the `pip download --platform` value to fetch it with.
# The Linux wheel carries a compressed tag (manylinux_2_27 + manylinux_2_28); asking pip for
# manylinux_2_28_x86_64 selects it.
_PIP_PLATFORM_FOR_TAG = (
    (re.compile(r"manylinux.*x86_64"), "manylinux_2_28_x86_64"),
    (re.compile(r"macosx_\d+_\d+_arm64"), None),  # None: use the tag itself
    (re.compile(r"win_amd64"), "win_amd64"),
)

# Blender platform (as in the manifest) -> the suffix Blender gives split zips.
def _platform_suffix(platform: str) -> str:
    return platform.replace("-", "_")


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


class BuildError(Exception):
    pass


def read_manifest(source_dir: str) -> dict:
    path = os.path.join(source_dir, "blender_manifest.toml")
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise BuildError(f"no manifest at {path!r}") from None
    except tomllib.TOMLDecodeError as ex:
        raise BuildError(f"manifest {path!r} is not valid TOML: {ex}") from None


def parse_wheel_name(wheel_path: str) -> dict:
    """Split a wheel file name into its fields (PEP 427; no build tag in ours)."""
    name = os.path.basename(wheel_path)
    if not name.endswith(".whl"):
        raise BuildError(f"wheel path {wheel_path!r} does not end with .whl")
    parts = name[:-4].split("-")
    if len(parts) not in (5, 6):
        raise BuildError(f"wheel file name {name!r} does not follow name-version-python-abi-platform.whl")
    dist, version, python_tag, _abi, platform_tag = parts[0], parts[1], parts[-3], parts[-2], parts[-1]
    m = re.fullmatch(r"cp(\d)(\d+)", python_tag)
    if not m:
        raise BuildError(f"wheel {name!r}: python tag {python_tag!r} is not a CPython tag like cp311")
    return {
        "name": name,
        "dist": dist.replace("_", "-"),
        "version": version,
        "python_version": f"{m.group(1)}.{m.group(2)}",
        "platform_tag": platform_tag,
    }


def pip_platform_for(platform_tag: str) -> str:
    first = platform_tag.split(".")[-1]
    for pattern, value in _PIP_PLATFORM_FOR_TAG:
        if pattern.search(platform_tag):
            return value or first
    return first


def fetch_wheels(source_dir: str, wheels: list[str]) -> None:
    """Download every listed wheel that is not on disk yet."""
    for rel in wheels:
        dest = os.path.normpath(os.path.join(source_dir, rel))
        if os.path.isfile(dest) and os.path.getsize(dest) > 0:
            continue
        info = parse_wheel_name(rel)
        dest_dir = os.path.dirname(dest)
        os.makedirs(dest_dir, exist_ok=True)
        cmd = [
            sys.executable, "-m", "pip", "download",
            f"{info['dist']}=={info['version']}",
            "--no-deps", "--only-binary=:all:",
            "--python-version", info["python_version"],
            "--platform", pip_platform_for(info["platform_tag"]),
            "--disable-pip-version-check", "--quiet",
            "-d", dest_dir,
        ]
        log(f"fetching {info['name']}")
        proc = subprocess.run(cmd)
        if proc.returncode != 0:
            raise BuildError(f"pip download failed ({proc.returncode}) for {info['name']}: {' '.join(cmd)}")
        if not os.path.isfile(dest):
            got = sorted(os.listdir(dest_dir))
            raise BuildError(
                f"pip download did not produce {info['name']} (the manifest's name); {dest_dir} holds {got}"
            )


def find_blender_ext(explicit: str | None) -> str:
    """Locate ``scripts/addons_core/bl_pkg/cli/blender_ext.py`` inside the bpy package."""
    if explicit:
        if not os.path.isfile(explicit):
            raise BuildError(f"--blender-ext {explicit!r} does not exist")
        return explicit
    candidates: list[str] = []
    spec = importlib.util.find_spec("bpy")  # locates the package without importing it
    if spec is not None and spec.submodule_search_locations:
        for loc in spec.submodule_search_locations:
            candidates += glob.glob(os.path.join(loc, "*", "scripts", "addons_core", "bl_pkg", "cli", "blender_ext.py"))
    if not candidates:
        # Not run from a venv with bpy: fall back to the project's venv.
        candidates = glob.glob(os.path.join(
            REPO_ROOT, ".venv", "lib", "python3*", "site-packages", "bpy", "*", "scripts", "addons_core",
            "bl_pkg", "cli", "blender_ext.py",
        ))
    if not candidates:
        raise BuildError("cannot find blender_ext.py: run with the .venv interpreter (make setup) or pass --blender-ext")
    return sorted(candidates)[-1]


def find_valid_tags(blender_ext: str) -> str | None:
    """Blender's own list of valid tags (what `blender --command extension build` checks against)."""
    version_dir = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(blender_ext)))))
    path = os.path.join(version_dir, "scripts", "modules", "_bpy_internal", "extensions", "tags.py")
    return path if os.path.isfile(path) else None


def run_blender_ext(blender_ext: str, args: list[str]) -> None:
    cmd = [sys.executable, blender_ext, *args]
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    for line in proc.stdout.splitlines():
        log(f"  {line}")
    if proc.returncode != 0:
        raise BuildError(f"blender_ext.py {args[0]} failed ({proc.returncode}): {' '.join(cmd)}")


def check_zip(zip_path: str, platform: str, wheels: list[str]) -> None:
    """The zip holds the manifest, the add-on and exactly this platform's wheels, nothing from dev folders."""
    with zipfile.ZipFile(zip_path) as zf:
        names = zf.namelist()
    problems = []
    for required in ("blender_manifest.toml", "__init__.py"):
        if required not in names:
            problems.append(f"missing {required}")
    for name in names:
        if name.startswith(FORBIDDEN_TOP_LEVEL) or "__pycache__/" in name or name.endswith(".pyc"):
            problems.append(f"development file {name}")
    expected = set()
    for rel in wheels:
        info = parse_wheel_name(rel)
        tag = info["platform_tag"]
        arch_ok = {
            "linux-x64": "linux" in tag and "x86_64" in tag,
            "windows-x64": tag == "win_amd64",
            "macos-arm64": tag.startswith("macosx") and tag.endswith("arm64"),
        }.get(platform)
        if arch_ok is None:
            raise BuildError(f"check_zip does not know platform {platform!r}")
        if arch_ok:
            expected.add("wheels/" + info["name"])
    found = {n for n in names if n.endswith(".whl")}
    if found != expected:
        problems.append(f"wheels {sorted(found)} != expected {sorted(expected)}")
    if not expected:
        problems.append(f"the manifest lists no wheel for {platform}")
    if problems:
        raise BuildError(f"{zip_path}: " + "; ".join(problems))


def build(source_dir: str, output_dir: str, *, blender_ext: str | None = None, validate: bool = True) -> list[str]:
    """Fetch wheels, build and check one zip per platform. Returns the zip paths."""
    source_dir = os.path.abspath(source_dir)
    output_dir = os.path.abspath(output_dir)
    manifest = read_manifest(source_dir)
    wheels = list(manifest.get("wheels") or [])
    platforms = list(manifest.get("platforms") or [])
    if not platforms:
        raise BuildError("the manifest declares no platforms; a split build needs them")
    fetch_wheels(source_dir, wheels)

    # Stray files in wheels/ would be swept into every zip by the path scan: refuse them.
    listed = {os.path.normpath(os.path.join(source_dir, w)) for w in wheels}
    wheels_dir = os.path.join(source_dir, "wheels")
    if os.path.isdir(wheels_dir):
        stray = sorted(f for f in os.listdir(wheels_dir) if os.path.join(wheels_dir, f) not in listed)
        if stray:
            raise BuildError(f"wheels/ holds files the manifest does not list: {stray} (remove them)")

    ext = find_blender_ext(blender_ext)
    log(f"builder: {ext}")
    os.makedirs(output_dir, exist_ok=True)
    zips = [
        os.path.join(output_dir, f"{manifest['id']}-{manifest['version']}-{_platform_suffix(p)}.zip")
        for p in platforms
    ]
    for z in zips:  # never report a stale zip from an earlier build
        if os.path.exists(z):
            os.remove(z)
    tags = find_valid_tags(ext)
    tag_args = [f"--valid-tags={tags}"] if tags else []
    run_blender_ext(ext, ["build", "--source-dir", source_dir, "--output-dir", output_dir, "--split-platforms", *tag_args])
    for platform, z in zip(platforms, zips):
        if not os.path.isfile(z):
            raise BuildError(f"the builder did not write {z}")
        if validate:
            run_blender_ext(ext, ["validate", z, *tag_args])
        check_zip(z, platform, wheels)
        log(f"ok: {z} ({os.path.getsize(z) / 1e6:.1f} MB)")
    return zips


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--source-dir", default=REPO_ROOT, help="extension root (default: the repository)")
    parser.add_argument("--output-dir", default=os.path.join(REPO_ROOT, "dist"), help="where the zips go (default: dist/)")
    parser.add_argument("--blender-ext", default=None, help="path to blender_ext.py (default: found in the bpy package)")
    parser.add_argument("--no-validate", action="store_true", help="skip `blender_ext.py validate` on the zips")
    args = parser.parse_args(argv)
    try:
        zips = build(args.source_dir, args.output_dir, blender_ext=args.blender_ext, validate=not args.no_validate)
    except BuildError as ex:
        log(f"build_extension: error: {ex}")
        return 1
    for z in zips:
        print(z)
    return 0


if __name__ == "__main__":
    sys.exit(main())
