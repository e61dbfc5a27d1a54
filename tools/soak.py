"""Soak test: many takes generated in one Blender process, to show memory levels off.

    python tools/soak.py [--takes 300] [--every 25] [--keep N] [--json]

Starts the bpy module with Catch Motion (``tools/bpy_bootstrap.py``), adds the bundled catcher and runs
Generate Catch ``--takes`` times, moving the thrower along a fixed sequence of places (so every take is a
new throw, and the run is the same every time). Every take stays in the file (its action, ball and
markers), so memory grows by the size of a take; with ``--keep N`` only the newest N takes are kept (older
ones deleted as an animator would), and memory must level off. Every ``--every`` takes it prints, to
stderr, the process's resident memory (RSS, MB), its growth since the first report, the data-block counts
(actions, objects, meshes) and the takes' outcomes so far. The last line of stdout is one JSON object:
``takes``, ``kept`` (takes in the file at the end), ``reports``
(list of {take, rss_mb, actions, objects, meshes, seconds}), ``rss_growth_mb`` (last report minus the first),
``rss_growth_last_half_mb`` (over the second half of the reports), ``outcomes`` (outcome -> count).

Not part of the test suite: 300 takes take several minutes.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections import Counter

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy_bootstrap  # noqa: E402  (next to this file)

# Thrower offsets (x, y) m from its default place, cycled: a small grid of throws the catcher can reach.
THROWER_SHIFTS = tuple((dx, dy) for dy in (0.0, -1.0, 1.0) for dx in (-1.0, -0.5, 0.0, 0.5, 1.0))


def rss_mb() -> float:
    """The process's resident memory in MB (Linux /proc; the peak from getrusage elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        import resource
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak / (2**20 if sys.platform == "darwin" else 2**10)


def report(bpy, take: int, t0: float) -> dict:
    """Memory and data-block counts after ``take`` takes."""
    data = bpy.data
    return {"take": take, "rss_mb": round(rss_mb(), 1), "actions": len(data.actions),
            "objects": len(data.objects), "meshes": len(data.meshes),
            "seconds": round(time.perf_counter() - t0, 1)}


def discard_take(bpy, name: str) -> None:
    """Delete the take ``name`` as an animator would: its action, its ball (object, mesh, action), markers."""
    data = bpy.data
    ball = data.objects.get(f"Ball.{name}")
    if ball is not None:
        mesh = ball.data
        data.objects.remove(ball)
        if mesh is not None and mesh.users == 0:
            data.meshes.remove(mesh)
    for action_name in (name, f"Ball.{name}"):
        if action_name in data.actions:
            data.actions.remove(data.actions[action_name])
    markers = bpy.context.scene.timeline_markers
    for marker in [m for m in markers if m.name.startswith(f"{name} ")]:
        markers.remove(marker)


def soak(bpy, takes: int, every: int, keep: int | None = None) -> dict:
    """Generate ``takes`` takes on one catcher, keeping all or only the newest ``keep``; the figures
    described in the module docstring."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.catch_motion.add_catcher()
    arm = bpy.context.view_layer.objects.active
    thrower = bpy.context.scene.catch_motion.thrower
    home = thrower.location.copy()
    outcomes, names = Counter(), []
    t0 = time.perf_counter()
    reports = [report(bpy, 0, t0)]
    for i in range(1, takes + 1):
        dx, dy = THROWER_SHIFTS[i % len(THROWER_SHIFTS)]
        thrower.location = (home.x + dx, home.y + dy, home.z)
        if bpy.ops.catch_motion.generate() != {'FINISHED'}:
            raise RuntimeError(f"Generate Catch did not finish at take {i}")
        action = arm.animation_data.action
        outcomes[json.loads(action["catch_motion_result"])["outcome"]] += 1
        names.append(action.name)
        while keep is not None and len(names) > keep:
            discard_take(bpy, names.pop(0))
        if i % every == 0 or i == takes:
            reports.append(report(bpy, i, t0))
            r, first = reports[-1], reports[1] if len(reports) > 1 else reports[0]
            print(f"soak: {i:4d} takes  RSS {r['rss_mb']:7.1f} MB ({r['rss_mb'] - first['rss_mb']:+6.1f} since "
                  f"take {first['take']})  actions {r['actions']}  objects {r['objects']}  meshes {r['meshes']}  "
                  f"{r['seconds']:.0f} s  {dict(outcomes)}", file=sys.stderr, flush=True)
    half = reports[len(reports) // 2]
    return {"takes": takes, "kept": len(names), "reports": reports,
            "rss_growth_mb": round(reports[-1]["rss_mb"] - reports[1]["rss_mb"], 1),
            "rss_growth_last_half_mb": round(reports[-1]["rss_mb"] - half["rss_mb"], 1),
            "last_half_takes": reports[-1]["take"] - half["take"], "outcomes": dict(outcomes)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="soak", description="Generate many takes in one Blender process and "
                                                         "report memory and data-block counts.")
    p.add_argument("--takes", type=int, default=300, help="how many takes to generate")
    p.add_argument("--every", type=int, default=25, help="report after every this many takes")
    p.add_argument("--keep", type=int, help="keep only the newest KEEP takes, deleting older ones as an "
                                            "animator would (default: keep all)")
    p.add_argument("--json", action="store_true", help="print the JSON object (always printed as the last line)")
    a = p.parse_args(argv)
    if a.takes < 1 or a.every < 1 or (a.keep is not None and a.keep < 1):
        p.error("--takes, --every and --keep must be at least 1")
    with tempfile.TemporaryDirectory(prefix="catch_motion_soak_") as folder:
        bpy = bpy_bootstrap.start(folder)
        print(json.dumps(soak(bpy, a.takes, a.every, a.keep)))
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)   # skip bpy's slow teardown; everything is written and flushed
