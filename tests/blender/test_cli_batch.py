"""The command line (addon/cli.py) in this process with the bpy module: batch, resume, sharding, generate,
demo, sweep, failures and bad arguments.

Each test calls ``cli.main(argv)`` (what ``blender -b -c catch_motion ...`` and ``tools/blender_cli.py`` run)
and reads the last stdout line as the command's JSON. Renders are tiny (about 100 px) and sparse
(--frame-step) to keep the tests quick; the sharding test renders nothing and uses a low frame rate.
"""

from __future__ import annotations

import json
import os

import pytest

from conftest import ADDON_MODULE

SUITE_SEED = 11


@pytest.fixture
def cli(context):
    import importlib

    return importlib.import_module(ADDON_MODULE + ".addon.cli")


def run(cli, capfd, *argv) -> tuple[int, dict, str]:
    """(exit code, the JSON of the last stdout line, stderr) of one command."""
    code = cli.main([str(a) for a in argv])
    out, err = capfd.readouterr()
    lines = [line for line in out.splitlines() if line.strip()]
    assert lines, f"no stdout; stderr was:\n{err}"
    return code, json.loads(lines[-1]), err


def png_size(path) -> tuple[int, int]:
    import struct

    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", head[16:24])


def test_cli_command_registered(catch_addon):
    """register() registered the ``-c catch_motion`` entry (the handle is kept for unregister)."""
    assert getattr(catch_addon.addon, "_cli_handle", None) is not None


def test_batch_render_summary_and_resume(cli, core, capfd, tmp_path):
    out = tmp_path / "batch"
    args = ["batch", "--count", 3, "--seed", SUITE_SEED, "--out", out, "--render", "--resolution", "96x64",
            "--frame-step", 15, "--fps", 15]
    code, info, err = run(cli, capfd, *args)
    assert code == 0, err
    assert (info["n"], info["done"], info["skipped"], info["failed"]) == (3, 3, 0, 0)
    summary = json.loads((out / "summary.json").read_text())
    takes = summary["takes"]
    assert [t["name"] for t in takes] == [f"s{SUITE_SEED}_i{i:05d}" for i in range(3)]
    for t in takes:
        assert t["status"] == "ok" and t["outcome"] in ("caught", "fell", "missed", "declined")
        assert t["seed"] == SUITE_SEED * 100003 + t["index"]
        files = t["files"]
        assert (out / files["blend"]).is_file() and (out / files["result"]).is_file()
        assert len(files["frames"]) >= 2
        for f in files["frames"]:
            assert png_size(out / f) == (96, 64)

    # The summary's outcomes are the simulation's: simulate take 1 again with sim_core.
    st = core.throws.suite_throw(SUITE_SEED, 1)
    again = core.episode.simulate(st.throw, core.config.CatchConfig(fps=15.0), seed=SUITE_SEED * 100003 + 1)
    assert (takes[1]["outcome"], takes[1]["strategy"], takes[1]["catch_time"]) == \
        (again.outcome, again.strategy, again.catch_time)
    assert takes[1]["tier"] == st.tier

    # Delete one take's .blend: --resume redoes only that one.
    stamps = {t["name"]: (out / "takes" / f"{t['name']}.json").stat().st_mtime_ns for t in takes}
    (out / takes[1]["files"]["blend"]).unlink()
    code, listed, _ = run(cli, capfd, *args, "--list")
    assert [t["finished"] for t in listed["takes"]] == [True, False, True]
    code, info, err = run(cli, capfd, *args, "--resume")
    assert code == 0, err
    assert (info["done"], info["skipped"], info["failed"]) == (1, 2, 0)
    assert (out / takes[1]["files"]["blend"]).is_file()
    for t in takes:
        changed = (out / "takes" / f"{t['name']}.json").stat().st_mtime_ns != stamps[t["name"]]
        assert changed == (t["name"] == takes[1]["name"])
    code, listed, _ = run(cli, capfd, *args, "--list")
    assert code == 0 and listed["finished"] == 3 and [t["name"] for t in listed["takes"]] == [t["name"] for t in takes]
    resumed = json.loads((out / "summary.json").read_text())["takes"]
    assert [(t["name"], t["outcome"], t["keys_sha1"]) for t in resumed] == \
        [(t["name"], t["outcome"], t["keys_sha1"]) for t in takes]

    # A take whose settings differ (another frame rate) is not finished: all are redone.
    code, info, _ = run(cli, capfd, "batch", "--count", 3, "--seed", SUITE_SEED, "--out", out, "--fps", 10,
                        "--resume")
    assert code == 0 and info["done"] == 3


