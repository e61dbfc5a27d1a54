"""Measure the bodies of the two reference rigs and write them as BodySpec TOML files (bpy module).

    .venv/bin/python tools/measure_rig_body.py [--out rigs/bodies]
    .venv/bin/python tools/measure_rig_body.py --takes 10 --seed 92001 --tier reach --heights 1.55 1.95

Builds a rig that Rigify generates from Blender's human metarig (as tests/blender/test_retarget_rigs.py
does) and the Mixamo test rig of that test module (an FBX-like import: centimetres, Y up, turned and
scaled), measures each through the add-on's own measuring function (``addon.retarget.measure`` on the
points ``addon.retarget.apply.rig_points`` reads through the detected bone map) and writes
``rigify_metarig.toml`` and ``mixamo_test.toml`` with ``BodySpec.to_toml`` (mass by BMI 22). These are
the bodies ``python -m sim_core eval --body FILE.toml`` evaluates. Prints one JSON line.

With ``--takes N`` nothing is written; instead throws 0..N-1 of the standard suite (``--seed``, ``--tier``,
scaled for each body as the suite scales them) are caught and baked on each rig the way Generate Catch does
it (``request.catch_request``'s body, frame and options, ``operators.bake_request``): the Rigify rig scaled
to each of ``--heights`` and the Mixamo test rig. Per rig the JSON gives the outcomes, the largest lean
added (``max_lean_deg``), the largest joint error of the bake and, over the caught takes, the largest
distance from the catching hand (its nearest deform bone: hand, palm or finger; with both hands the
farther hand) to the ball's surface at the catch frame, its median and how many are within 3 cm.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

import numpy as np

TOOLS = Path(__file__).resolve().parent
sys.path.insert(0, str(TOOLS))
import bpy_bootstrap  # noqa: E402  (tools/bpy_bootstrap.py, before bpy)

ROOT = Path(bpy_bootstrap.REPO_ROOT)
PKG = bpy_bootstrap.ADDON_MODULE
sys.path.insert(0, str(ROOT / "tests" / "blender"))      # the test rigs and geometry of test_retarget_rigs


def mixamo_rig(bpy):
    """The Mixamo test rig of tests/blender/test_retarget_rigs.py, in a fresh empty file."""
    from test_retarget_rigs import mixamo_armature

    bpy.ops.wm.read_homefile(use_empty=True)
    return mixamo_armature(bpy.context, prefix="mixamorig1:")


def rig_measure(rig):
    """(preset key, measure.RigMeasure) of ``rig`` through the add-on's bone map and measuring function."""
    apply = importlib.import_module(PKG + ".addon.retarget.apply")
    measure = importlib.import_module(PKG + ".addon.retarget.measure")
    rig_map = importlib.import_module(PKG + ".addon.retarget.rig_map")
    key, bones, _ = rig_map.resolve(rig)
    return key, measure.measure(apply.rig_points(rig, bones))


def measured_body(rig):
    """(preset key, BodySpec) of ``rig`` (``rig_measure``; mass by BMI 22)."""
    measure = importlib.import_module(PKG + ".addon.retarget.measure")
    key, measured = rig_measure(rig)
    return key, measure.body_spec(measured)


def hand_gap(context, rig, take, info) -> float:
    """m from the catching hand to the ball's surface at the catch frame: the nearest of the hand's
    deform bones (the mapped hand bone's wrist group, palm and fingers included), head-tail segments; for
    a catch with both hands the farther of the two."""
    from test_retarget_rigs import segment_distance

    apply = importlib.import_module(PKG + ".addon.retarget.apply")
    context.scene.frame_set(take.catch_frame)
    sides = {"left": ("L",), "right": ("R",)}.get(info["strategy"], ("L", "R"))
    mw = rig.matrix_world
    ball = np.array(list(take.ball.matrix_world.translation))
    gaps = []
    for side in sides:
        near = []
        for bone in apply._bones_at(rig, info["retarget"]["bones"][f"hand.{side}"], deform=True):
            pb = rig.pose.bones[bone.name]
            head, tail = (np.array(list(mw @ p)) for p in (pb.head, pb.tail))
            near.append(segment_distance(ball, head, tail))
        gaps.append(min(near))
    return max(gaps) - float(info["throw"]["ball"]["radius"])


