"""Batches of takes: simulate many throws (optionally in worker processes), bake each into a .blend,
render it, and keep a summary. The engine behind the ``generate`` and ``batch`` commands.

What to make: ``batch_jobs``; simulation: ``workers``; the Blender scenes: ``batch_scenes``; the files
and how they stay consistent when a run is interrupted: ``batch_output``.
"""

from __future__ import annotations

import contextlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

import bpy

from ..sim_core.result import EpisodeResult
from . import keys
from .batch_jobs import BatchOptions, TakeJob
from .batch_output import (Layout, StagedTake, check_outputs, finished_take, remove_take, settings_of,
                           summary_counts, write_json, write_summary)
from .batch_scenes import (CatcherTemplate, build_take, fresh_file, key_hash, render_take, save_blend,
                           scene_context, stage_take)
from .cli_common import log
from .workers import simulate_all, start_pool


def _error_line(e: Exception) -> str:
    """The one-line message of a failed take."""
    return f"{type(e).__name__}: {e}".splitlines()[0]


@dataclass
class BatchReport:
    """What ``run_batch`` did. takes: the take JSON dicts in job order; done: takes made now; skipped:
    finished takes kept (--resume); failed: takes that failed; seconds: wall-clock time."""

    takes: list
    done: int
    skipped: int
    failed: int
    seconds: float
    summary_path: Path | None

    def counts(self) -> dict:
        return summary_counts(self.takes)


class _Run:
    """One run of ``run_batch``: its layout, options, the records of its takes and the summary."""

    def __init__(self, jobs: list[TakeJob], opts: BatchOptions):
        self.jobs, self.opts = jobs, opts
        self.layout = Layout(opts.out, opts.blend_name, opts.flat)
        self.records: dict[str, dict] = {}

    def record(self, name: str, data: dict) -> None:
        """Take ``name`` is on disk as ``data``; the summary says so."""
        self.records[name] = data
        if self.opts.summary_name:
            write_summary(self.layout, self.opts, self.jobs, self.records)

    def plan(self) -> list[TakeJob]:
        """The takes to make. Finished takes are kept (skipped with --resume, else replaced when their new
        files are ready); any other files of the run's takes (other settings, unfinished) are removed."""
        todo = []
        for job in self.jobs:
            done = finished_take(self.layout, job, self.opts)
            if done is not None:
                self.records[job.name] = done
            else:
                remove_take(self.layout, job.name)
            if done is None or not self.opts.resume:
                todo.append(job)
        return todo


def run_batch(jobs: list[TakeJob], opts: BatchOptions) -> BatchReport:
    """Make every take of ``jobs`` into ``opts.out`` (see ``batch_output``). Every path is checked first
    (ValueError). Failed takes are recorded with their error and do not stop the others."""
    t0 = time.perf_counter()
    names = [j.name for j in jobs]
    if len(set(names)) != len(names):
        raise ValueError("two takes of the batch have the same name")
    run = _Run(jobs, opts)
    check_outputs(run.layout, names, opts)
    todo = run.plan()
    skipped = len(jobs) - len(todo)
    if skipped:
        log(f"resume: {skipped} of {len(jobs)} takes already finished, {len(todo)} to do")
    template = CatcherTemplate()
    try:
        run.layout.open_staging()
        if opts.summary_name:
            write_summary(run.layout, opts, jobs, run.records)
        _run_todo(todo, run, template)
        if opts.single_file:
            _write_single_file(run)
    finally:
        template.remove()
        run.layout.remove_staging()
    takes = [run.records[j.name] for j in jobs]
    made = {j.name for j in todo}
    failed = sum(t.get("status") != "ok" for t in takes if opts.single_file or t["name"] in made)
    return BatchReport(takes, len(todo), skipped, failed, time.perf_counter() - t0,
                       run.layout.out / opts.summary_name if opts.summary_name else None)


def _run_todo(todo: list[TakeJob], run: _Run, template: CatcherTemplate) -> None:
    """Simulate, bake, render and commit the takes ``todo``, logging progress. The workers start first;
    an interrupt at any point after that (even before they are given a take) stops them at once."""
    pool = start_pool(todo, run.opts.jobs)
    try:
        _bake_todo(todo, run, template, pool)
    except BaseException:
        if pool is not None:
            pool.terminate()
        raise