def test_shards_give_the_same_takes(cli, capfd, tmp_path):
    """[0, 5) + [5, 10) == [0, 10), the whole range run with two worker processes."""
    common = ["--seed", SUITE_SEED, "--fps", 10]
    for rng, name, jobs in (("0:5", "a", 1), ("5:10", "b", 1), ("0:10", "whole", 2)):
        code, info, err = run(cli, capfd, "batch", "--seeds", rng, "--out", tmp_path / name, "--jobs", jobs, *common)
        assert code == 0, err
    shards = [t for part in ("a", "b") for t in json.loads((tmp_path / part / "summary.json").read_text())["takes"]]
    whole = json.loads((tmp_path / "whole" / "summary.json").read_text())["takes"]
    key = lambda t: (t["name"], t["index"], t["seed"], t["tier"], t["outcome"], t["strategy"],  # noqa: E731
                     t["catch_time"], t["keys_sha1"])
    assert [key(t) for t in shards] == [key(t) for t in whole]
    assert len({t["keys_sha1"] for t in whole}) == 10


def test_generate_writes_blend_and_json(cli, capfd, tmp_path, bpy_session):
    code, info, err = run(cli, capfd, "generate", "--out", tmp_path, "--release", 0.3, -5, 1.6,
                          "--arrival", -0.35, 0, 1.25, "--flight-time", 0.9, "--strategy", "right", "--name", "one")
    assert code == 0, err
    assert info["status"] == "ok" and info["outcome"] in ("caught", "missed", "fell", "declined")
    take = json.loads((tmp_path / "one.json").read_text())
    assert take["strategy_requested"] == "right" and take["throw"]["release"] == [0.3, -5.0, 1.6]
    bpy = bpy_session
    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "one.blend"))
    action = bpy.data.actions["Catch.one"]
    stored = json.loads(action["catch_motion_result"])
    assert stored["outcome"] == info["outcome"] and stored["catch_frame"] == info["catch_frame"]
    assert "Ball.Catch.one" in bpy.data.objects
    assert bpy.context.scene.camera is not None
    assert bpy.context.scene.catch_motion.strategy == "RIGHT"


def test_throw_list_and_a_failed_take(cli, core, capfd, tmp_path, monkeypatch):
    """A JSON list of throws; a take whose simulation raises fails alone (exit 1), the rest are written."""
    throws = [{"release": [0.0, -6.0, 1.6], "arrival": [-0.35, 0.0, 1.25], "flight_time": 1.0, "name": "ok"},
              {"release": [0.0, -6.0, 1.6], "arrival": [0.3, 0.0, 1.3], "flight_time": 1.0, "name": "boom",
               "seed": 666}]
    path = tmp_path / "throws.json"
    path.write_text(json.dumps(throws))
    real = core.episode.simulate

    def flaky(throw, config=None, *, seed=0, **kw):
        if seed == 666:
            raise RuntimeError("solver blew up")
        return real(throw, config, seed=seed, **kw)

    monkeypatch.setattr(core.episode, "simulate", flaky)
    code, info, err = run(cli, capfd, "batch", "--throws", path, "--out", tmp_path / "out", "--fps", 10)
    assert code == 1
    assert info["failed"] == 1 and info["counts"].get("failed") == 1
    takes = {t["name"]: t for t in json.loads((tmp_path / "out" / "summary.json").read_text())["takes"]}
    assert takes["ok"]["status"] == "ok" and (tmp_path / "out" / takes["ok"]["files"]["blend"]).is_file()
    assert takes["boom"]["status"] == "failed" and "solver blew up" in takes["boom"]["error"]
    assert "Traceback" not in err


