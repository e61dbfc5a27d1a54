"""The command line of Catch Motion: ``main(argv) -> int``, the one entry for every command.

In a real Blender: ``blender -b -c catch_motion <command> ...`` (registered in ``register()`` with
``bpy.utils.register_cli_command``). With the bpy module: ``make blender ARGS="<command> ..."`` (which runs
``tools/blender_cli.py``). Commands:

    demo      the default throw on the bundled rig: <out>/demo.blend and <out>/demo.png (a strip of frames)
    generate  one catch from throw parameters or a suite throw: a .blend and the take's JSON
    batch     many takes from the standard suite or a JSON list of throws; --render, --jobs, --resume
    sweep     a catchability map (PNG) over a grid of arrival points for one flight time
    eval      python -m sim_core eval (the standard suite's rates)
    train     the timing policy's training (when sim_core has it)
    compare   a take against reference mocap (addon/mocap/cli.py)
    bench     time of one generate in Blender, and batch takes per minute with --jobs 1 and 2

Conventions: one JSON object on one line is the last line of stdout; progress goes to stderr. Exit code 0
when everything succeeded, 1 when some takes failed (the others are still written), 2 for usage errors,
which get a one-line message (no traceback). A take whose outcome is "missed" or "declined" is a valid
take; a failure is a simulation or baking error.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import bpy
import numpy as np

from . import batch, keys, render, scene_setup
from ..sim_core.config import STRATEGIES, CatchConfig
from ..sim_core.model import BallSpec
from ..sim_core.throws import TIERS, ThrowSpec

CLI_ID = "catch_motion"
DEFAULT_FLIGHT = 1.0


class UsageError(ValueError):
    """Bad arguments or input: exit code 2 with a one-line message."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


_EMITTED: list = []


def emit(obj: dict) -> None:
    """Set the command's JSON object; ``main`` prints it as one line, last on stdout."""
    _EMITTED.append(obj)


@contextlib.contextmanager
def _stdout_to_stderr():
    """Send everything written to file descriptor 1 (Blender's own render and save messages included) to
    stderr while a command runs, so stdout holds only the final JSON line."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:
        yield
        return
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


# ---- argument types -------------------------------------------------------------------------------

def _int_at_least(low: int):
    """An argparse type: a whole number of at least ``low``."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"{v} must be at least {low}")
        return v
    return parse


_positive_int, _nonneg_int = _int_at_least(1), _int_at_least(0)


def _fps(text: str) -> int:
    v = _positive_int(text)
    if v > 240:
        raise argparse.ArgumentTypeError(f"{v} frames/s is above 240")
    return v


