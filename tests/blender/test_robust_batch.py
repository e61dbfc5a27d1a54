"""Interrupted and refused command-line work leaves the output consistent: an interrupted re-run's summary
describes what is on disk and a take's files appear together or not at all; SIGTERM and SIGINT remove the
temporary folders and stop the workers; ``generate`` does not replace a take unasked; every output path
is checked before any simulation. Takes are short (low frame rates) to keep the module quick."""

from __future__ import annotations

import importlib
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import ADDON_MODULE, REPO_ROOT

ENTRY = os.path.join(REPO_ROOT, "tools", "blender_cli.py")
TAKE0, TAKE1 = "s7_i00000", "s7_i00001"


@pytest.fixture
def cli(context):
    return importlib.import_module(ADDON_MODULE + ".addon.cli")


def run(cli, capfd, *argv) -> tuple[int, dict, str]:
    """(exit code, the JSON of the last stdout line or {}, stderr) of one command."""
    code = cli.main([str(a) for a in argv])
    out, err = capfd.readouterr()
    lines = [line for line in out.splitlines() if line.strip()]
    return code, (json.loads(lines[-1]) if lines else {}), err


def interrupt_at_second_take(monkeypatch):
    """Ctrl-C while the second take of a run is being finished (after its .blend is written)."""
    batch = importlib.import_module(ADDON_MODULE + ".addon.batch")
    real, calls = batch.key_hash, []

    def key_hash(*actions):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*actions)

    monkeypatch.setattr(batch, "key_hash", key_hash)


def test_interrupted_rerun_summary_describes_the_disk(cli, capfd, tmp_path, monkeypatch):
    out = tmp_path / "B"
    base = ["batch", "--count", 2, "--seed", 7, "--out", out]
    code, _, err = run(cli, capfd, *base, "--fps", 10)
    assert code == 0, err
    with monkeypatch.context() as m:
        interrupt_at_second_take(m)
        code, _, err = run(cli, capfd, *base, "--fps", 8)
    assert code == 130, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fps"] == 8 and not summary["complete"]
    status = {t["name"]: t["status"] for t in summary["takes"]}
    assert status == {TAKE0: "ok", TAKE1: "pending"}
    assert json.loads((out / "takes" / f"{TAKE0}.json").read_text())["settings"]["fps"] == 8
    assert not any((out / "takes" / f"{TAKE1}{ext}").exists() for ext in (".json", ".blend", ".npz"))
    assert not [p for p in os.listdir(out) if p.startswith(".catch_motion_partial_")]


def test_interrupted_same_rerun_keeps_the_finished_take(cli, capfd, tmp_path, monkeypatch):
    out = tmp_path / "B"
    args = ["batch", "--count", 2, "--seed", 7, "--out", out, "--fps", 8]
    code, _, err = run(cli, capfd, *args)
    assert code == 0, err
    before = (out / "takes" / f"{TAKE1}.blend").read_bytes()
    with monkeypatch.context() as m:
        interrupt_at_second_take(m)
        code, _, err = run(cli, capfd, *args)
    assert code == 130, err
    summary = json.loads((out / "summary.json").read_text())
    assert [t["status"] for t in summary["takes"]] == ["ok", "ok"]
    assert (out / "takes" / f"{TAKE1}.blend").read_bytes() == before       # not half replaced
    assert json.loads((out / "takes" / f"{TAKE1}.json").read_text())["status"] == "ok"


def _children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(p) for p in f.read().split()]
    except OSError:
        return []


def _gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] in "ZX"
    except OSError:
        return True


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_cleans_temporary_folders_and_workers(tmp_path, signum, code):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "BLENDER_USER_RESOURCES"}
    env["TMPDIR"] = str(tmp)
    with open(tmp_path / "err.txt", "w") as err:
        argv = ["batch", "--count", 4, "--jobs", 2, "--fps", 8, "--seed", 7, "--out", tmp_path / "B"]
        p = subprocess.Popen([sys.executable, ENTRY, *map(str, argv)], stdout=subprocess.DEVNULL, stderr=err, env=env)
    try:
        deadline = time.monotonic() + 120
        while not (len(_children(p.pid)) >= 2 and list(tmp.glob("catch_motion_template_*/catcher.blend"))):
            assert p.poll() is None and time.monotonic() < deadline, (tmp_path / "err.txt").read_text()
            time.sleep(0.1)
        workers = _children(p.pid)
        p.send_signal(signum)
        assert p.wait(timeout=60) == code, (tmp_path / "err.txt").read_text()
    finally:
        if p.poll() is None:
            p.kill()
    assert not list(tmp.glob("catch_motion_*")), "temporary folders left behind"
    assert not list((tmp_path / "B").glob(".catch_motion_partial_*"))
    assert all(_gone(w) for w in workers), "worker processes left running"


def test_generate_refuses_to_replace_a_take(cli, capfd, tmp_path):
    args = ["generate", "--out", tmp_path, "--fps", 8]
    code, _, err = run(cli, capfd, *args)
    assert code == 0, err
    before = (tmp_path / "take.json").read_text()
    code, info, err = run(cli, capfd, *args, "--release", 0.3, -5, 1.6)
    assert code == 2
    assert err.strip() == f"error: {tmp_path / 'take.blend'} exists; pass --overwrite or choose another --out"
    assert "--overwrite" in info["error"] and (tmp_path / "take.json").read_text() == before
    code, _, err = run(cli, capfd, *args, "--release", 0.3, -5, 1.6, "--overwrite")
    assert code == 0, err
    assert json.loads((tmp_path / "take.json").read_text())["throw"]["release"] == [0.3, -5.0, 1.6]


@pytest.mark.parametrize("argv, setup, words", [
    (["batch", "--count", 1, "--out", "{tmp}/B"], {"B/summary.json": "dir"}, "summary.json"),
    (["batch", "--count", 1, "--out", "{tmp}/B"], {"B/takes": "file"}, "takes"),
    (["batch", "--count", 1, "--out", "{tmp}/B", "--render"], {"B/frames": "file"}, "frames"),
    (["batch", "--count", 1, "--out", "{tmp}/B", "--single-file"], {"B/batch.blend": "dir"}, "batch.blend"),
    (["generate", "--out", "{tmp}/B"], {"B/take.blend": "dir"}, "take.blend"),
    (["demo", "--out", "{tmp}/B"], {"B/demo.png": "dir"}, "demo.png"),
    (["sweep", "--out", "{tmp}/B", "--sideways=-0.5:0.5:2", "--height", "1:1.4:2"], {"B/sweep.json": "dir"},
     "sweep.json"),
])
def test_output_paths_checked_before_the_work(cli, core, capfd, tmp_path, monkeypatch, argv, setup, words):
    for rel, kind in setup.items():
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.mkdir() if kind == "dir" else path.write_text("in the way")
    before = sorted(str(p) for p in tmp_path.rglob("*"))

    def simulate(*a, **k):
        raise AssertionError("simulated before the output paths were checked")

    monkeypatch.setattr(core.episode, "simulate", simulate)
    code, info, err = run(cli, capfd, *[str(a).replace("{tmp}", str(tmp_path)) for a in argv])
    assert code == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], err
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before            # nothing written


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_output_folder(cli, capfd, tmp_path):
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o555)
    try:
        code, _, err = run(cli, capfd, "batch", "--count", 1, "--out", out)
    finally:
        out.chmod(0o755)
    assert code == 2 and "cannot write" in err and not os.listdir(out)
