"""The learned timing policy: file format and its checks, determinism of training, the schedule in episodes."""

from __future__ import annotations

import dataclasses
import io
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sim_core.__main__ import main
from sim_core.config import CatchConfig
from sim_core.episode import Episode, simulate
from sim_core.fingerprint import GAINS, MJCF, check, fingerprint, stale_message
from sim_core.policy import (ARRAY_NAMES, DECIDING, DECISION_INTERVAL, FORMAT, FORMAT_VERSION, N_ACTOR, N_FEATURES,
                             DEFAULT_POLICY, Policy, PolicySchedule, actor_features, feature_layout, features,
                             load_policy)
from sim_core.throws import ThrowSpec, episode_seed, suite_throw
from sim_core.train import TrainOptions, Trainer, decided_before_reward, train

ROOT = Path(__file__).resolve().parents[1]
THROW = ThrowSpec.aimed([0.5, -6.0, 1.6], [0.3, 0.0, 1.3], 1.0)
QUICK = TrainOptions(chart_every=1000, critic_warmup=1, validation=0)   # the actor learns from the 2nd episode on


def npz_bytes(**overrides) -> bytes:
    """A policy file's bytes with some arrays replaced (None = left out)."""
    arrays = {"format": np.array(FORMAT), "version": np.array(FORMAT_VERSION), "features": feature_layout(),
              "rule": np.array([DECISION_INTERVAL, 0.5]),
              "actor": np.zeros((len(DECIDING), N_ACTOR)), "critic": np.zeros((len(DECIDING), N_FEATURES)),
              "meta": np.array("{}")}
    arrays.update(overrides)
    buf = io.BytesIO()
    np.savez(buf, **{k: v for k, v in arrays.items() if v is not None})
    return buf.getvalue()


def test_features_have_the_documented_size_and_range():
    phi = features((3.0, 0.5, 0.2, 0.0, 0.4))
    assert phi.shape == (N_FEATURES,) and phi[0] == 1.0
    assert np.all(phi >= 0) and np.isclose(phi.sum(), 5.0)
    assert np.all(np.isfinite(features((1e6, -5.0, 1e3, 50.0, 1e3))))    # clipped to the grids
    x = actor_features((3.0, 0.5, 0.2, 0.1, 0.4))
    assert x.shape == (N_ACTOR,) and np.allclose(x, [1.0, 0.5, 0.2, 0.1, 3.0 / 8.0, 0.4 / 0.5])


def test_same_seed_gives_identical_policy_bytes(tmp_path):
    a = train(4, seed=3, out=tmp_path / "a.npz", jobs=1, options=QUICK)
    b = train(4, seed=3, out=tmp_path / "b.npz", jobs=2, options=QUICK)
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    assert a.summary["sha256"] == b.summary["sha256"]
    assert not np.array_equal(a.policy.actor, Policy.untrained(QUICK.init_bias).actor)   # it learned something
    c = train(4, seed=4, out=None, jobs=1, options=QUICK)
    assert not np.array_equal(a.policy.actor, c.policy.actor)


def test_saved_policy_round_trips(tmp_path):
    p = Policy(np.arange(2.0 * N_ACTOR).reshape(2, -1), np.ones((2, N_FEATURES)), {"seed": 1})
    p.quantile = 0.7
    q = Policy.load(p.save(tmp_path / "p.npz"))
    assert np.array_equal(q.actor, p.actor) and np.array_equal(q.critic, p.critic) and q.meta == {"seed": 1}
    assert q.quantile == 0.7 and PolicySchedule(q).stay_limit == pytest.approx(np.log(0.3))
    assert q.name.startswith("policy:p.npz#")
    with np.load(tmp_path / "p.npz", allow_pickle=False) as z:     # a plain .npz
        assert sorted(z.files) == sorted(ARRAY_NAMES)


