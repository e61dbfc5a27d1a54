"""How fast would a walking catcher have to be? For the walk-tier throws of the standard suite, the average
speed (m/s, counted from ``[plan] walk_start`` s after release) at which the body would have to walk to
the nearest standing point of the planner's grid from which its standing reach gets to the ball's path in
time; then the share of the throws that could be planned at all at each of a few speeds. Planning only:
no episode is run, so it bounds what any gait with that average speed could catch.

    .venv/bin/python tools/walk_speed_needed.py --seed 777 77 2024 --n 200
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sim_core import planner  # noqa: E402
from sim_core.config import CatchConfig  # noqa: E402
from sim_core.skills import load_gains  # noqa: E402
from sim_core.throws import suite_throw  # noqa: E402

SPEEDS = (0.8, 1.05, 1.2, 1.3, 1.5, 2.0)   # m/s


def speed_needed(throw, walk_start: float) -> float:
    """The lowest average walking speed m/s that makes ``throw`` plannable (0 when standing or a lunge
    will do, inf when no standing point of the grid reaches it)."""
    times = np.arange(planner.EARLIEST, planner.path_end(throw, CatchConfig().max_time), 0.005)
    path = throw.position(times)
    strategy = planner.choose_strategy(throw)
    lateral = np.array([1.0 if throw.position(throw.time_at_plane(0.0))[0] > 0 else -1.0, 0.0, 0.0])
    best = np.inf
    for kind, shift, reach, behind, ready in planner.body_moves(strategy, lateral, 0.0, 1.0):
        soon_enough = times >= (ready if kind == "lunge" else 0.0)
        ok = planner.reachable(path, strategy, shift, reach, behind)[0] & soon_enough
        if not ok.any():
            continue
        if kind != "walk":
            return 0.0
        latest = float(times[ok].max())
        if latest > walk_start:
            best = min(best, ready / (latest - walk_start))     # ready = the walk's length at 1 m/s
    return best


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, nargs="+", default=[777])
    p.add_argument("--n", type=int, default=200, help="walk-tier throws per seed")
    args = p.parse_args(argv)
    walk_start = load_gains()["plan"]["walk_start"]
    need = np.array([speed_needed(suite_throw(s, i, ("walk",)).throw, walk_start)
                     for s in args.seed for i in range(args.n)])
    print(f"{need.size} walk-tier throws (seeds {' '.join(map(str, args.seed))}), walk_start {walk_start} s")
    for v in SPEEDS:
        print(f"  average speed {v:.2f} m/s: {100 * np.mean(need <= v):5.1f} % could be planned")
    print(f"  median speed needed: {np.median(need):.2f} m/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
