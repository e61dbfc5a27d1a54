"""Evaluation over the standard throw suite: rates overall and per tier, phase use, reward, honesty, and
the realism measures of the catches against people's (sim_core/realism.py)."""

from __future__ import annotations

import sys
from collections import Counter, defaultdict
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np

from . import realism
from .config import CatchConfig
from .episode import simulate
from .result import PHASES
from .throws import TIERS, episode_seed, suite_throw


def run_one(args: tuple) -> dict:
    """Simulate suite throw ``index`` of ``seed`` (a picklable job for worker processes). Its frames are
    recorded at realism.MEASURE_FPS at least, for the realism measures (the frame rate changes no
    outcome; it splits the stepping differently, so hand_travel, sampled at single steps, may differ in
    its fourth decimal)."""
    seed, index, tiers, config, gains = args
    config = replace(config, fps=max(config.fps, realism.MEASURE_FPS))
    st = suite_throw(seed, index, tiers, body=config.body)
    r = simulate(st.throw, config, seed=episode_seed(seed, index), gains=gains)
    phase_time = Counter()
    for p in r.phases:
        phase_time[p["phase"]] += p["end"] - p["start"]
    return {"tier": st.tier, "outcome": r.outcome, "strategy": r.strategy, "reason": r.reason,
            "reward": r.diagnostics["reward"], "phase_time": dict(phase_time),
            "max_external_force": r.diagnostics["max_external_force"],
            "max_torque_fraction": r.diagnostics["max_torque_fraction"],
            "peak_hand_force": r.diagnostics["peak_hand_force"],
            "peak_give_force": r.diagnostics["peak_give_force"], "f_max": r.diagnostics["f_max"],
            "peak_within_bound": r.diagnostics["peak_within_bound"],
            "travel_within_bound": r.diagnostics["travel_within_bound"],
            "hand_travel": r.diagnostics["hand_travel"], "stopping_distance": r.diagnostics["stopping_distance"],
            "steps": r.diagnostics["steps"], "mean_stance_slip": r.diagnostics["mean_stance_slip"],
            "sim_seconds": r.diagnostics["sim_seconds"], "wall_seconds": r.diagnostics["wall_seconds"],
            "realism": realism.episode_measures(r)}


def evaluate(n: int, seed: int, tiers=TIERS, config: CatchConfig = CatchConfig(), jobs: int = 1,
             progress=None, gains: dict | None = None) -> dict:
    """Run ``n`` suite throws and summarise them as the ``eval --json`` object of the design sketch.
    ``gains`` replaces the gains file (for tuning)."""
    jobs_args = [(seed, i, tuple(tiers), config, gains) for i in range(n)]
    episodes = list(_progress(map_jobs(run_one, jobs_args, jobs), n, progress))
    return summarise(episodes)


def map_jobs(fn, items: list, jobs: int = 1):
    """``fn`` over ``items``, yielding the results in order, from ``jobs`` worker processes (1: this one).
    ``fn`` and the items must be picklable; each result depends only on its item, so the number of
    workers changes no result."""
    if jobs <= 1:
        yield from map(fn, items)
        return
    with ProcessPoolExecutor(jobs) as pool:
        yield from pool.map(fn, items)


def _progress(it, n, progress):
    for i, e in enumerate(it, 1):
        if progress:
            progress(i, n, e)
        yield e


def rates(episodes: list[dict]) -> dict:
    count = Counter(e["outcome"] for e in episodes)
    n = max(len(episodes), 1)
    return {"n": len(episodes), "catch_rate": count["caught"] / n, "fall_rate": count["fell"] / n,
            "miss_rate": count["missed"] / n, "decline_rate": count["declined"] / n}


def summarise(episodes: list[dict]) -> dict:
    """Aggregate per-episode dicts from ``run_one``."""
    out = rates(episodes)
    by_tier = defaultdict(list)
    for e in episodes:
        by_tier[e["tier"]].append(e)
    out["by_tier"] = {t: rates(es) for t, es in by_tier.items()}
    total = Counter()
    for e in episodes:
        total.update(e["phase_time"])
    span = sum(total.values()) or 1.0
    out["phase_distribution"] = {p: round(total[p] / span, 4) for p in PHASES}
    rewards = [e["reward"] for e in episodes if e["reward"] is not None]
    out["mean_reward"] = float(np.mean(rewards)) if rewards else None
    out["max_external_force"] = max((e["max_external_force"] for e in episodes), default=0.0)
    out["max_torque_fraction"] = max((e["max_torque_fraction"] for e in episodes), default=0.0)
    stepped = [e["mean_stance_slip"] for e in episodes if e["steps"]]
    out["mean_stance_slip"] = float(np.mean(stepped)) if stepped else 0.0     # m, over episodes that stepped
    caught = [e for e in episodes if e["outcome"] == "caught"]
    if caught:
        out["median_peak_hand_force"] = float(np.median([e["peak_hand_force"] for e in caught]))
        out["median_peak_over_f_max"] = float(np.median([e["peak_hand_force"] / e["f_max"] for e in caught]))
        out["share_peak_within_1.5_f_max"] = float(np.mean([e["peak_within_bound"] for e in caught]))
        # the same once the impact is over: the give's own force (grasp.IMPACT_TIME)
        out["median_peak_give_force"] = float(np.median([e["peak_give_force"] for e in caught]))
        out["share_give_within_1.5_f_max"] = float(np.mean([e["peak_give_force"] <= 1.5 * e["f_max"]
                                                            for e in caught]))
        ratio = [e["hand_travel"] / e["stopping_distance"] for e in caught if e["stopping_distance"]]
        out["median_travel_over_stopping_distance"] = float(np.median(ratio)) if ratio else None
        out["share_travel_within_30pct"] = float(np.mean([e["travel_within_bound"] for e in caught]))
    out["realism"] = realism.summarise([e["realism"] for e in caught])       # how people catch, over catches
    sim = sum(e["sim_seconds"] for e in episodes)
    wall = sum(e["wall_seconds"] for e in episodes)
    out["realtime_factor"] = round(sim / wall, 2) if wall else None
    out["failures"] = [{k: e[k] for k in ("tier", "outcome", "strategy", "reason")}
                       for e in episodes if e["outcome"] != "caught"][:20]
    return out


def progress_bar(i: int, n: int, text: str, width: int = 30) -> None:
    """Draw step ``i`` of ``n`` as a one-line progress bar on stderr, followed by ``text``."""
    done = int(width * i / n)
    sys.stderr.write(f"\r[{'#' * done}{'.' * (width - done)}] {i}/{n} {text}")
    if i == n:
        sys.stderr.write("\n")
    sys.stderr.flush()


def print_progress(i: int, n: int, episode: dict) -> None:
    """Progress of an evaluation: the bar and the last episode's outcome."""
    progress_bar(i, n, f"{episode['outcome']:<8}")