@pytest.mark.parametrize("content, message", [
    (b"this is not a zip file at all", "not a valid .npz"),
    ("truncated", "not a valid .npz"),
    (npz_bytes(version=np.array(1)), "format version 1"),
    (npz_bytes(actor=np.zeros((2, N_ACTOR + 1))), "shape"),
    (npz_bytes(critic=np.zeros((3, N_FEATURES))), "shape"),
    (npz_bytes(actor=np.full((2, N_ACTOR), np.nan)), "non-finite"),
    (npz_bytes(critic=np.full((2, N_FEATURES), np.inf)), "non-finite"),
    (npz_bytes(actor=None), "missing array(s) actor"),
    (npz_bytes(extra=np.zeros(3)), "unexpected array(s) extra"),
    (npz_bytes(format=np.array("something.else")), "format"),
    (npz_bytes(features=np.zeros(5)), "feature layout"),
    (npz_bytes(actor=np.zeros((2, N_ACTOR), np.float32)), "dtype"),
    (npz_bytes(meta=np.array("not json")), "not JSON"),
    (npz_bytes(rule=np.array([0.1, 0.5])), "decides every 0.1 s"),
    (npz_bytes(rule=np.array([DECISION_INTERVAL, 1.5])), "quantile"),
    (npz_bytes(rule=np.array([DECISION_INTERVAL])), "array 'rule'"),
    (npz_bytes(meta=np.array([{"a": 1}], dtype=object)), "not a valid .npz"),      # pickled: refused
])
def test_bad_policy_files_fail_clearly_naming_the_file(tmp_path, content, message):
    path = tmp_path / "bad_policy.npz"
    if content == "truncated":
        good = Policy.untrained().to_bytes()
        content = good[: len(good) // 2]
    path.write_bytes(content)
    with pytest.raises(ValueError) as e:
        Policy.load(path)
    assert str(path) in str(e.value) and message in str(e.value)
    with pytest.raises(ValueError, match="bad_policy.npz"):     # also through the config, never a fallback
        simulate(THROW, CatchConfig(schedule="policy", policy=str(path)))


def test_missing_policy_file_names_it(tmp_path):
    with pytest.raises(ValueError, match="nowhere.npz"):
        load_policy(tmp_path / "nowhere.npz")


def test_bundled_policy_loads_and_is_used_by_the_config():
    p = load_policy("")
    assert p.name.startswith("policy:default.npz#") and p.meta["episodes"] >= 1
    r = simulate(THROW, CatchConfig(schedule="policy"), seed=0)
    assert r.policy == p.name
    assert r.diagnostics["max_external_force"] == 0.0


def test_policy_schedule_plugs_into_simulate():
    eager = Policy.untrained(bias=5.0)                 # moves on at its first decisions
    r = simulate(THROW, seed=0, schedule=PolicySchedule(eager, greedy="argmax"))
    assert [p["phase"] for p in r.phases][:3] == ["ready", "reaching", "adapting"]
    assert r.policy == "policy:untrained"
    assert r.phases[1]["start"] == pytest.approx(r.diagnostics["reaction_time"], abs=0.009)
    assert r.phases[2]["start"] - r.phases[1]["start"] == pytest.approx(0.04, abs=1e-6)   # decision interval
    lazy = simulate(THROW, seed=0, schedule=PolicySchedule(Policy.untrained(-5.0), greedy="argmax"))
    assert {p["phase"] for p in lazy.phases} == {"ready"}                    # never moves on
    assert lazy.diagnostics["reward"] == -20000.0


def test_stochastic_schedule_is_reproducible_and_explores():
    def run(seed):
        s = PolicySchedule(Policy.untrained(-1.0), np.random.default_rng(seed), record=True)
        simulate(THROW, seed=0, schedule=s)
        return [d[3] for d in s.log]
    assert run(1) == run(1)
    assert run(1) != run(2)


def test_shortened_training_episode_sees_the_same_decisions_and_reward():
    def run(stop):
        s = PolicySchedule(Policy.untrained(-1.5), np.random.default_rng(5), record=True)
        ep = Episode(THROW, CatchConfig(), 0, s)
        ep.stop_at_reward = stop
        ep.run()
        return [d for d in s.log if decided_before_reward(ep, d[0])], ep.reward(), ep.data.time
    full, short = run(False), run(True)
    assert full[:2] == short[:2]
    assert short[2] < full[2]


def test_trainer_steps_and_stops_early():
    t = Trainer(episodes=3, seed=2, options=QUICK, jobs=1)
    assert len(t.step()) == 2 and t.done == 2
    assert len(t.step()) == 1 and t.step() == []
    assert t.policy().meta["episodes_done"] == 3


def test_calibration_puts_the_best_quantile_into_the_file():
    options = dataclasses.replace(QUICK, quantiles=(0.3, 0.6), calibration_every=5)
    t = Trainer(episodes=10, seed=2, options=options, jobs=1)
    assert t.total == 10 + 2 * 2                          # 2 calibration throws, each with both quantiles
    while not t.finished:
        t.step()
    table = t.calibration_table()
    assert set(table) == {0.3, 0.6} and t.completed == t.total
    policy = t.policy()
    assert policy.quantile == max(table, key=table.get)
    assert policy.meta["calibration"]["mean_reward"] == {str(q): r for q, r in table.items()}
    assert Trainer(episodes=0, seed=2, options=QUICK).total == 0     # the untrained policy is not calibrated


def test_a_palm_that_meets_the_ball_has_arrived():
    """Suite throw 2025/18 (reach tier): the palm never comes within ARRIVED (5 cm) of its target, yet it
    meets the ball at the interception point. That is an arrival (at contact), not the -20000 of a ball
    that passed."""
    st = suite_throw(2025, 18)
    ep = Episode(st.throw, CatchConfig(), episode_seed(2025, 18))
    r = ep.run()
    assert r.outcome == "caught"
    assert ep.arrival.arrived is not None and ep.arrival.arrived[0] == (ep.meet.start if ep.meet else ep.contact_time)
    assert r.diagnostics["reward"] > 0.0


def test_train_and_eval_commands(tmp_path, capsys):
    out = tmp_path / "p.npz"
    assert main(["train", "--episodes", "2", "--seed", "1", "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["episodes"] == 2 and summary["out"] == str(out) and out.exists()
    assert main(["eval", "--n", "1", "--tier", "reach", "--schedule", "policy", "--policy", str(out),
                 "--quiet"]) == 0
    ev = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert ev["schedule"] == "policy" and ev["policy"].startswith("policy:p.npz#") and ev["n"] == 1
    bad = tmp_path / "broken.npz"
    bad.write_bytes(b"garbage")
    assert main(["eval", "--n", "1", "--schedule", "policy", "--policy", str(bad), "--quiet"]) == 2
    captured = capsys.readouterr()
    assert "broken.npz" in json.loads(captured.out.strip().splitlines()[-1])["error"]
    assert main(["catch", "--suite-seed", "3", "--schedule", "policy", "--policy", str(bad)]) == 2


def checkout_copy(tmp_path) -> Path:
    """A copy of the checkout's sim_core and rigs in ``tmp_path``, its default policy a fresh one that
    records this checkout's fingerprint."""
    for part in ("sim_core", "rigs"):
        shutil.copytree(ROOT / part, tmp_path / part, ignore=shutil.ignore_patterns("__pycache__"))
    fresh = Policy.untrained()
    fresh.meta = {"fingerprint": fingerprint()}
    fresh.save(tmp_path / "rigs/policies/default.npz")
    return tmp_path


def policy_check(root: Path) -> tuple[int, dict, str]:
    """``python -m sim_core policy --check --json`` run in the checkout ``root``: (exit code, JSON, stderr)."""
    p = subprocess.run([sys.executable, "-m", "sim_core", "policy", "--check", "--json"], cwd=root,
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(root)})
    return p.returncode, json.loads(p.stdout.strip().splitlines()[-1]), p.stderr


def test_one_changed_gain_makes_the_policy_stale(tmp_path):
    root = checkout_copy(tmp_path)
    code, out, _ = policy_check(root)
    assert (code, out["stale"], out["changed"]) == (0, False, [])
    gains = root / GAINS
    text, n = re.subn(r"\nreach_at = [0-9.]+", "\nreach_at = 0.7", gains.read_text())    # one gain changed
    assert n == 1
    gains.write_text(text)
    code, out, err = policy_check(root)
    assert (code, out["stale"], out["changed"]) == (1, True, [GAINS])
    assert out["trained_fingerprint"] != out["current_fingerprint"]
    assert GAINS in err and "make policy" in err
    assert check({"fingerprint": fingerprint(root)}, root)["stale"] is False


def test_comments_and_layout_do_not_change_the_fingerprint(tmp_path):
    root = checkout_copy(tmp_path)
    for name in (GAINS, MJCF):
        path = root / name
        comment = "# a comment\n" if name.endswith(".toml") else "<!-- a comment -->\n"
        path.write_text(comment + path.read_text().replace("\n", "\n\n"))
    assert fingerprint(root) == fingerprint()


def test_a_policy_without_fingerprint_is_stale_with_every_input_changed():
    report = check({})
    assert report["stale"] and report["trained_fingerprint"] is None
    assert report["changed"] == list(fingerprint()["inputs"])


def test_policy_command_checks_another_file(tmp_path, capsys):
    path = Policy.untrained().save(tmp_path / "old.npz")              # no fingerprint: stale
    assert main(["policy", "--check", "--policy", str(path)]) == 1
    captured = capsys.readouterr()
    out = json.loads(captured.out.strip().splitlines()[-1])
    assert out["stale"] and out["policy"] == str(path) and out["trained_fingerprint"] is None
    assert f"python -m sim_core train --out {path}" in captured.err
    assert main(["policy", "--policy", str(path)]) == 0                 # without --check: a report only
    capsys.readouterr()
    assert main(["policy", "--check", "--policy", str(tmp_path / "none.npz")]) == 2


def test_training_records_a_validation_table_against_the_fixed_schedule():
    options = dataclasses.replace(QUICK, validation=3, calibration_every=1000)
    assert Trainer(episodes=20, seed=2, options=options).total == 20 + 2 * 2     # one per 10 episodes
    t = Trainer(episodes=30, seed=2, options=options, jobs=1)
    assert t.total == 30 + 2 * 3
    while not t.finished:
        t.step()
    table = t.policy().meta["validation"]
    assert table["throws"] == "suite seed 2024, throws 0-2, whole episodes"
    for kind in ("policy", "fixed"):
        assert sum(table[kind][k] for k in ("caught", "fell", "missed", "declined")) == 3
        assert table[kind]["mean_reward"] is not None


def test_the_fixed_schedule_as_a_policy_moves_on_at_its_thresholds():
    thresholds = {"ready": 0.6, "reaching": 0.3}
    r = simulate(THROW, seed=0, schedule=PolicySchedule(Policy.from_schedule(thresholds, 25.0), greedy="argmax"))
    starts = {p["phase"]: p["start"] for p in r.phases}
    t_int = Episode(THROW, CatchConfig(schedule="fixed"), 0).plan.interception_time
    assert t_int - starts["reaching"] == pytest.approx(0.6, abs=DECISION_INTERVAL)
    assert t_int - starts["adapting"] == pytest.approx(0.3, abs=DECISION_INTERVAL)


def test_learning_that_diverges_is_reported_and_writes_nothing(tmp_path):
    options = dataclasses.replace(QUICK, alpha_critic=1e200, calibration_every=1000)
    with pytest.raises(ValueError, match="diverged"), np.errstate(all="ignore"):
        train(4, seed=3, out=tmp_path / "p.npz", jobs=1, options=options)
    assert not (tmp_path / "p.npz").exists()


def test_bundled_policy_is_not_stale():
    """The bundled policy was trained against this checkout's body, gains, throw suite, features and
    episode code; after a change to any of them, retrain it (the message names the command)."""
    report = check(load_policy("").meta)
    assert not report["stale"], stale_message(report, DEFAULT_POLICY)