def _finite(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def _resolution(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be WIDTHxHEIGHT, for example 640x360") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"{text!r}: width and height must be 16-8192 px")
    return w, h


def _range(text: str) -> range:
    try:
        a, b = (int(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be FIRST:END (END excluded), for example 0:100") from None
    if not 0 <= a < b:
        raise argparse.ArgumentTypeError(f"{text!r}: need 0 <= FIRST < END")
    return range(a, b)


def _engine(text: str) -> str:
    key = text.upper()
    if key not in render.ENGINES:
        raise argparse.ArgumentTypeError(f"{text!r} must be one of {', '.join(render.ENGINES)}")
    return key


# ---- shared options -------------------------------------------------------------------------------

def _add_throw(p) -> None:
    g = p.add_argument_group("throw (default: the add-on's default aim, beside the right shoulder)")
    g.add_argument("--release", nargs=3, type=_finite, metavar=("X", "Y", "Z"), help="release point, m")
    g.add_argument("--arrival", nargs=3, type=_finite, metavar=("X", "Y", "Z"),
                   help="where the ball is after --flight-time, m")
    g.add_argument("--flight-time", type=_finite, help="s from release to arrival")
    g.add_argument("--velocity", nargs=3, type=_finite, metavar=("VX", "VY", "VZ"),
                   help="release velocity, m/s (instead of --arrival/--flight-time)")
    g.add_argument("--suite-seed", type=_nonneg_int, help="throw --index of the standard suite with this seed")
    g.add_argument("--index", type=_nonneg_int, help="with --suite-seed: the throw's index (default 0)")
    g.add_argument("--mass", type=_finite, default=BallSpec.mass, help="ball mass, kg")
    g.add_argument("--radius", type=_finite, default=BallSpec.radius, help="ball radius, m")


def _add_sim(p, *, seed_help="simulation seed") -> None:
    p.add_argument("--strategy", type=str.lower, default="auto", choices=STRATEGIES, help="hand(s) that catch")
    p.add_argument("--seed", type=_nonneg_int, default=0, help=seed_help)
    p.add_argument("--fps", type=_fps, default=30, help="frames/s of the take")
    p.add_argument("--schedule", type=str.lower, default=CatchConfig.schedule, choices=("fixed", "policy"),
                   help="phase timing: fixed thresholds or the learned timing policy")
    p.add_argument("--policy", default="", metavar="PATH",
                   help="policy .npz for --schedule policy (default: the bundled one)")


def _add_render(p, *, default_res="640x360") -> None:
    g = p.add_argument_group("rendering")
    g.add_argument("--render", action="store_true", help="render each take (PNG frames, or --video)")
    g.add_argument("--engine", type=_engine, default="WORKBENCH", help="WORKBENCH (default), EEVEE or CYCLES")
    g.add_argument("--resolution", type=_resolution, default=_resolution(default_res), help="WIDTHxHEIGHT px")
    g.add_argument("--frame-step", type=_positive_int, default=1, help="render every n-th frame")
    g.add_argument("--video", action="store_true", help="an MPEG-4 video per take instead of PNG frames")
    g.add_argument("--samples", type=_positive_int, default=16, help="EEVEE/Cycles samples")


def _render_opts(a) -> batch.RenderOptions | None:
    if not a.render:
        if a.video:
            raise UsageError("--video needs --render")
        return None
    return batch.RenderOptions(engine=a.engine, resolution=a.resolution, frame_step=a.frame_step, video=a.video,
                               samples=a.samples)


def default_throw(ball: BallSpec = BallSpec(), flight_time: float = DEFAULT_FLIGHT):
    """The add-on's default throw (thrower and target placed by add_catcher): (ThrowSpec, arrival)."""
    arrival = scene_setup.TARGET_OFFSET
    return ThrowSpec.aimed(scene_setup.THROWER_OFFSET, arrival, flight_time, ball), tuple(arrival)


def _job_from_args(a, name: str) -> batch.TakeJob:
    """The one take ``generate`` makes (raises ValueError with a message for bad throw values)."""
    ball = BallSpec(a.mass, a.radius)
    if a.suite_seed is not None:
        if a.release or a.arrival or a.velocity or a.flight_time is not None:
            raise UsageError("give either --suite-seed/--index or --release/--arrival/--flight-time, not both")
        job = batch.suite_jobs(a.suite_seed, [a.index or 0], strategy=a.strategy)[0]
        return batch.TakeJob(name=name or job.name, throw=job.throw, seed=job.seed if a.seed == 0 else a.seed,
                             strategy=a.strategy, info=job.info, arrival=job.arrival, flight_time=job.flight_time)
    if a.index is not None:
        raise UsageError("--index needs --suite-seed")
    if a.velocity is not None:
        if a.release is None:
            raise UsageError("--velocity needs --release")
        if a.arrival or a.flight_time is not None:
            raise UsageError("give --velocity or --arrival/--flight-time, not both")
        throw = ThrowSpec(tuple(a.release), tuple(a.velocity), ball)
        return batch.TakeJob(name=name or "take", throw=throw, seed=a.seed, strategy=a.strategy)
    release = a.release if a.release is not None else scene_setup.THROWER_OFFSET
    arrival = a.arrival if a.arrival is not None else scene_setup.TARGET_OFFSET
    flight = a.flight_time if a.flight_time is not None else DEFAULT_FLIGHT
    throw = ThrowSpec.aimed(release, arrival, flight, ball)
    return batch.TakeJob(name=name or "take", throw=throw, seed=a.seed, strategy=a.strategy,
                         arrival=tuple(arrival), flight_time=float(flight))


def _with_schedule(jobs: list, a) -> list:
    """``jobs`` with the --schedule/--policy of ``a``; a bad policy file is a usage error (exit 2)."""
    import dataclasses
    if a.policy and a.schedule != "policy":
        raise UsageError("--policy needs --schedule policy")
    policy = str(Path(a.policy).resolve()) if a.policy else ""
    if a.schedule == "policy":
        try:
            from ..sim_core.policy import load_policy
        except ImportError:
            raise UsageError("--schedule policy: this version of sim_core has no timing policy") from None
        load_policy(policy)                     # ValueError naming the file if it is missing or bad
    return [dataclasses.replace(j, schedule=a.schedule, policy=policy) for j in jobs]


def _check_name(name: str) -> str:
    if not name or any(c in name for c in '/\\:*?"<>|') or name.startswith("."):
        raise argparse.ArgumentTypeError(f"{name!r} is not a usable file name")
    return name


def _batch_json(report: batch.BatchReport, opts: batch.BatchOptions, command: str) -> dict:
    n = len(report.takes)
    made = report.done - report.failed
    return {"command": command, "out": str(opts.out), "summary": str(report.summary_path) if opts.summary_name
            else None, "n": n, "done": report.done, "skipped": report.skipped, "failed": report.failed,
            "counts": report.counts(), "seconds": round(report.seconds, 3),
            "takes_per_minute": round(60.0 * made / report.seconds, 1) if report.seconds > 0 and made else None}


# ---- commands -------------------------------------------------------------------------------------

def cmd_generate(a) -> int:
    job = _with_schedule([_job_from_args(a, a.name)], a)[0]
    opts = batch.BatchOptions(out=Path(a.out), fps=a.fps, render=_render_opts(a), jobs=1, summary_name=None,
                              command="generate", flat=True)
    report = batch.run_batch([job], opts)
    take = report.takes[0]
    out = {k: take.get(k) for k in ("name", "status", "outcome", "strategy", "reason", "catch_frame", "catch_time",
                                    "seed", "error")}
    out["files"] = {k: v for k, v in take.get("files", {}).items()}
    out["json"] = str(batch.Layout(opts.out, flat=True).json(job.name))
    emit(out)
    return 0 if take.get("status") == "ok" else 1


def cmd_batch(a) -> int:
    sources = sum(x is not None for x in (a.count, a.seeds, a.throws))
    if sources != 1:
        raise UsageError("batch: give exactly one of --count N, --seeds FIRST:END or --throws FILE.json")
    tiers = tuple(a.tier) if a.tier else TIERS
    if a.throws is not None:
        if a.tier:
            raise UsageError("batch: --tier applies to suite throws, not to --throws")
        try:
            items = json.loads(Path(a.throws).read_text())
        except OSError as e:
            raise UsageError(f"batch: cannot read {a.throws!r}: {e.strerror or e}") from None
        except ValueError as e:
            raise UsageError(f"batch: {a.throws!r} is not valid JSON: {e}") from None
        jobs = batch.list_jobs(items, seed=a.seed, strategy=a.strategy)
    else:
        indices = range(a.count) if a.count is not None else a.seeds
        jobs = batch.suite_jobs(a.seed, indices, tiers=tiers, strategy=a.strategy)
    jobs = _with_schedule(jobs, a)
    opts = batch.BatchOptions(out=Path(a.out), fps=a.fps, render=_render_opts(a), single_file=a.single_file,
                              blend_name=a.blend_name, resume=a.resume, jobs=a.jobs, summary_name=a.summary)
    if a.list:
        layout = batch.Layout(opts.out, opts.blend_name)
        takes = [{"name": j.name, "seed": j.seed, **{k: j.info[k] for k in ("suite_seed", "index", "tier")
                                                    if k in j.info},
                  "finished": batch.finished_take(layout, j, opts) is not None} for j in jobs]
        log(f"batch --list: {len(takes)} takes, {sum(t['finished'] for t in takes)} finished in {opts.out}")
        emit({"command": "batch", "list": True, "n": len(takes), "finished": sum(t["finished"] for t in takes),
              "takes": takes})
        return 0
    batch.check_writable(opts.out)
    log(f"batch: {len(jobs)} takes into {opts.out} ({a.jobs} worker{'s' if a.jobs > 1 else ''}"
        f"{', rendering with ' + a.engine if a.render else ''})")
    report = batch.run_batch(jobs, opts)
    emit(_batch_json(report, opts, "batch"))
    return 1 if report.failed else 0


STRIP_SPAN = 1.8   # m: the strip starts when the ball is this close (horizontally) to the pelvis


def strip_frames(result, n: int = 5) -> list[int]:
    """Result frames for the demo strip: from when the ball comes into view to the catch (or the closest
    approach), ``n - 1`` evenly spaced, plus one 0.5 s later (the hold)."""
    ball = np.asarray(result.ball_pos)
    pelvis = np.asarray(result.body_pos)[:, 0]
    near = np.nonzero(np.hypot(*(ball - pelvis)[:, :2].T) <= STRIP_SPAN)[0]
    first = int(near[0]) if len(near) else 0
    last = keys.catch_frame_index(result)
    if last is None:
        hands = [result.body_names.index(h) for h in ("hand.L", "hand.R")]
        gap = np.linalg.norm(np.asarray(result.body_pos)[:, hands] - ball[:, None], axis=-1).min(axis=1)
        last = int(np.argmin(gap))
    last = max(last, first + n - 2)
    frames = [int(round(f)) for f in np.linspace(first, last, n - 1)]
    frames.append(int(last + round(0.5 * result.fps)))
    return [min(f, len(result.times) - 1) for f in frames]


def cmd_demo(a) -> int:
    if not 2 <= a.frames <= 12:
        raise UsageError(f"demo: --frames {a.frames} must be 2-12 (4-6 reads best)")
    out = Path(a.out)
    batch.check_writable(out)
    throw, arrival = default_throw()
    job = batch.TakeJob(name="demo", throw=throw, seed=a.seed, strategy=a.strategy, arrival=arrival,
                        flight_time=DEFAULT_FLIGHT)
    job = _with_schedule([job], a)[0]
    from ..sim_core.episode import simulate
    t0 = time.perf_counter()
    result = simulate(throw, batch._config(job, a.fps), seed=a.seed)
    log(f"demo: simulated {result.times[-1]:.2f} s in {time.perf_counter() - t0:.2f} s: {result.outcome}")
    batch.fresh_file()
    context = bpy.context
    context.scene.name = "Catch Demo"
    armature, take = batch.build_take(context, job, result, fps=a.fps)
    scene = context.scene
    frames = strip_frames(result, a.frames)
    stage = render.setup_stage(scene, armature, result, engine=a.engine, resolution=a.resolution, caption=True,
                               frames=frames, span=STRIP_SPAN + 0.1)
    from ..sim_core.result import PHASES

    def caption(scene_frame: int) -> str:
        f = scene_frame - take.frame_start
        t = f / result.fps
        if take.catch_frame is not None and scene_frame >= take.catch_frame:
            what = "holding" if scene_frame > take.catch_frame else "catch"
        else:
            what = PHASES[int(result.phase[f])]
        return f"{t:.2f} s  {what}"

    tmp = Path(tempfile.mkdtemp(prefix="catch_demo_"))
    try:
        paths = render.render_frames(scene, [take.frame_start + f for f in frames], tmp, caption=caption,
                                     stage=stage)
        png = render.strip_image(paths, out / "demo.png")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    render.set_caption(stage, "")
    scene.frame_set(take.catch_frame or take.frame_start)
    blend = out / "demo.blend"
    batch.save_blend(blend)
    line = f"demo: {result.outcome}"
    if result.outcome == "caught":
        line += f" with the {result.strategy} hand{'s' if result.strategy == 'both' else ''} at frame {take.catch_frame}"
    elif result.reason:
        line += f" ({result.reason})"
    log(line)
    log(f"wrote {blend} and {png}")
    emit({"outcome": result.outcome, "strategy": result.strategy, "reason": result.reason,
          "catch_frame": take.catch_frame, "catch_time": result.catch_time, "blend": str(blend), "png": png,
          "strip_frames": [take.frame_start + f for f in frames]})
    return 0


def cmd_sweep(a) -> int:
    from . import sweep
    xs = sweep.axis(a.sideways, "--sideways")
    zs = sweep.axis(a.height, "--height")
    if not 0.0 < a.flight_time <= 5.0:
        raise UsageError(f"--flight-time {a.flight_time:g} s must be above 0 and at most 5")
    out = Path(a.out)
    batch.check_writable(out)
    for x in (xs[0], xs[-1]):                     # bad aims fail here, before any simulation
        for z in (zs[0], zs[-1]):
            ThrowSpec.aimed(a.release, (x, a.depth, z), a.flight_time)
    t0 = time.perf_counter()
    sched = _with_schedule([batch.TakeJob(name="x", throw=default_throw()[0], seed=0)], a)[0]
    result = sweep.run_sweep(xs, zs, flight_time=a.flight_time, release=tuple(a.release), strategy=a.strategy,
                             fps=a.fps, seed=a.seed, jobs=a.jobs, depth=a.depth, schedule=sched.schedule,
                             policy=sched.policy)
    png = sweep.draw_map(result, out / f"{a.name}.png", width=a.width)
    data = {"flight_time": result.flight_time, "release": list(result.release), "depth": a.depth,
            "strategy": a.strategy, "sideways": result.xs.tolist(), "height": result.zs.tolist(),
            "counts": result.counts(), "cells": result.cells}
    batch.write_json(out / f"{a.name}.json", data)
    failed = result.counts().get("failed", 0)
    log(f"wrote {png} and {out / (a.name + '.json')}")
    emit({"command": "sweep", "png": png, "json": str(out / f"{a.name}.json"), "cells": len(xs) * len(zs),
          "counts": result.counts(), "seconds": round(time.perf_counter() - t0, 2)})
    return 1 if failed else 0


def cmd_eval(argv) -> int:
    from ..sim_core.__main__ import main as core_main
    return _delegate(core_main, ["eval", *argv])


def _core_has(command: str) -> bool:
    """Whether ``python -m sim_core`` has ``command``."""
    from ..sim_core.__main__ import parser as core_parser
    for action in core_parser()._actions:
        if isinstance(action, argparse._SubParsersAction):
            return command in action.choices
    return False


def cmd_train(argv) -> int:
    if not _core_has("train"):
        log("error: train is not available yet: this version of sim_core has no policy training")
        print(json.dumps({"error": "train is not available yet"}), flush=True)
        return 2
    from ..sim_core.__main__ import main as core_main
    return _delegate(core_main, ["train", *argv])


def cmd_compare(argv) -> int:
    from .mocap.cli import compare_main
    return _delegate(compare_main, argv)


def _delegate(fn, argv) -> int:
    """Run another argparse-based main, turning its usage SystemExit into an exit code."""
    try:
        return int(fn(argv) or 0)
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
        if code:
            print(json.dumps({"error": "bad arguments"}), flush=True)
        return code


def time_generate(repeat: int = 3) -> dict:
    """Seconds of one ``catch_motion.generate`` (click to keys) for the default throw at 30 fps, median of
    ``repeat`` runs on a fresh catcher."""
    batch.fresh_file()
    context = bpy.context
    context.scene.render.fps = 30
    bpy.ops.catch_motion.add_catcher()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = bpy.ops.catch_motion.generate()
        times.append(time.perf_counter() - t0)
        if r != {'FINISHED'}:
            raise RuntimeError("generate was cancelled: " + context.scene.catch_motion.last_result)
    action = context.view_layer.objects.active.animation_data.action
    info = json.loads(action[keys.RESULT_PROPERTY])
    frames = context.scene.frame_end - context.scene.frame_start + 1
    return {"generate_seconds": round(float(np.median(times)), 4), "generate_runs": [round(t, 4) for t in times],
            "take_seconds": round(frames / 30.0, 3), "take_outcome": info["outcome"]}


def _cpu_seconds() -> float:
    import resource
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


_BURN = "import time\nt = time.perf_counter()\ns = 0\nfor i in range(4_000_000): s += i\nprint(time.perf_counter() - t)"


def parallel_capacity(k: int = 2) -> float:
    """How many of ``k`` CPU-bound processes run at full speed side by side right now (k on an idle
    machine with k free cores, about 1 when other work takes the rest): k * t(alone) / t(k together)."""
    import subprocess

    def burn(n):
        procs = [subprocess.Popen([sys.executable, "-c", _BURN], stdout=subprocess.PIPE, text=True) for _ in range(n)]
        return max(float(p.communicate()[0]) for p in procs)

    alone = burn(1)
    return round(k * alone / burn(k), 2)


def bench_batch(count: int, jobs_list=(1, 2), fps: int = 30) -> dict:
    """Takes per minute of ``batch --count N`` (no rendering) with each number of workers. Also the CPU
    seconds used (this process and its workers) and the load average, since a busy machine skews the
    wall-clock figures."""
    out = {"count": count, "cpus": os.cpu_count(), "render": False}
    if hasattr(os, "getloadavg"):
        out["load_average_before"] = round(os.getloadavg()[0], 2)
    capacity = [parallel_capacity(2)]
    for jobs in jobs_list:
        tmp = Path(tempfile.mkdtemp(prefix="catch_bench_"))
        try:
            opts = batch.BatchOptions(out=tmp, fps=fps, jobs=jobs)
            cpu0 = _cpu_seconds()
            report = batch.run_batch(batch.suite_jobs(0, range(count)), opts)
            out[f"jobs{jobs}_seconds"] = round(report.seconds, 3)
            out[f"jobs{jobs}_cpu_seconds"] = round(_cpu_seconds() - cpu0, 3)
            out[f"jobs{jobs}_takes_per_minute"] = round(60.0 * count / report.seconds, 1)
            out[f"jobs{jobs}_failed"] = report.failed
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        capacity.append(parallel_capacity(2))
    out["parallel_capacity_2"] = capacity          # before, between and after the runs
    if "jobs1_seconds" in out and "jobs2_seconds" in out:
        out["speedup_jobs2"] = round(out["jobs1_seconds"] / out["jobs2_seconds"], 2)
    return out


def cmd_bench(a) -> int:
    out = time_generate(a.repeat)
    log(f"bench: generate {out['generate_seconds']:.3f} s for a {out['take_seconds']:.2f} s take")
    if a.batch_count:
        log(f"bench-batch: {a.batch_count} takes with --jobs 1, then --jobs 2 (no rendering)")
        out["bench_batch"] = bench_batch(a.batch_count)
    emit(out)
    return 0


# ---- the parser -----------------------------------------------------------------------------------

def parser() -> argparse.ArgumentParser:
    p = _Parser(prog="catch_motion", description="Catch Motion on the command line "
                "(blender -b -c catch_motion <command> ...)")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="command")

    d = sub.add_parser("demo", help="the default throw: demo.blend and a strip picture demo.png")
    d.add_argument("--out", default="out", help="output folder")
    d.add_argument("--frames", type=_positive_int, default=5, help="pictures in the strip (4-6 reads best)")
    d.add_argument("--engine", type=_engine, default="WORKBENCH")
    d.add_argument("--resolution", type=_resolution, default=_resolution("360x480"), help="one picture, px")
    _add_sim(d)
    d.set_defaults(run=cmd_demo)

    g = sub.add_parser("generate", help="one catch: a .blend and the take's JSON")
    _add_throw(g)
    _add_sim(g, seed_help="simulation seed (with --suite-seed, default: the suite's own)")
    g.add_argument("--out", default="out", help="output folder")
    g.add_argument("--name", type=_check_name, default=None, help="take name (default: 'take' or the suite name)")
    _add_render(g)
    g.set_defaults(run=cmd_generate)

    b = sub.add_parser("batch", help="many takes from the standard suite or a JSON list of throws")
    src = b.add_argument_group("throws (one of)")
    src.add_argument("--count", type=_positive_int, help="throws 0..N-1 of the suite with --seed")
    src.add_argument("--seeds", type=_range, metavar="FIRST:END",
                     help="throws FIRST..END-1 of the suite with --seed (shard a batch with disjoint ranges)")
    src.add_argument("--throws", metavar="FILE.json", help="a JSON list of throws (see docs/batch.md)")
    b.add_argument("--tier", action="append", choices=TIERS, help="suite tiers to cycle through (repeatable)")
    _add_sim(b, seed_help="suite seed (the takes' own simulation seeds derive from it and their index)")
    b.add_argument("--out", required=True, help="output folder")
    b.add_argument("--single-file", action="store_true", help="all takes in one .blend, a scene per take")
    b.add_argument("--blend-name", type=_check_name, default="batch", help="name of the --single-file .blend")
    b.add_argument("--resume", action="store_true", help="skip takes that are already finished")
    b.add_argument("--jobs", type=_positive_int, default=1, help="simulation worker processes")
    b.add_argument("--summary", type=_check_name, default="summary.json", help="summary file name")
    b.add_argument("--list", action="store_true",
                   help="only list the takes (name, tier, seed, finished or not); simulate nothing")
    _add_render(b)
    b.set_defaults(run=cmd_batch)

    s = sub.add_parser("sweep", help="catchability map over arrival points (PNG + JSON)")
    s.add_argument("--flight-time", type=_finite, default=1.0, help="s")
    s.add_argument("--release", nargs=3, type=_finite, default=[0.0, -6.0, 1.6], metavar=("X", "Y", "Z"))
    s.add_argument("--sideways", default="-2:2:17", help="MIN:MAX:COUNT arrival X, m")
    s.add_argument("--height", default="0.3:2.3:11", help="MIN:MAX:COUNT arrival height, m")
    s.add_argument("--depth", type=_finite, default=0.0, help="arrival Y, m (0 = the frontal plane)")
    s.add_argument("--jobs", type=_positive_int, default=1)
    s.add_argument("--out", default="out", help="output folder")
    s.add_argument("--name", type=_check_name, default="sweep", help="file names <name>.png/.json")
    s.add_argument("--width", type=_positive_int, default=1400, help="picture width, px")
    _add_sim(s)
    s.set_defaults(run=cmd_sweep)

    be = sub.add_parser("bench", help="time of one generate; batch takes per minute")
    be.add_argument("--json", action="store_true", help="(always) print one JSON line")
    be.add_argument("--repeat", type=_positive_int, default=3)
    be.add_argument("--batch-count", type=_nonneg_int, default=24, help="takes per bench-batch run (0: skip)")
    be.set_defaults(run=cmd_bench)

    for name, fn, text in (("eval", cmd_eval, "python -m sim_core eval ... (the standard suite's rates)"),
                           ("train", cmd_train, "train the timing policy (python -m sim_core train ...)"),
                           ("compare", cmd_compare, "compare a take with reference mocap")):
        q = sub.add_parser(name, help=text, add_help=False)
        q.set_defaults(passthrough=fn)
    for q in (d, g, b, s):
        q.add_argument("--json", action="store_true", help="(always) print one JSON line")
    return p


PASSTHROUGH = {"eval": cmd_eval, "train": cmd_train, "compare": cmd_compare}


def main(argv=None) -> int:
    """Run one command (``argv`` without the program name). Returns the exit code (0, 1 or 2)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in PASSTHROUGH:
        return PASSTHROUGH[argv[0]](argv[1:])
    _EMITTED.clear()
    try:
        try:
            args = parser().parse_args(argv)
        except SystemExit as e:                      # --help
            return e.code if isinstance(e.code, int) else 0
        if not getattr(args, "command", None):
            raise UsageError("catch_motion: give a command: demo, generate, batch, sweep, eval, train, compare "
                             "or bench (--help lists them)")
        with _stdout_to_stderr():
            code = int(args.run(args))
    except (UsageError, ValueError) as e:
        msg = " ".join(str(e).split())
        log(f"error: {msg}")
        _EMITTED.append({"error": msg})
        code = 2
    except KeyboardInterrupt:
        log("interrupted")
        code = 130
    except Exception as e:  # noqa: BLE001 - a bug, not a user error: keep the traceback for the report
        import traceback
        traceback.print_exc()
        msg = f"internal error: {type(e).__name__}: {' '.join(str(e).split())}"
        log(f"error: {msg}")
        _EMITTED.append({"error": msg})
        code = 1
    if _EMITTED:
        print(json.dumps(_EMITTED[-1], default=batch.jsonable), flush=True)
    return code


def execute(argv) -> int:
    """``bpy.utils.register_cli_command`` callback: ``blender -b -c catch_motion <command> ...``."""
    return main(list(argv))
