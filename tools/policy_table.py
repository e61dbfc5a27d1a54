"""The results table of docs/policy.md: trained policy vs fixed schedule on held-out suite seeds.

    python tools/policy_table.py --seed 51413 [62524 ...] --n 150 [--policy rigs/policies/default.npz] [--jobs 1]

Trains nothing. Runs the same ``n`` throws of the standard suite (suite seed ``--seed``, the same reaction
times) with each schedule, exactly as ``python -m sim_core eval --n N --seed S --schedule ...`` does, and
prints the markdown table (stdout) and one JSON line with the figures (last line). With several seeds the
table pools their throws (n per seed) and adds each seed's caught count and mean reward; the last rows
give the trained-minus-fixed reward difference per throw (mean and standard error: paired, the same
throws). Re-run it after retraining the policy (for example when the simulation changed).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from sim_core.config import CatchConfig  # noqa: E402
from sim_core.evaluate import run_one, summarise  # noqa: E402
from sim_core.policy import DEFAULT_POLICY, load_policy  # noqa: E402
from sim_core.throws import TIERS  # noqa: E402

FAILED = -20000.0


def run(config: CatchConfig, seed: int, n: int, jobs: int) -> tuple[dict, list[dict]]:
    """eval's summary and the per-episode dicts of ``n`` suite throws of ``seed`` under ``config``."""
    args = [(seed, i, TIERS, config, None) for i in range(n)]
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            episodes = list(pool.map(run_one, args))
    else:
        episodes = [run_one(a) for a in args]
    return summarise(episodes), episodes


def caught(episodes: list[dict]) -> int:
    """How many of ``episodes`` (eval's per-episode dicts) were caught."""
    return sum(e["outcome"] == "caught" for e in episodes)


def column(summary: dict, episodes: list[dict], per_seed: dict | None = None) -> dict:
    """The table's figures of one schedule (``per_seed``: {seed: (caught, mean reward)}, when pooled)."""
    tiers = {t: [e for e in episodes if e["tier"] == t] for t in TIERS}
    played = [e for e in episodes if e["reward"] is not None]
    return {
        "n": len(episodes), "caught": caught(episodes),
        "caught_by_tier": {t: caught(es) for t, es in tiers.items()},
        "declined_by_tier": {t: sum(e["outcome"] == "declined" for e in es) for t, es in tiers.items()},
        "tier_n": {t: len(es) for t, es in tiers.items()},
        "missed": sum(e["outcome"] == "missed" for e in episodes),
        "fell": sum(e["outcome"] == "fell" for e in episodes),
        "not_declined": len(played),
        "arrived": sum(e["reward"] != FAILED for e in played),
        "mean_reward": summary["mean_reward"],
        "phase_distribution": summary["phase_distribution"],
        "max_external_force": summary["max_external_force"],
        "per_seed": per_seed or {},
        "rewards": [e["reward"] for e in played],
    }


def table(cols: dict) -> str:
    """Markdown table, one column per schedule (the best caught count and mean reward in bold)."""
    names = list(cols)
    best_caught = max(c["caught"] for c in cols.values())
    best_reward = max(c["mean_reward"] for c in cols.values())

    def bold(text, flag):
        return f"**{text}**" if flag else text

    def pct(a, b):
        return f"{100.0 * a / b:.1f} %" if b else "-"

    c0 = cols[names[0]]
    rows = [["", *names]]
    rows.append([f"caught (all {c0['n']})",
                 *[bold(f"{c['caught']} ({pct(c['caught'], c['n'])})", c["caught"] == best_caught)
                   for c in cols.values()]])
    for t in TIERS:
        k = c0["tier_n"][t]
        if all(c["declined_by_tier"][t] == k for c in cols.values()):
            rows.append([f"{t} tier ({k})", *["all declined"] * len(cols)])
        else:
            rows.append([f"caught, {t} tier ({k})", *[f"{c['caught_by_tier'][t]} ({pct(c['caught_by_tier'][t], k)})"
                                                      for c in cols.values()]])
    rows.append(["missed / fell", *[f"{c['missed']} / {c['fell']}" for c in cols.values()]])
    rows.append([f"hands on time (arrival before the ball, of the {c0['not_declined']} not declined)",
                 *[pct(c["arrived"], c["not_declined"]) for c in cols.values()]])
    rows.append([f"mean terminal reward (thesis 5.3.3, the {c0['not_declined']} not declined)",
                 *[bold(f"{c['mean_reward']:.0f}", c["mean_reward"] == best_reward) for c in cols.values()]])
    for seed in c0["per_seed"] if len(c0["per_seed"]) > 1 else ():
        rows.append([f"suite seed {seed}: caught / mean terminal reward",
                     *[f"{c['per_seed'][seed][0]} / {c['per_seed'][seed][1]:.0f}" for c in cols.values()]])
    diff = np.subtract(cols[names[0]]["rewards"], cols[names[1]]["rewards"])
    rows.append([f"{names[0]} minus {names[1]}, reward per throw (mean +- standard error)",
                 f"{diff.mean():+.0f} +- {diff.std(ddof=1) / np.sqrt(diff.size):.0f}", *[""] * (len(cols) - 1)])
    rows.append(["time in ready / reaching / adapting / catching",
                 *[" / ".join(f"{100 * c['phase_distribution'][p]:.0f}" for p in
                              ("ready", "reaching", "adapting", "catching")) + " %" for c in cols.values()]])
    rows.append(["largest external force on the character",
                 *[f"{c['max_external_force']:g} N" for c in cols.values()]])
    lines = ["| " + " | ".join(r) + " |" for r in rows]
    lines.insert(1, "|" + "---|" * (len(names) + 1))
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seed", type=int, nargs="+", default=[51413], help="suite seed(s) of the throws (held out)")
    p.add_argument("--n", type=int, default=150)
    p.add_argument("--policy", default=str(DEFAULT_POLICY), help="the trained policy file")
    p.add_argument("--jobs", type=int, default=1, help="worker processes")
    a = p.parse_args(argv)
    load_policy(a.policy)                                     # a bad file fails here, naming it
    configs = {"trained policy": CatchConfig(schedule="policy", policy=a.policy),
               "fixed schedule": CatchConfig(schedule="fixed")}
    cols = {}
    for name, config in configs.items():
        print(f"{name} ...", file=sys.stderr, flush=True)
        runs = {seed: run(config, seed, a.n, a.jobs) for seed in a.seed}
        episodes = [e for _, es in runs.values() for e in es]
        cols[name] = column(summarise(episodes), episodes,
                            {seed: (caught(es), summary["mean_reward"]) for seed, (summary, es) in runs.items()})
    print(table(cols))
    diff = np.subtract(cols["trained policy"]["rewards"], cols["fixed schedule"]["rewards"])
    print(json.dumps({"seed": a.seed, "n": a.n, "policy": load_policy(a.policy).name,
                      "reward_difference": {"mean": round(float(diff.mean()), 3),
                                            "standard_error": round(float(diff.std(ddof=1) / np.sqrt(diff.size)), 3)},
                      **{k.split()[0]: {"caught": c["caught"], "fell": c["fell"],
                                        "mean_reward": round(c["mean_reward"], 1), "arrived": c["arrived"],
                                        "not_declined": c["not_declined"],
                                        "per_seed": {str(sd): list(v) for sd, v in c["per_seed"].items()}}
                         for k, c in cols.items()}}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