def _bake_todo(todo: list[TakeJob], run: _Run, template: CatcherTemplate, pool) -> None:
    """``_run_todo``'s work with the worker ``pool`` (None: simulate in this process)."""
    layout, opts = run.layout, run.opts
    if todo and not opts.single_file:
        template.prepare()                      # while the workers start
    t0 = time.perf_counter()
    npz = {j.name: layout.staged(layout.npz(j.name)) for j in todo}
    results = simulate_all(todo, npz, fps=opts.fps, workers=opts.jobs, pool=pool)
    with contextlib.closing(results):           # an interrupt stops the workers at once
        for k, (job, result, error) in enumerate(results, 1):
            record = {"name": job.name, "seed": job.seed, **job.info, "throw": job.throw.to_dict(),
                      "strategy_requested": job.strategy, "settings": settings_of(job, opts)}
            staged = StagedTake(layout)
            if error is None:
                try:
                    staged.path(layout.npz(job.name))
                    record.update(_make_take(job, result, staged, opts, template), status="ok")
                except Exception as e:  # noqa: BLE001 - a failed take; the batch goes on
                    error = _error_line(e)
            if error is not None:
                record.update(status="failed", error=error)
                remove_take(layout, job.name)
                staged = StagedTake(layout)
            staged.commit(job.name, record)
            run.record(job.name, record)
            what = record.get("outcome", "FAILED: " + str(record.get("error")))
            elapsed = time.perf_counter() - t0
            log(f"[{k}/{len(todo)}] {job.name}: {what}   ({elapsed:.0f} s, "
                f"about {elapsed / k * (len(todo) - k):.0f} s to go)")


def _render_staged(scene, armature, take, result, name: str, staged: StagedTake, opts: BatchOptions) -> dict:
    """Render one take into staged files; returns its "frames" or "video" entry (final paths)."""
    layout = staged.layout
    out = render_take(scene, armature, take, result, staged.path(layout.frames(name)),
                      staged.path(layout.video(name)) if opts.render.video else None, opts.render)
    scene.render.filepath = str(layout.unstaged(scene.render.filepath))   # the saved file renders in place
    if opts.render.video:
        return {"video": layout.rel(layout.video(name))}
    return {"frames": [layout.rel(layout.frames(name) / Path(p).name) for p in out]}


def _make_take(job, result, staged: StagedTake, opts: BatchOptions, template: CatcherTemplate) -> dict:
    """Bake (and render) one take in a file of its own into staged files; returns its JSON fields."""
    layout = staged.layout
    objs = template.open(bpy.context)
    context = bpy.context
    context.scene.name = job.name
    armature, take = build_take(context, job, result, fps=opts.fps, objs=objs)
    stage_take(context.scene, armature, result, opts.render)
    files = {"result": layout.rel(layout.npz(job.name))}
    if opts.render and not opts.single_file:
        files.update(_render_staged(context.scene, armature, take, result, job.name, staged, opts))
    info = json.loads(take.action[keys.RESULT_PROPERTY])
    if opts.single_file:
        files["blend"] = layout.rel(layout.single_blend())
    else:
        save_blend(staged.path(layout.blend(job.name)))
        files["blend"] = layout.rel(layout.blend(job.name))
    return {**info, "take": take.name, "frames_baked": take.frame_end - take.frame_start + 1,
            "keys_sha1": key_hash(take.action, take.ball_action), "files": files}


def _write_single_file(run: _Run) -> None:
    """All finished takes in one .blend, one scene per take (named after it), rebaked from their .npz;
    with --render, each scene is rendered unless its frames are already there."""
    layout, opts = run.layout, run.opts
    fresh_file()
    first = bpy.context.scene
    made = 0
    for job in run.jobs:
        rec = run.records.get(job.name)
        if not rec or rec.get("status") != "ok":
            continue
        try:
            result = EpisodeResult.load(layout.npz(job.name))
            scene = first if made == 0 else bpy.data.scenes.new(job.name)
            scene.name = job.name
            with scene_context(scene) as context:
                armature, take = build_take(context, job, result, fps=opts.fps)
                stage_take(scene, armature, result, opts.render)
                if opts.render:
                    _render_missing(scene, armature, take, result, job, rec, run)
            made += 1
        except Exception as e:  # noqa: BLE001 - this take fails, the file gets the others
            rec.update(status="failed", error=_error_line(e))
            write_json(layout.json(job.name), rec)
            run.record(job.name, rec)
            log(f"{job.name}: FAILED in the single file: {rec['error']}")
    if made:
        if bpy.context.window is not None:
            bpy.context.window.scene = first
        staged = StagedTake(layout)
        save_blend(staged.path(layout.single_blend()))
        staged.commit_files()
        log(f"wrote {layout.single_blend()} ({made} scenes)")


def _render_missing(scene, armature, take, result, job, rec: dict, run: _Run) -> None:
    """Render a take of the single file unless its frames (or video) are already there."""
    files = rec.setdefault("files", {})
    have = files.get("video") or files.get("frames")
    if have and all((run.layout.out / f).exists() for f in ([have] if isinstance(have, str) else have)):
        return
    staged = StagedTake(run.layout)
    files.pop("video", None)
    files.pop("frames", None)
    files.update(_render_staged(scene, armature, take, result, job.name, staged, run.opts))
    staged.commit(job.name, rec)
    run.record(job.name, rec)
