"""The ``python -m sim_core`` command line and the argument parser shared with the add-on's command line:
plain messages for bad arguments, conflicting throw options refused, throws-file entries named, output
paths checked before any work, strict JSON."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sim_core import cli_args
from sim_core.__main__ import main
from sim_core.cli_args import (Aim, ArgumentParser, UsageError, add_config_args, add_throw_args,
                               check_output_file, config_from_args, json_line, read_throw_args, throw_item,
                               throw_items)
from sim_core.config import CatchConfig
from sim_core.throws import ThrowError, ThrowSpec

ROOT = Path(__file__).resolve().parents[1]
AIM = ["--release", "0", "-6", "1.6", "--arrival", "0.3", "0", "1.3", "--flight-time", "1"]
THROW = {"release": [0, -6, 1.6], "arrival": [0.3, 0, 1.3], "flight_time": 1.0}


def run_main(capsys, *argv) -> tuple[int, dict, str]:
    """``main(argv)`` in this process: (exit code, the last stdout line as JSON, stderr)."""
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, json.loads(captured.out.strip().splitlines()[-1]), captured.err


def refused(capsys, *argv) -> str:
    """The one-line message of a command that must be refused with exit code 2."""
    code, out, err = run_main(capsys, *argv)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: "), err
    assert out == {"error": lines[0][len("error: "):]}
    return out["error"]


@pytest.mark.parametrize("argv, message", [
    (["stand", "--seconds", "-1"], "--seconds -1 must be above 0 s"),
    (["stand", "--seconds", "nan"], "--seconds nan must be a finite number"),
    (["stand", "--seconds", "1e9"], "--seconds 1e9 must be at most 600 s"),
    (["stand", "--push", "nan", "0"], "--push nan must be a finite number"),
    (["walk", "--random", "-1"], "--random -1 must be a whole number 1 or more"),
    (["walk", "--random", "0"], "--random 0 must be a whole number 1 or more"),
    (["bench", "--repeat", "0"], "--repeat 0 must be a whole number 1 or more"),
    (["catch", "--suite-seed", "1", "--index", "-1"], "--index -1 must be a whole number 0 or more"),
    (["catch", "--suite-seed", "1", "--seed", "-1"], "--seed -1 must be a whole number 0 or more"),
    (["catch", "--suite-seed", "-1"], "--suite-seed -1 must be a whole number 0 or more"),
    (["catch", "--suite-seed", "x"], "--suite-seed x is not a whole number"),
    (["eval", "--jobs", "0"], "--jobs 0 must be a whole number from 1"),
    (["eval", "--jobs", "-1"], "--jobs -1 must be a whole number from 1"),
    (["eval", "--n", "0"], "--n 0 must be a whole number 1 or more"),
    (["train", "--out", "p.npz", "--jobs", "3"], "--jobs 3 must be a whole number from 1 to 2"),
    (["catch", "--suite-seed", "1", "--fps", "300"], "--fps 300 is not a frame rate"),
    (["catch", "--suite-seed", "1", "--strategy", "feet"], "--strategy: invalid choice: 'feet'"),
])
def test_bad_numbers_are_refused_in_plain_words(capsys, argv, message):
    assert message in refused(capsys, *argv)


@pytest.mark.parametrize("argv, message", [
    (["--suite-seed", "1", *AIM], "give either --suite-seed/--index or --release/--arrival/--flight-time"),
    (["--suite-seed", "1", "--velocity", "0", "3", "3"], "give either --suite-seed"),
    (["--release", "0", "-6", "1.6", "--velocity", "0", "6", "3", "--arrival", "0", "0", "1"],
     "give --velocity or --arrival/--flight-time, not both"),
    (["--release", "0", "-6", "1.6", "--velocity", "0", "6", "3", "--flight-time", "1"], "not both"),
    (["--velocity", "0", "6", "3"], "--velocity needs --release"),
    (["--index", "2"], "--index needs --suite-seed"),
    (["--tier", "walk"], "--tier needs --suite-seed"),
    ([], "give --release with --arrival and --flight-time, or --velocity, or --suite-seed"),
    (["--release", "0", "-6", "1.6"], "--release needs --arrival and --flight-time"),
])
def test_catch_refuses_conflicting_or_missing_throw_arguments(capsys, argv, message):
    assert message in refused(capsys, "catch", *argv)


@pytest.mark.parametrize("argv, message", [
    (AIM[:-1] + ["0"], "flight time 0 s must be above 0 and at most 5 s"),
    (["--release", "0", "-0.1", "1.2", *AIM[4:]], "0.10 m from its axis; move the thrower at least 0.35 m"),
    (["--release", "0", "-6", "1e38", *AIM[4:]], "release height 1e+38 m is outside 0-4 m"),
    ([*AIM, "--f-max", "0"], "max hand force (--f-max) 0 N must be above 0 and at most 1000 N"),
    ([*AIM, "--f-max", "inf"], "--f-max inf must be a finite number"),
    ([*AIM, "--schedule", "fixed", "--policy", "p.npz"], "--policy needs --schedule policy"),
    ([*AIM, "--schedule", "policy", "--policy", "nowhere.npz"], "nowhere.npz"),
])
def test_bad_throw_and_config_values_name_the_setting(capsys, argv, message):
    assert message in refused(capsys, "catch", *argv)


def test_config_and_throw_messages_print_numbers_plainly():
    with pytest.raises(ValueError, match=r"frame rate \(--fps\) 300 frames/s must be between 1 and 240"):
        CatchConfig(fps=300.0)
    with pytest.raises(ValueError, match=r"max hand force \(--f-max\) infinite N"):
        CatchConfig(f_max=math.inf)
    with pytest.raises(ThrowError, match=r"release velocity \(0, infinite, 1\) must be 3 finite numbers"):
        ThrowSpec((0.0, -6.0, 1.6), (0.0, math.inf, 1.0))
    with pytest.raises(ThrowError, match=r"release speed 1e\+10 m/s is above 40 m/s"):
        ThrowSpec((0.0, -6.0, 1.6), (0.0, 1e10, 1.0))


def shared_parser(default_aim=None) -> ArgumentParser:
    p = ArgumentParser(prog="test")
    add_throw_args(p, default_aim=default_aim)
    add_config_args(p, f_max=False)
    return p


def test_the_shared_parser_fills_a_default_aim_and_keeps_the_suite_throw():
    default = Aim((0.0, -6.0, 1.6), (-0.35, 0.0, 1.25), 1.0)
    a = shared_parser(default).parse_args(["--flight-time", "1.2"])
    got = read_throw_args(a, default_aim=default)
    assert got.aim == Aim((0.0, -6.0, 1.6), (-0.35, 0.0, 1.25), 1.2)
    assert got.throw == ThrowSpec.aimed(default.release, default.arrival, 1.2)
    suite = read_throw_args(shared_parser().parse_args(["--suite-seed", "3", "--index", "4", "--tier", "walk"]))
    assert (suite.suite_seed, suite.index, suite.tier, suite.aim) == (3, 4, "walk", None)
    config = config_from_args(shared_parser().parse_args(["--strategy", "LEFT", "--fps", "24"]))
    assert config == CatchConfig(fps=24.0, strategy="left")


def test_the_parser_raises_usage_errors_instead_of_exiting():
    with pytest.raises(UsageError, match="^--seed -3 must be a whole number 0 or more$"):
        shared_parser().parse_args(["--seed", "-3"])
    with pytest.raises(UsageError, match="^--release: expected 3 arguments$"):
        shared_parser().parse_args(["--release", "1", "2"])
    names = ArgumentParser(prog="test")
    names.add_argument("--name", type=cli_args.file_name)
    assert names.parse_args(["--name", "take_1"]).name == "take_1"
    for bad in ("a/b", ".hidden", "a:b"):
        with pytest.raises(UsageError, match=f"^--name {bad} is not a usable file name"):
            names.parse_args(["--name", bad])


@pytest.mark.parametrize("extra, message", [
    ({"seed": -5}, "throw 3: seed -5 must be a whole number 0 or more"),
    ({"seed": "abc", "name": "left"}, "throw 3 ('left'): seed 'abc' is not a whole number"),
    ({"seed": 1.5}, "throw 3: seed 1.5 is not a whole number"),
    ({"ball": [1, 2]}, 'throw 3: ball [1, 2] must be {"mass": kg, "radius": m}'),
    ({"ball": {"mass": 0}}, "throw 3: ball mass"),
    ({"strategy": "feet", "name": "x"}, "throw 3 ('x'): strategy 'feet' must be one of auto, left, right, both"),
    ({"release": [1, 2]}, "throw 3: release point [1, 2] must be 3 numbers (x, y, z)"),
    ({"release": "abc"}, "throw 3: release point 'abc' must be 3 numbers"),
    ({"flight_time": "x"}, "throw 3: flight time 'x' is not a finite number of seconds"),
    ({"velocity": [0, 6, 3]}, "throw 3: give velocity or arrival + flight_time, not both"),
    ({"sed": 3}, "throw 3: unknown key 'sed'"),
    ({"name": "a/b"}, "throw 3 ('a/b'): name 'a/b' is not a usable file name"),
])
def test_a_bad_throws_file_entry_is_named(extra, message):
    with pytest.raises(UsageError) as e:
        throw_item({**THROW, **extra}, 3)
    assert message in str(e.value)


def test_throws_file_entries_and_their_defaults():
    items = throw_items([{**THROW, "name": "a", "strategy": "RIGHT"},
                         {"release": [0, -6, 1.6], "velocity": [0, 6, 3], "seed": 9}], seed=4)
    assert [(t.name, t.seed, t.strategy) for t in items] == [("a", 4, "right"), ("t00001", 9, "auto")]
    assert items[0].arrival == (0.3, 0.0, 1.3) and items[0].flight_time == 1.0
    assert items[1].arrival is None and items[1].throw.velocity == (0.0, 6.0, 3.0)
    with pytest.raises(UsageError, match=r"throw 1 \('a'\): the name is used by an earlier throw"):
        throw_items([{**THROW, "name": "a"}, {**THROW, "name": "a"}])
    with pytest.raises(UsageError, match="non-empty JSON list"):
        throw_items({})
    with pytest.raises(UsageError, match="throw 0: release needs arrival"):
        throw_items([{"release": [0, -6, 1.6]}])


def test_json_output_is_strict():
    import numpy as np
    line = json_line({"a": math.nan, "b": [math.inf, np.float64(-math.inf), 1.5], "c": np.arange(2), "d": (1,)})
    assert json.loads(line) == {"a": None, "b": [None, None, 1.5], "c": [0, 1], "d": [1]}
    assert "NaN" not in line and "Infinity" not in line


def no_work(*args, **kwargs):
    raise AssertionError("the command started its work before checking its output path")


@pytest.mark.parametrize("argv, message", [
    (["catch", "--suite-seed", "1", "--out", "{tmp}"], "is a folder"),
    (["catch", "--suite-seed", "1", "--out", "{tmp}/missing/take.npz"], "does not exist"),
    (["catch", "--suite-seed", "1", "--out", "{tmp}/file.txt/take.npz"], "is a file, not a folder"),
    (["train", "--out", "/etc/hostname/p.npz"], "/etc/hostname is a file, not a folder"),
    (["train", "--out", "{tmp}/p.npz", "--log", "{tmp}"], "--log"),
    (["walk", "--to", "1", "0", "--out", "{tmp}/missing/walk.npz"], "does not exist"),
])
def test_output_paths_are_checked_before_any_work(capsys, monkeypatch, tmp_path, argv, message):
    import sim_core.__main__ as cli
    import sim_core.train
    for module, name in ((cli, "simulate"), (cli, "walk_to"), (sim_core.train, "train")):
        monkeypatch.setattr(module, name, no_work)
    (tmp_path / "file.txt").write_text("a file")
    assert message in refused(capsys, *[a.replace("{tmp}", str(tmp_path)) for a in argv])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]      # nothing left behind


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc, a folder that takes no new files")
def test_a_folder_that_takes_no_files_is_refused():
    with pytest.raises(UsageError, match="cannot write in /proc"):
        check_output_file("/proc/take.npz")


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_refused(tmp_path):
    tmp_path.chmod(0o500)
    try:
        with pytest.raises(UsageError, match="cannot write in"):
            check_output_file(tmp_path / "take.npz")
    finally:
        tmp_path.chmod(0o700)


def run_module(*argv) -> tuple[int, str, str, float]:
    """``python -m sim_core argv`` in a new process: (exit code, stdout, stderr, wall seconds)."""
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "sim_core", *argv], cwd=ROOT, capture_output=True, text=True,
                       timeout=60)
    return p.returncode, p.stdout, p.stderr, time.perf_counter() - t0


@pytest.mark.parametrize("argv", [["train", "--out", "/etc/hostname/p.npz"], ["stand", "--push", "nan", "0", "--json"]])
def test_refused_commands_exit_2_quickly_with_one_line(argv):
    code, out, err, seconds = run_module(*argv)
    assert code == 2 and seconds < 5.0
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "error" in json.loads(out.strip().splitlines()[-1])


class Stub:
    """A stand of walking.walk_to, or a catch of episode.simulate, as far as the command line reads it."""

    def __init__(self, outcome: str, reason: str = "", **diagnostics):
        self.outcome, self.reason = outcome, reason
        self.diagnostics = {"fell": outcome == "fell", **diagnostics}

    def summary(self) -> dict:
        return {"outcome": self.outcome, **self.diagnostics}


def test_a_stand_that_diverged_is_a_fall_with_exit_1(capsys, monkeypatch):
    import sim_core.__main__ as cli
    monkeypatch.setattr(cli, "walk_to", lambda *a, **kw: Stub("stood", "the simulation diverged", diverged=True,
                                                              push_force=math.nan))
    code, out, _ = run_main(capsys, "stand", "--push", "1e9", "0")
    assert code == 1 and out["outcome"] == "fell" and out["fell"] and out["diverged"]
    assert out["push_force"] is None and out["reason"] == "the simulation diverged"     # strict JSON: no NaN
    monkeypatch.setattr(cli, "walk_to", lambda *a, **kw: Stub("stood", diverged=False))
    code, out, _ = run_main(capsys, "stand", "--seconds", "1")
    assert code == 0 and out.pop("body")["height"] == 1.75
    assert out == {"outcome": "stood", "reason": "", "fell": False, "diverged": False}


def test_walk_goes_in_the_travel_mode_asked_and_says_which(capsys, monkeypatch):
    import sim_core.__main__ as cli
    seen = {}

    def walk(*a, **kw):
        seen.update(kw)
        return Stub("arrived", top_speed=1.0)
    monkeypatch.setattr(cli, "walk_to", walk)
    code, out, _ = run_main(capsys, "walk", "--mode", "hurry", "--to", "1", "0")
    assert code == 0 and seen["hurry"] is True and out["mode"] == "hurry" and out["top_speed"] == 1.0
    code, out, _ = run_main(capsys, "walk", "--to", "1", "0")
    assert code == 0 and seen["hurry"] is False and out["mode"] == "walk"
    assert "choose from 'hurry', 'walk'" in refused(capsys, "walk", "--mode", "run", "--to", "1", "0")


def test_a_catch_that_diverged_exits_1(capsys, monkeypatch):
    import sim_core.__main__ as cli
    monkeypatch.setattr(cli, "simulate", lambda *a, **kw: Stub("fell", diverged=True))
    code, out, _ = run_main(capsys, "catch", "--suite-seed", "1")
    assert code == 1 and out["outcome"] == "fell" and out["diverged"]


def test_walk_refuses_a_target_with_random_targets(capsys):
    assert "not both" in refused(capsys, "walk", "--random", "3", "--heading", "10")


def test_a_missing_command_or_a_conflicting_stand_is_refused(capsys):
    assert "give a command: catch, eval, train, policy, stand, walk, bench" in refused(capsys)
    assert "not both" in refused(capsys, "stand", "--survey", "--push", "100", "0")


def test_a_huge_push_is_not_reported_as_standing(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)                     # MuJoCo writes its warning to MUJOCO_LOG.TXT here
    code, out, _ = run_main(capsys, "stand", "--seconds", "1", "--push", "1e9", "0")
    assert code == 1 and out["outcome"] == "fell" and out["diverged"] and "diverged" in out["reason"]


# ---- the catcher's body ---------------------------------------------------------------------------

@pytest.mark.parametrize("argv, message", [
    (["catch", *AIM, "--mass", "0.6"],
     "--mass 0.6 is the catcher's body mass in kg (30-200); for the ball's mass use --ball-mass 0.6"),
    (["eval", "--n", "1", "--mass", "0.057"], "for the ball's mass use --ball-mass 0.057"),
    (["walk", "--to", "1", "0", "--height", "2.5"], "--height 2.5 m is outside 1.2-2.3 m"),
    (["stand", "--mass", "250"], "--mass 250 kg is outside 30-200 kg"),
    (["catch", *AIM, "--body", "nowhere.toml"], "cannot read the body file nowhere.toml"),
    (["catch", *AIM, "--ball-mass", "9"], "ball mass 9.0 kg is outside (0, 5] kg"),
])
def test_body_options_are_refused_in_plain_words(capsys, argv, message):
    assert message in refused(capsys, *argv)


def test_body_options_make_the_config_body():
    p = ArgumentParser()
    add_throw_args(p)
    add_config_args(p)
    a = p.parse_args([*AIM, "--height", "1.6", "--ball-mass", "0.4"])
    config, throw = config_from_args(a), read_throw_args(a).throw
    assert config.body.height == 1.6 and config.body.mass == pytest.approx(22 * 1.6 ** 2)
    assert throw.ball.mass == 0.4
    assert config_from_args(p.parse_args([*AIM, "--height", "1.6", "--mass", "60"])).body.mass == 60.0
    assert config_from_args(p.parse_args(AIM)).body == CatchConfig().body


def test_a_body_file_with_overrides(tmp_path):
    from sim_core.bodyspec import BodySpec
    path = tmp_path / "rig.toml"
    BodySpec(height=1.8, mass=75.0, thigh=0.45, source={"thigh": "rig", "height": "rig"}).to_toml(path)
    p = ArgumentParser()
    add_config_args(p)
    body = config_from_args(p.parse_args(["--body", str(path), "--mass", "80"])).body
    assert (body.height, body.mass, body.thigh) == (1.8, 80.0, 0.45)
    assert body.source["mass"] == "user" and body.source["thigh"] == "rig"


def test_json_outputs_carry_the_body(capsys, monkeypatch):
    import sim_core.__main__ as cli
    code, out, _ = run_main(capsys, "catch", "--suite-seed", "3", "--height", "1.6", "--fps", "10")
    assert code == 0 and out["body"]["height"] == 1.6 and out["body"]["source"]["thigh"] == "winter"
    assert out["max_external_force"] == 0.0
    monkeypatch.setattr(cli, "walk_to", lambda *a, **kw: Stub("stood", diverged=False))
    assert run_main(capsys, "stand", "--height", "1.9")[1]["body"]["height"] == 1.9
    monkeypatch.setattr(cli, "evaluate", lambda *a, **kw: {"n": 1})
    assert run_main(capsys, "eval", "--n", "1", "--mass", "80")[1]["body"]["mass"] == 80.0
