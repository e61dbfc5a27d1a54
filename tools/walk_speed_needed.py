"""How fast would a walking catcher have to be? For the walk-tier throws of the standard suite, the average
speed (m/s, counted from ``[plan] walk_start`` s after release) at which the body would have to walk to
the nearest standing point of the planner's grid from which its standing reach gets to the ball's path in
time; then the share of the throws that could be planned at all at each of a few speeds. Planning only:
no episode is run, so it bounds what any gait with that average speed could catch.

It also gives the share that an ideal sidestep could reach (``sidestep_distance``): a linear inverted
pendulum that starts from the ready stance after the reaction time, never brakes while it speeds up, and
then cruises at the fastest periodic sidestep the legs allow (``fastest_sidestep``). That is an upper
bound on any walking gait of this body, whatever its controller.

    .venv/bin/python tools/walk_speed_needed.py --seed 777 77 2024 --n 200
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sim_core import planner  # noqa: E402
from sim_core.reachability import fastest_sidestep, sidestep_distance, speed_needed, walks  # noqa: E402
from sim_core.skills import load_gains  # noqa: E402
from sim_core.throws import suite_throw  # noqa: E402

SPEEDS = (0.8, 1.05, 1.2, 1.3, 1.5, 2.0)   # m/s


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, nargs="+", default=[777])
    p.add_argument("--n", type=int, default=200, help="walk-tier throws per seed")
    args = p.parse_args(argv)
    walk_start = load_gains()["plan"]["walk_start"]
    throws = [suite_throw(s, i, ("walk",)).throw for s in args.seed for i in range(args.n)]
    need = np.array([speed_needed(throw, walk_start) for throw in throws])
    print(f"{need.size} walk-tier throws (seeds {' '.join(map(str, args.seed))}), walk_start {walk_start} s")
    for v in SPEEDS:
        print(f"  average speed {v:.2f} m/s: {100 * np.mean(need <= v):5.1f} % could be planned")
    print(f"  median speed needed: {np.median(need):.2f} m/s")
    print(f"an ideal sidestep (sidestep_distance; fastest periodic sidestep at 0.27 s a step: "
          f"{fastest_sidestep(0.27):.2f} m/s, at 0.22 s: {fastest_sidestep(0.22):.2f} m/s) could reach:")
    lean = (planner.LEAN_REACH, planner.LEAN_BEHIND)
    reachable = {arm: [walks(throw, *arm) for throw in throws] for arm in ((planner.REACH, 0.0), lean)}
    for label, arm, kw in (
            ("standing reach at the end", (planner.REACH, 0.0), {}),
            ("with the full lean at the end", lean, {}),
            ("the same, 0.22 s a step", lean, {"step": 0.22}),
            ("the same, feet 0.5 m apart at the start", lean, {"step": 0.22, "half_stance": 0.25}),
            ("the same, no reaction time", lean, {"step": 0.22, "half_stance": 0.25, "reaction": 0.0})):
        share = np.mean([any(d <= sidestep_distance(t, **kw) for d, t in points) for points in reachable[arm]])
        print(f"  {label}: {100 * share:5.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
