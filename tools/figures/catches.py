"""Make the catch strips of docs/results.md: a left-handed, a right-handed and a two-handed catch (thesis
Figs. 6.3-6.5), each generated with the panel's "Generate Catch" operator on the bundled catcher and
rendered as a strip of Workbench frames (bpy module).

    .venv/bin/python tools/figures/catches.py [--seed 2027] [--out-dir docs/img]

The throws are the first ones of the standard suite with suite seed ``--seed`` (not a test or tuning
seed) that the planner gives the wanted hands in the wanted tier and that are caught; the script says
which it took. Each is set up as an animator would: the thrower empty at the release point, the target
empty at the arrival point, the flight time and seed in the panel, then Generate. The same catch is
simulated again (it is deterministic) to frame the camera and pick the frames around the contact.
Prints one JSON line per strip (name, suite index, tier, strategy, outcome, peak hand force, file).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from retargeting import PKG, ROOT, _setup_bpy  # noqa: E402  (the figure scripts share the bpy setup)
from walking import catcher_scene, stage_strip  # noqa: E402

CATCHES = {   # name: (planned hands, tiers it may come from, camera direction)
    "catch_left": ("left", ("walk",), (0.8, -1.0, 0.25)),       # seen from the front, on its left (+X)
    "catch_right": ("right", ("step",), (-0.8, -1.0, 0.25)),    # from the front, on its right
    "catch_both": ("both", ("reach",), (0.3, -1.0, 0.3)),
}
OFFSETS = (-0.45, -0.2, 0.0, 0.2, 0.5)   # s, frames of the strip around the hand-ball contact


def find_throw(sim, seed: int, strategy: str, tiers, taken: set, limit: int = 1500):
    """The first caught suite throw of ``seed`` (index not in ``taken``) whose plan uses ``strategy`` in
    one of ``tiers``; returns (index, SuiteThrow)."""
    for i in range(limit):
        st = sim.throws.suite_throw(seed, i)
        if i in taken or st.tier not in tiers:
            continue
        if sim.planner.plan(st.throw, sim.config.CatchConfig()).strategy != strategy:
            continue
        result = sim.episode.simulate(st.throw, seed=sim.throws.episode_seed(seed, i))
        if result.outcome == "caught":
            return i, st
    raise SystemExit(f"no caught {strategy}-handed throw in tiers {tiers} among {limit} of suite seed {seed}")


def strip(bpy, sim, name: str, index: int, st, direction, out: Path, seed: int) -> dict:
    render = importlib.import_module(f"{PKG}.addon.render")
    context, arm = catcher_scene(bpy)
    settings = context.scene.catch_motion
    settings.thrower.location = st.throw.release
    settings.target.location = st.arrival
    settings.flight_time = st.flight_time
    settings.seed = sim.throws.episode_seed(seed, index)
    assert bpy.ops.catch_motion.generate() == {'FINISHED'}
    info = json.loads(arm.animation_data.action["catch_motion_result"])
    for empty in (settings.thrower, settings.target):
        empty.hide_render = True
    scene = context.scene
    config = sim.config.CatchConfig(fps=scene.render.fps)
    result = sim.episode.simulate(st.throw, config, seed=settings.seed)      # the take's own simulation
    contact = result.catch_time
    last = len(result.times) - 1
    rows = [min(max(int(round((contact + dt) * result.fps)), 0), last) for dt in OFFSETS]
    frames = [scene.frame_start + r for r in rows]
    stage = stage_strip(render, scene, arm, result, direction, rows=rows, trail=True)
    tmp = Path(tempfile.mkdtemp(prefix="catch_motion_catch_"))
    paths = render.render_frames(
        scene, frames, tmp, stage=stage,
        caption=lambda f: f"{(f - scene.frame_start) / scene.render.fps - contact:+.2f} s")
    png = render.strip_image(paths, out / f"{name}.png")
    d = result.diagnostics
    return {"catch": name, "suite_seed": seed, "index": index, "tier": st.tier, "strategy": result.strategy,
            "outcome": info["outcome"], "same_as_take": info["outcome"] == result.outcome, "peak_hand_force_N": d["peak_hand_force"],
            "hand_travel_m": d["hand_travel"], "stopping_distance_m": d["stopping_distance"], "png": png}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=2027, help="suite seed the throws come from")
    p.add_argument("--out-dir", default=str(ROOT / "docs" / "img"))
    args = p.parse_args(argv)
    bpy = _setup_bpy()
    sim = type("sim", (), {m: importlib.import_module(f"{PKG}.sim_core.{m}")
                           for m in ("config", "episode", "planner", "throws")})
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    taken: set = set()
    for name, (strategy, tiers, direction) in CATCHES.items():
        index, st = find_throw(sim, args.seed, strategy, tiers, taken)
        taken.add(index)
        print(json.dumps(strip(bpy, sim, name, index, st, direction, out, args.seed)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
