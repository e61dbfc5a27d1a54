"""The ``demo`` command: the default throw on the bundled rig, saved as <out>/demo.blend, and a strip of
frames from the ball coming into view to the hold, <out>/demo.png."""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

import bpy
import numpy as np

from ..sim_core.result import PHASES
from . import keys, render
from .batch_jobs import TakeJob, job_config
from .batch_output import check_files, check_writable
from .batch_scenes import build_take, fresh_file, save_blend
from .cli_common import DEFAULT_FLIGHT, UsageError, default_throw, emit, log, with_schedule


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
    check_files([out / "demo.blend", out / "demo.png"])
    check_writable(out)
    throw, arrival = default_throw()
    job = TakeJob(name="demo", throw=throw, seed=a.seed, strategy=a.strategy, arrival=arrival,
                  flight_time=DEFAULT_FLIGHT)
    job = with_schedule([job], a)[0]
    from ..sim_core.episode import simulate
    t0 = time.perf_counter()
    result = simulate(throw, job_config(job, a.fps), seed=a.seed)
    log(f"demo: simulated {result.times[-1]:.2f} s in {time.perf_counter() - t0:.2f} s: {result.outcome}")
    fresh_file()
    context = bpy.context
    context.scene.name = "Catch Demo"
    armature, take = build_take(context, job, result, fps=a.fps)
    scene = context.scene
    frames = strip_frames(result, a.frames)
    stage = render.setup_stage(scene, armature, result, engine=a.engine, resolution=a.resolution, caption=True,
                               frames=frames, span=STRIP_SPAN + 0.1)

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
    save_blend(blend)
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

