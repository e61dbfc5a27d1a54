"""The commands ``generate``, ``batch``, ``sweep`` and the ones handed to other parsers (``eval``,
``train``, ``compare``); see ``cli`` for the conventions (JSON line, exit codes)."""

from __future__ import annotations

import json
import time
from pathlib import Path

from ..sim_core.model import BallSpec
from ..sim_core.throws import TIERS, ThrowSpec
from . import batch, scene_setup
from .batch_jobs import BatchOptions, TakeJob, list_jobs, suite_jobs
from .batch_output import Layout, check_files, check_outputs, check_writable, finished_take, write_json
from .cli_common import DEFAULT_FLIGHT, UsageError, default_throw, emit, log, render_opts, with_schedule


def job_from_args(a, name: str) -> TakeJob:
    """The one take ``generate`` makes (raises ValueError with a message for bad throw values)."""
    ball = BallSpec(a.mass, a.radius)
    if a.suite_seed is not None:
        if a.release or a.arrival or a.velocity or a.flight_time is not None:
            raise UsageError("give either --suite-seed/--index or --release/--arrival/--flight-time, not both")
        job = suite_jobs(a.suite_seed, [a.index or 0], strategy=a.strategy)[0]
        return TakeJob(name=name or job.name, throw=job.throw, seed=job.seed if a.seed == 0 else a.seed,
                       strategy=a.strategy, info=job.info, arrival=job.arrival, flight_time=job.flight_time)
    if a.index is not None:
        raise UsageError("--index needs --suite-seed")
    if a.velocity is not None:
        if a.release is None:
            raise UsageError("--velocity needs --release")
        if a.arrival or a.flight_time is not None:
            raise UsageError("give --velocity or --arrival/--flight-time, not both")
        throw = ThrowSpec(tuple(a.release), tuple(a.velocity), ball)
        return TakeJob(name=name or "take", throw=throw, seed=a.seed, strategy=a.strategy)
    release = a.release if a.release is not None else scene_setup.THROWER_OFFSET
    arrival = a.arrival if a.arrival is not None else scene_setup.TARGET_OFFSET
    flight = a.flight_time if a.flight_time is not None else DEFAULT_FLIGHT
    throw = ThrowSpec.aimed(release, arrival, flight, ball)
    return TakeJob(name=name or "take", throw=throw, seed=a.seed, strategy=a.strategy,
                   arrival=tuple(arrival), flight_time=float(flight))


def batch_json(report: batch.BatchReport, opts: BatchOptions, command: str) -> dict:
    n = len(report.takes)
    made = report.done - report.failed
    return {"command": command, "out": str(opts.out), "summary": str(report.summary_path) if opts.summary_name
            else None, "n": n, "done": report.done, "skipped": report.skipped, "failed": report.failed,
            "counts": report.counts(), "seconds": round(report.seconds, 3),
            "takes_per_minute": round(60.0 * made / report.seconds, 1) if report.seconds > 0 and made else None}


def _refuse_overwrite(layout: Layout, name: str) -> None:
    """UsageError naming the first file of take ``name`` that is already in the output folder."""
    for path in (layout.blend(name), layout.json(name), layout.npz(name)):
        if path.exists():
            raise UsageError(f"{path} exists; pass --overwrite or choose another --out")


def cmd_generate(a) -> int:
    job = with_schedule([job_from_args(a, a.name)], a)[0]
    opts = BatchOptions(out=Path(a.out), fps=a.fps, render=render_opts(a), jobs=1, summary_name=None,
                        command="generate", flat=True)
    if not a.overwrite:
        _refuse_overwrite(Layout(opts.out, flat=True), job.name)
    report = batch.run_batch([job], opts)
    take = report.takes[0]
    out = {k: take.get(k) for k in ("name", "status", "outcome", "strategy", "reason", "catch_frame", "catch_time",
                                    "seed", "error")}
    out["files"] = {k: v for k, v in take.get("files", {}).items()}
    out["json"] = str(Layout(opts.out, flat=True).json(job.name))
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
        jobs = list_jobs(items, seed=a.seed, strategy=a.strategy)
    else:
        indices = range(a.count) if a.count is not None else a.seeds
        jobs = suite_jobs(a.seed, indices, tiers=tiers, strategy=a.strategy)
    jobs = with_schedule(jobs, a)
    opts = BatchOptions(out=Path(a.out), fps=a.fps, render=render_opts(a), single_file=a.single_file,
                        blend_name=a.blend_name, resume=a.resume, jobs=a.jobs, summary_name=a.summary)
    if a.list:
        layout = Layout(opts.out, opts.blend_name)
        takes = [{"name": j.name, "seed": j.seed, **{k: j.info[k] for k in ("suite_seed", "index", "tier")
                                                    if k in j.info},
                  "finished": finished_take(layout, j, opts) is not None} for j in jobs]
        log(f"batch --list: {len(takes)} takes, {sum(t['finished'] for t in takes)} finished in {opts.out}")
        emit({"command": "batch", "list": True, "n": len(takes), "finished": sum(t["finished"] for t in takes),
              "takes": takes})
        return 0
    check_outputs(Layout(opts.out, opts.blend_name), [j.name for j in jobs], opts)
    log(f"batch: {len(jobs)} takes into {opts.out} ({a.jobs} worker{'s' if a.jobs > 1 else ''}"
        f"{', rendering with ' + a.engine if a.render else ''})")
    report = batch.run_batch(jobs, opts)
    emit(batch_json(report, opts, "batch"))
    return 1 if report.failed else 0


def cmd_sweep(a) -> int:
    from . import sweep
    xs = sweep.axis(a.sideways, "--sideways")
    zs = sweep.axis(a.height, "--height")
    if not 0.0 < a.flight_time <= 5.0:
        raise UsageError(f"--flight-time {a.flight_time:g} s must be above 0 and at most 5")
    out = Path(a.out)
    check_files([out / f"{a.name}.png", out / f"{a.name}.json"])
    check_writable(out)
    for x in (xs[0], xs[-1]):                     # bad aims fail here, before any simulation
        for z in (zs[0], zs[-1]):
            ThrowSpec.aimed(a.release, (x, a.depth, z), a.flight_time)
    t0 = time.perf_counter()
    sched = with_schedule([TakeJob(name="x", throw=default_throw()[0], seed=0)], a)[0]
    result = sweep.run_sweep(xs, zs, flight_time=a.flight_time, release=tuple(a.release), strategy=a.strategy,
                             fps=a.fps, seed=a.seed, jobs=a.jobs, depth=a.depth, schedule=sched.schedule,
                             policy=sched.policy)
    png = sweep.draw_map(result, out / f"{a.name}.png", width=a.width)
    data = {"flight_time": result.flight_time, "release": list(result.release), "depth": a.depth,
            "strategy": a.strategy, "sideways": result.xs.tolist(), "height": result.zs.tolist(),
            "counts": result.counts(), "cells": result.cells}
    write_json(out / f"{a.name}.json", data)
    failed = result.counts().get("failed", 0)
    log(f"wrote {png} and {out / (a.name + '.json')}")
    emit({"command": "sweep", "png": png, "json": str(out / f"{a.name}.json"), "cells": len(xs) * len(zs),
          "counts": result.counts(), "seconds": round(time.perf_counter() - t0, 2)})
    return 1 if failed else 0


def cmd_eval(argv) -> int:
    from ..sim_core.__main__ import main as core_main
    return _delegate(core_main, ["eval", *argv])


def cmd_train(argv) -> int:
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

