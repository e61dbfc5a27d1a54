"""Docs charts of the timing policy (thesis Figs. 6.1 and 6.2, and the learning curve) as PNGs in docs/img/.

    python -m sim_core train --episodes 600 --seed 1 --out rigs/policies/default.npz --log /tmp/train_log.json
    python tools/policy_charts.py --log /tmp/train_log.json --policy rigs/policies/default.npz --out docs/img

Writes policy_learning_curve.png (training reward, running mean over 25 episodes, with the fixed schedule's
mean reward on the same training throws), policy_phases_training.png (time in each phase for every 20th
training episode, rerun to its end with the weights it had) and policy_phases_trained.png (time in each phase over 30
throws of the trained policy, suite seed --trial-seed, throws the planner declines skipped). The catching
phase is drawn up to 0.3 s after contact (the give; the rest of an episode is holding). Not part of the
runtime: it uses tools/png_chart.py.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections import Counter

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from png_chart import line_chart, stacked_bars  # noqa: E402

from sim_core.config import CatchConfig  # noqa: E402
from sim_core.episode import Episode, simulate  # noqa: E402
from sim_core.planner import FixedSchedule, plan  # noqa: E402
from sim_core.policy import policy_schedule  # noqa: E402
from sim_core.skills import load_gains  # noqa: E402
from sim_core.throws import TIERS, episode_seed, suite_throw  # noqa: E402
from sim_core.train import run_episode  # noqa: E402

PHASE_KEYS = ["ready", "reaching", "adapting", "catching"]
CATCHING_SHOWN = 0.3     # s of the catching phase drawn


def bar_of(phase_time: dict) -> dict:
    """Phase durations (s) for a bar, catching clipped to CATCHING_SHOWN."""
    bar = {k: float(phase_time.get(k, 0.0)) for k in PHASE_KEYS}
    bar["catching"] = min(bar["catching"], CATCHING_SHOWN)
    return bar


def fixed_rewards(log: dict, n: int) -> list[float]:
    """Terminal rewards of the fixed schedule on the first ``n`` training throws (same reaction seeds)."""
    seed = log["summary"]["seed"]
    tiers = tuple(log["summary"]["options"]["tiers"])
    out = []
    for e in log["history"][:n]:
        st = suite_throw(seed, e["index"], tiers)
        fixed = FixedSchedule(**load_gains()["schedule"])
        ep = Episode(st.throw, CatchConfig(), episode_seed(seed, e["index"]), fixed)
        ep.stop_at_reward = True
        ep.run()
        out.append(ep.reward())
    return out


def rerun(log: dict, entry: dict) -> dict:
    """Training episode ``entry`` run again to its end with the weights it was trained with (the same
    exploration draws, so the same decisions until its reward was known); run_episode's dict."""
    s = log["summary"]
    job = (s["seed"], entry["index"], tuple(s["options"]["tiers"]), np.array(entry["actor"]),
           (s["seed"], entry["n"], 1), True)
    out = run_episode(job)
    assert out["reward"] == entry["reward"], "the rerun differs from the training episode"
    return out


def trials(policy: str, seed: int, n: int) -> list[tuple[dict, str, str]]:
    """(phase_time, outcome, tier) of the first ``n`` undeclined throws of suite seed ``seed``."""
    out, i = [], 0
    while len(out) < n:
        st = suite_throw(seed, i, TIERS)
        if not plan(st.throw, CatchConfig()).declined:
            r = simulate(st.throw, CatchConfig(), seed=episode_seed(seed, i), schedule=policy_schedule(policy))
            pt = Counter()
            for p in r.phases:
                pt[p["phase"]] += p["end"] - p["start"]
            out.append((dict(pt), r.outcome, st.tier))
        i += 1
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--log", required=True, help="JSON written by python -m sim_core train --log")
    p.add_argument("--policy", required=True, help="the trained policy file")
    p.add_argument("--out", default="docs/img")
    p.add_argument("--trial-seed", type=int, default=2024, help="suite seed of the 30 trials (held out)")
    p.add_argument("--fixed-n", type=int, default=200, help="training throws the fixed schedule is run on")
    a = p.parse_args(argv)
    with open(a.log) as f:
        log = json.load(f)
    hist = log["history"]
    os.makedirs(a.out, exist_ok=True)

    rewards = np.array([e["reward"] for e in hist])
    w = 25
    running = np.array([rewards[max(0, i - w + 1):i + 1].mean() for i in range(len(rewards))])
    fixed = float(np.mean(fixed_rewards(log, min(a.fixed_n, len(hist)))))
    line_chart(os.path.join(a.out, "policy_learning_curve.png"),
               [("trained policy (running mean of 25)", running, (0, 114, 178))],
               "Learning curve: terminal reward per training episode", "reward", "training episode",
               (-20000, 1000), hlines=[(fixed, "fixed schedule", (213, 94, 0))])

    sampled = [e for e in hist if "actor" in e]
    reruns = [rerun(log, e) for e in sampled]
    stacked_bars(os.path.join(a.out, "policy_phases_training.png"), [bar_of(r["phase_time"]) for r in reruns],
                 [str(e["n"] + 1) for e in sampled], "Phases during learning (every 20th episode)",
                 "seconds after release", PHASE_KEYS, x_label="training episode")

    runs = trials(a.policy, a.trial_seed, 30)
    stacked_bars(os.path.join(a.out, "policy_phases_trained.png"), [bar_of(pt) for pt, _, _ in runs],
                 [str(i + 1) for i in range(len(runs))], "Phases of the trained policy (30 throws)",
                 "seconds after release", PHASE_KEYS, x_label="throw")
    caught = sum(o == "caught" for _, o, _ in runs)
    print(json.dumps({"fixed_mean_reward_on_training_throws": round(fixed, 1),
                      "trained_last_100_mean_reward": round(float(rewards[-100:].mean()), 1),
                      "trials": len(runs), "trials_caught": caught, "out": a.out}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