def bake_suite(bpy, rig, *, takes: int, seed: int, tier: str) -> dict:
    """Throws 0..takes-1 of the suite (``seed``, ``tier``) caught and baked on ``rig`` as Generate does."""
    request_mod = importlib.import_module(PKG + ".addon.request")
    operators = importlib.import_module(PKG + ".addon.operators")
    throws = importlib.import_module(PKG + ".sim_core.throws")
    context = bpy.context
    context.scene.render.fps = 30
    context.view_layer.objects.active = rig
    _, target = request_mod.catcher_frame_of(context, rig)
    config = request_mod.catch_config(context.scene, context.scene.catch_motion, body=target.body)
    outcomes, leans, errors, gaps = {}, [], [], []
    for index in range(takes):
        throw = throws.suite_throw(seed, index, (tier,), body=target.body).throw
        request = request_mod.CatchRequest(throw=throw, config=config, seed=index)
        take, result = operators.bake_request(context, rig, request, target)
        info = json.loads(take.action["catch_motion_result"])
        outcomes[result.outcome] = outcomes.get(result.outcome, 0) + 1
        leans.append(info["retarget"]["max_lean_deg"])
        errors.append(info["retarget"]["max_joint_error"])
        if result.outcome == "caught":
            gaps.append(hand_gap(context, rig, take, info))
    return {"body_height": target.body.height, "body_mass": target.body.mass, "n": takes, "outcomes": outcomes,
            "max_lean_deg": max(leans), "max_joint_error": round(max(errors), 4),
            "max_hand_to_ball_surface": round(max(gaps), 4) if gaps else None,
            "median_hand_to_ball_surface": round(float(np.median(gaps)), 4) if gaps else None,
            "caught_within_3cm": sum(g <= 0.03 for g in gaps)}


def scaled(rig, height: float):
    """``rig`` scaled (object scale) to stand ``height`` m tall by the add-on's measure."""
    k = height / rig_measure(rig)[1].height
    rig.scale = (k, k, k)
    return rig


def main_takes(bpy, args) -> int:
    """``--takes``: bake suite throws on the scaled Rigify rigs and the Mixamo test rig; one JSON line."""
    out = {}
    for h in args.heights:
        rig = scaled(bpy_bootstrap.rigify_rig(bpy), h)
        bpy.context.view_layer.update()
        out[f"rigify_{h:g}"] = bake_suite(bpy, rig, takes=args.takes, seed=args.seed, tier=args.tier)
        print(f"rigify {h:g} m: {out[f'rigify_{h:g}']}", file=sys.stderr)
    out["mixamo_test"] = bake_suite(bpy, mixamo_rig(bpy), takes=args.takes, seed=args.seed, tier=args.tier)
    print(json.dumps({"seed": args.seed, "tier": args.tier, "rigs": out}))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "rigs" / "bodies"), help="folder of the TOML files")
    ap.add_argument("--takes", type=int, default=0, help="bake N suite throws on each rig instead (see above)")
    ap.add_argument("--seed", type=int, default=0, help="suite seed of --takes")
    ap.add_argument("--tier", default="reach", help="suite tier of --takes")
    ap.add_argument("--heights", type=float, nargs="+", default=[1.55, 1.95],
                    help="heights (m) the Rigify rig is scaled to for --takes")
    args = ap.parse_args(argv)
    bpy = bpy_bootstrap.start(addons=("rigify", PKG))
    if args.takes:
        return main_takes(bpy, args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = {}
    for name, build in (("rigify_metarig", bpy_bootstrap.rigify_rig), ("mixamo_test", mixamo_rig)):
        key, spec = measured_body(build(bpy))
        path = out / f"{name}.toml"
        spec.to_toml(path)
        written[name] = {"preset": key, "file": str(path), "body": spec.summary()}
        print(f"{name}: {spec.height:.3f} m, {spec.mass:.1f} kg ({key}) -> {path}", file=sys.stderr)
    print(json.dumps(written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