@pytest.mark.parametrize("argv, words", [
    (["batch", "--count", "0", "--out", "{tmp}"], "--count"),
    (["batch", "--count", "3", "--seeds", "0:3", "--out", "{tmp}"], "exactly one"),
    (["batch", "--seeds", "5:2", "--out", "{tmp}"], "FIRST < END"),
    (["batch", "--count", "2", "--jobs", "x", "--out", "{tmp}"], "--jobs"),
    (["batch", "--count", "2", "--out", "{tmp}", "--render", "--resolution", "big"], "WIDTHxHEIGHT"),
    (["batch", "--count", "2", "--out", "{tmp}", "--render", "--engine", "povray"], "--engine"),
    (["batch", "--count", "2", "--out", "{tmp}/file.txt/sub"], "cannot write"),
    (["batch", "--throws", "{tmp}/missing.json", "--out", "{tmp}"], "cannot read"),
    (["batch", "--throws", "{tmp}/bad.json", "--out", "{tmp}"], "throw 1:"),
    (["generate", "--out", "{tmp}", "--flight-time", "0"], "flight time"),
    (["generate", "--out", "{tmp}", "--flight-time", "nan"], "finite"),
    (["generate", "--out", "{tmp}", "--release", "0.1", "0", "1"], "inside the catcher"),
    (["generate", "--out", "{tmp}", "--strategy", "feet"], "--strategy"),
    (["sweep", "--out", "{tmp}", "--height", "2:1:5"], "--height"),
    (["generate", "--out", "{tmp}", "--schedule", "fixed", "--policy", "p.npz"], "--schedule policy"),
    (["generate", "--out", "{tmp}", "--schedule", "policy", "--policy", "{tmp}/p.npz"], "p.npz"),
    (["batch", "--count", "2", "--out", "{tmp}", "--schedule", "policy", "--policy", "{tmp}/missing.npz"],
     "missing.npz"),
    (["frobnicate"], "invalid choice"),
    ([], "give a command"),
])
def test_bad_arguments_exit_2_with_one_line(cli, capfd, tmp_path, argv, words):
    (tmp_path / "file.txt").write_text("not a folder")
    (tmp_path / "bad.json").write_text(json.dumps([{"release": [0, -6, 1.6], "arrival": [0, 0, 1.2],
                                                    "flight_time": 1.0}, {"release": [0, -6, 1.6]}]))
    code, info, err = run(cli, capfd, *[a.replace("{tmp}", str(tmp_path)) for a in argv])
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert words.lower() in lines[0].lower()
    assert "error" in info and "\n" not in info["error"]
    assert not (tmp_path / "takes").exists()        # nothing was simulated or written


def test_demo_writes_blend_and_strip(cli, capfd, tmp_path):
    code, info, err = run(cli, capfd, "demo", "--out", tmp_path, "--resolution", "90x120", "--frames", 4)
    assert code == 0, err
    assert info["outcome"] in ("caught", "missed", "fell", "declined")
    assert (tmp_path / "demo.blend").is_file()
    assert png_size(tmp_path / "demo.png") == (4 * 90 + 3 * 6, 120)
    assert len(info["strip_frames"]) == 4 and info["strip_frames"] == sorted(info["strip_frames"])


def test_sweep_map(cli, capfd, tmp_path):
    code, info, err = run(cli, capfd, "sweep", "--out", tmp_path, "--sideways=-0.6:0.6:3", "--height", "1.0:1.4:2",
                          "--width", 400)
    assert code == 0, err
    assert info["cells"] == 6 and sum(info["counts"].values()) == 6
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert len(data["cells"]) == 2 and len(data["cells"][0]) == 3
    assert png_size(tmp_path / "sweep.png")[0] == 400


