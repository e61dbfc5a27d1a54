"""The ``bench`` command: the time of one Generate Catch in Blender, and batch takes per minute with one
and two worker processes."""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import bpy
import numpy as np

from . import batch, keys
from .batch_jobs import BatchOptions, suite_jobs
from .batch_scenes import fresh_file
from .cli_common import emit, log


def time_generate(repeat: int = 3) -> dict:
    """Seconds of one ``catch_motion.generate`` (click to keys) for the default throw at 30 fps, median of
    ``repeat`` runs on a fresh catcher."""
    fresh_file()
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
            opts = BatchOptions(out=tmp, fps=fps, jobs=jobs)
            cpu0 = _cpu_seconds()
            report = batch.run_batch(suite_jobs(0, range(count)), opts)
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

