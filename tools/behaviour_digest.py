"""Fingerprint of the simulation's behaviour, to check that a restructuring changes nothing.

    python tools/behaviour_digest.py --out before.json          # the reference
    python tools/behaviour_digest.py --out after.json --against before.json

Simulates the first ``--n`` throws of each standard-suite seed (all tiers, the default schedule), ``--walks``
walks to random targets and hurried walks to catch standing points, and one stand, and the eval and walk-eval JSON
of the same throws. For each episode it records a SHA-256 of every result array and of the summary JSON,
with the wall-clock fields removed. With
``--against`` it prints the episodes that differ and exits 1 if any does.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim_core.config import CatchConfig  # noqa: E402
from sim_core.episode import simulate  # noqa: E402
from sim_core.evaluate import evaluate  # noqa: E402
from sim_core.throws import episode_seed, suite_throw  # noqa: E402
from sim_core.walking import catch_walk_targets, evaluate_walks, random_targets, walk_to  # noqa: E402

WALL_CLOCK = ("wall", "realtime_factor")   # parts of the names of fields that depend on the wall clock


def without_wall(o):
    """``o`` (a JSON-like object) with every wall-clock field removed, at any depth."""
    if isinstance(o, dict):
        return {k: without_wall(v) for k, v in o.items() if not any(w in k for w in WALL_CLOCK)}
    if isinstance(o, list):
        return [without_wall(v) for v in o]
    return o


def json_digest(o) -> str:
    """SHA-256 (hex, 16 digits) of a JSON-like object without its wall-clock fields."""
    text = json.dumps(without_wall(o), sort_keys=True, default=lambda v: np.asarray(v).tolist())
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def digest(result) -> dict:
    """SHA-256 (hex, 16 digits) of each array of an EpisodeResult and of its summary without wall time."""
    out = {k: hashlib.sha256(np.ascontiguousarray(getattr(result, k)).tobytes()).hexdigest()[:16]
           for k in result.ARRAYS}
    out["summary"] = json_digest(result.summary())
    out["outcome"] = result.outcome
    return out


def run(seeds: list[int], n: int, walks: int) -> dict:
    """The digests of every episode, keyed by a readable name."""
    out = {}
    for seed in seeds:
        for i in range(n):
            st = suite_throw(seed, i)
            out[f"catch {seed}:{i}"] = digest(simulate(st.throw, CatchConfig(), seed=episode_seed(seed, i)))
            print(f"catch {seed}:{i}", out[f"catch {seed}:{i}"]["outcome"], file=sys.stderr)
    rng = np.random.default_rng(4242)
    for k, (target, heading) in enumerate(random_targets(rng, walks, with_heading=True)):
        out[f"walk {k}"] = digest(walk_to(target, heading))
    for k, target in enumerate(catch_walk_targets(np.random.default_rng(4343), walks)):
        out[f"hurry {k}"] = digest(walk_to(target, max_time=3.0, hurry=True))
    out["stand"] = digest(walk_to(None, max_time=2.0))
    for seed in seeds:
        out[f"eval {seed}"] = json_digest(evaluate(n, seed))
    out["walk eval"] = json_digest(evaluate_walks(walks, 4444, with_heading=True))
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, nargs="+", default=[777, 2024, 31337])
    p.add_argument("--n", type=int, default=20, help="throws per seed")
    p.add_argument("--walks", type=int, default=3, help="walks and hurried walks each")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--against", type=Path, help="an earlier --out to compare with")
    a = p.parse_args()
    now = run(a.seeds, a.n, a.walks)
    a.out.write_text(json.dumps(now, indent=1, sort_keys=True))
    if a.against is None:
        print(f"{len(now)} episodes digested into {a.out}")
        return 0
    before = json.loads(a.against.read_text())
    differ = [k for k in sorted(set(before) | set(now)) if before.get(k) != now.get(k)]
    for k in differ:
        print(f"differs: {k}: {before.get(k)} -> {now.get(k)}")
    print(f"{len(now) - len(differ)} of {len(now)} episodes identical")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