def test_video_and_single_file(cli, capfd, tmp_path, bpy_session):
    """--video writes an MPEG-4 per take; --single-file puts the takes in one .blend, a scene per take."""
    out = tmp_path / "v"
    code, info, err = run(cli, capfd, "batch", "--count", 2, "--seed", SUITE_SEED, "--out", out, "--fps", 8,
                          "--render", "--video", "--resolution", "64x48", "--single-file")
    assert code == 0, err
    takes = json.loads((out / "summary.json").read_text())["takes"]
    for t in takes:
        video = out / t["files"]["video"]
        assert video.suffix == ".mp4" and video.stat().st_size > 1000
        assert t["files"]["blend"] == "batch.blend"
    bpy = bpy_session
    bpy.ops.wm.open_mainfile(filepath=str(out / "batch.blend"))
    assert sorted(s.name for s in bpy.data.scenes) == sorted(t["name"] for t in takes)
    for t in takes:
        scene = bpy.data.scenes[t["name"]]
        assert scene.camera is not None
        balls = [o for o in scene.objects if o.name.startswith("Ball")]
        assert [b.name for b in balls] == [f"Ball.Catch.{t['name']}"]
    # Resume: nothing to redo, the single file is written again from the saved results.
    code, info, err = run(cli, capfd, "batch", "--count", 2, "--seed", SUITE_SEED, "--out", out, "--fps", 8,
                          "--render", "--video", "--resolution", "64x48", "--single-file", "--resume")
    assert code == 0 and (info["done"], info["skipped"]) == (0, 2), err
    assert (out / "batch.blend").is_file()


def test_engine_ids(cli):
    import bpy

    from importlib import import_module
    render = import_module(ADDON_MODULE + ".addon.render")
    r = bpy.context.scene.render
    for name in ("WORKBENCH", "EEVEE", "CYCLES"):
        r.engine = render.engine_id(name)          # raises TypeError for an unknown engine
        assert r.engine == render.engine_id(name)


def test_single_file_from_finished_takes(cli, capfd, tmp_path, bpy_session):
    """A --single-file --resume run over takes made one file each simulates nothing and writes the file."""
    out = tmp_path / "f"
    code, info, err = run(cli, capfd, "batch", "--count", 2, "--seed", SUITE_SEED, "--out", out, "--fps", 8)
    assert code == 0, err
    code, info, err = run(cli, capfd, "batch", "--count", 2, "--seed", SUITE_SEED, "--out", out, "--fps", 8,
                          "--single-file", "--resume")
    assert code == 0 and (info["done"], info["skipped"]) == (0, 2), err
    bpy_session.ops.wm.open_mainfile(filepath=str(out / "batch.blend"))
    assert len(bpy_session.data.scenes) == 2
    takes = json.loads((out / "summary.json").read_text())["takes"]
    assert {t["files"]["blend"] for t in takes} == {"batch.blend"}


def test_delegated_commands(cli, capfd):
    """eval, compare and train run the same code as python -m sim_core / the mocap compare command."""
    code, info, err = run(cli, capfd, "eval", "--n", 2, "--seed", 5, "--tier", "reach", "--quiet")
    assert code == 0, err
    assert info["n"] == 2 and set(info["by_tier"]) == {"reach"}
    mocap = os.path.join(os.path.dirname(__file__), "..", "data", "mocap", "cmu_141_11_throw_catch_60fps.bvh")
    code, info, err = run(cli, capfd, "compare", "--mocap", mocap)
    assert code == 0, err
    assert info["mocap_frames"] > 0
    code, info, _ = run(cli, capfd, "compare")
    assert code == 2 and "error" in info
    code = cli.main(["train", "--help"])
    capfd.readouterr()
    assert code == 0                                     # sim_core's train parser
