"""Docs charts of the timing policy (thesis Figs. 6.1 and 6.2, and the learning curve) as PNGs in docs/img/.

    python -m sim_core train --episodes 600 --seed 1 --jobs 2 --out /tmp/policy.npz --log /tmp/train_log.json
    python tools/figures/policy_charts.py --log /tmp/train_log.json --policy rigs/policies/default.npz --out docs/img

(``make figures`` does both.)

Writes policy_learning_curve.png (training reward, running mean over 25 episodes, with the fixed schedule's
mean reward on the same training throws), policy_phases_training.png (time in each phase for every 20th
training episode, rerun to its end with the weights it had) and policy_phases_trained.png (time in each phase over 30
throws of the trained policy, suite seed --trial-seed, throws the planner declines skipped). The catching
phase is drawn up to 0.3 s after contact (the give; the rest of an episode is holding). Drawn with
matplotlib (requirements/docs.txt), which is not part of the extension.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections import Counter

import matplotlib
import numpy as np

matplotlib.use("Agg")                     # files only, no display
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

from sim_core.config import CatchConfig  # noqa: E402
from sim_core.episode import Episode, simulate  # noqa: E402
from sim_core.planner import FixedSchedule, plan  # noqa: E402
from sim_core.policy import policy_schedule  # noqa: E402
from sim_core.skills import load_gains  # noqa: E402
from sim_core.throws import TIERS, episode_seed, suite_throw  # noqa: E402
from sim_core.train import run_episode, training_body, training_config  # noqa: E402

PHASE_KEYS = ["ready", "reaching", "adapting", "catching"]
PHASE_COLOURS = {"ready": "#56b4e9", "reaching": "#e69f00", "adapting": "#009e73", "catching": "#cc79a7"}
TRAINED_COLOUR, FIXED_COLOUR = "#0072b2", "#d55e00"
CATCHING_SHOWN = 0.3     # s of the catching phase drawn
SIZE = (10.0, 5.2)       # inches at 100 dpi: 1000 x 520 px


def stacked_bars(path: str, bars: list[dict], labels: list[str], title: str, x_label: str) -> None:
    """One bar per dict of ``bars`` ({phase: seconds}), stacked in PHASE_KEYS order; PNG at ``path``."""
    fig, ax = plt.subplots(figsize=SIZE)
    x = np.arange(len(bars))
    base = np.zeros(len(bars))
    for k in PHASE_KEYS:
        v = np.array([b.get(k, 0.0) for b in bars])
        ax.bar(x, v, bottom=base, width=0.76, color=PHASE_COLOURS[k], label=k)
        base += v
    every = max(1, int(np.ceil(len(bars) / 25)))
    ax.set_xticks(x[::every], labels[::every])
    ax.set(title=title, xlabel=x_label, ylabel="seconds after release", xlim=(-0.6, len(bars) - 0.4))
    ax.legend(ncols=len(PHASE_KEYS), loc="upper center", bbox_to_anchor=(0.5, -0.13), frameon=False)
    _save(fig, path)


def learning_curve(path: str, running: np.ndarray, fixed: float) -> None:
    """The running mean of the training reward per episode, and the fixed schedule's mean as a line."""
    fig, ax = plt.subplots(figsize=SIZE)
    ax.plot(np.arange(1, running.size + 1), running, color=TRAINED_COLOUR, label="trained policy (running mean of 25)")
    ax.axhline(fixed, color=FIXED_COLOUR, linestyle="--", label=f"fixed schedule ({fixed:.0f})")
    ax.set(title="Learning curve: terminal reward per training episode", xlabel="training episode",
           ylabel="reward", ylim=(-20000, 1000), xlim=(1, running.size))
    ax.grid(axis="y", alpha=0.3)
    ax.legend(loc="lower right")
    _save(fig, path)


def _save(fig, path: str) -> None:
    """Write ``fig`` as a PNG (100 dpi) and close it."""
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def bar_of(phase_time: dict) -> dict:
    """Phase durations (s) for a bar, catching clipped to CATCHING_SHOWN."""
    bar = {k: float(phase_time.get(k, 0.0)) for k in PHASE_KEYS}
    bar["catching"] = min(bar["catching"], CATCHING_SHOWN)
    return bar


def fixed_rewards(log: dict, n: int) -> list[float]:
    """Terminal rewards of the fixed schedule on the first ``n`` training throws (the same bodies and
    reaction seeds)."""
    seed = log["summary"]["seed"]
    tiers = tuple(log["summary"]["options"]["tiers"])
    out = []
    for e in log["history"][:n]:
        st = suite_throw(seed, e["index"], tiers, body=training_body(e["index"]))
        fixed = FixedSchedule(**load_gains()["schedule"])
        ep = Episode(st.throw, training_config(e["index"]), episode_seed(seed, e["index"]), fixed)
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
    learning_curve(os.path.join(a.out, "policy_learning_curve.png"), running, fixed)

    sampled = [e for e in hist if "actor" in e]
    reruns = [rerun(log, e) for e in sampled]
    stacked_bars(os.path.join(a.out, "policy_phases_training.png"), [bar_of(r["phase_time"]) for r in reruns],
                 [str(e["n"] + 1) for e in sampled], "Phases during learning (every 20th episode)",
                 "training episode")

    runs = trials(a.policy, a.trial_seed, 30)
    stacked_bars(os.path.join(a.out, "policy_phases_trained.png"), [bar_of(pt) for pt, _, _ in runs],
                 [str(i + 1) for i in range(len(runs))], "Phases of the trained policy (30 throws)", "throw")
    caught = sum(o == "caught" for _, o, _ in runs)
    print(json.dumps({"fixed_mean_reward_on_training_throws": round(fixed, 1),
                      "trained_last_100_mean_reward": round(float(rewards[-100:].mean()), 1),
                      "trials": len(runs), "trials_caught": caught, "out": a.out}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
