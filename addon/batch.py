"""Batches of takes: simulate many throws (optionally in worker processes), bake each into a .blend,
render it, and keep a summary. The engine behind the ``generate``, ``batch`` and ``demo`` commands.

A take is identified by its name, which is derived from what defines it, never from the order of a run:
suite take ``s<seed>_i<index>`` is throw ``index`` of the standard suite with ``seed``
(``sim_core.throws.suite_throw``, which depends only on (seed, index)), simulated with seed
``seed * 100003 + index`` (the same as ``python -m sim_core eval``). So a batch over indices [0, 10) gives
the same takes as two batches over [0, 5) and [5, 10), on one machine or many.

Output folder::

    summary.json               this run's takes: seed, index, outcome, strategy, files (paths relative to it)
    takes/<name>.json          one take: the action's catch_motion_result plus status, throw, files, key hash
    takes/<name>.npz           the simulated EpisodeResult (rebaked for --single-file and by hand)
    takes/<name>.blend         the take's scene (not with --single-file: then <blend name>.blend, a scene
                               per take)
    frames/<name>/frame_NNNN.png   with --render (or video/<name>.mp4 with --video)

A take is finished when its JSON says "ok", every file it lists exists (and its own .blend, unless the
run writes one file for all) and its settings (throw, seeds, strategy, schedule, fps, render options)
match this run's; ``--resume`` skips finished takes. The take JSON is
written last (atomically), so an interrupted take is never mistaken for a finished one.
"""

from __future__ import annotations

import hashlib
import json
import os
import queue
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import bpy
import numpy as np

from . import bake, keys, render, scene_setup
from ..sim_core.config import CatchConfig
from ..sim_core.result import EpisodeResult, jsonable
from ..sim_core.throws import TIERS, ThrowSpec, episode_seed, suite_throw

EXTENSION_ROOT = Path(__file__).resolve().parent.parent
WORKER_SCRIPT = Path(__file__).resolve().parent / "sim_worker.py"


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


# ---- what to simulate -----------------------------------------------------------------------------

@dataclass(frozen=True)
class TakeJob:
    """One take to make. name: file-safe, unique in the batch. seed: the simulation seed.
    info: where the throw came from (suite_seed, index, tier, arrival, flight_time), JSON-ready."""

    name: str
    throw: ThrowSpec
    seed: int
    strategy: str = "auto"
    info: dict = field(default_factory=dict)
    arrival: tuple | None = None
    flight_time: float | None = None
    schedule: str = CatchConfig.schedule   # phase timing: the learned "policy" or the "fixed" thresholds
    policy: str = ""                 # policy .npz for schedule "policy" ("" = the bundled default)


def suite_take_name(seed: int, index: int, tiers=TIERS) -> str:
    """``s<seed>_i<index>``; with a tier selection other than all tiers ``s<seed>_<tiers>_i<index>``
    (the selection changes the throws)."""
    tag = "" if tuple(tiers) == tuple(TIERS) else "_" + "+".join(tiers)
    return f"s{int(seed)}{tag}_i{int(index):05d}"


def suite_jobs(seed: int, indices, *, tiers=TIERS, strategy: str = "auto") -> list[TakeJob]:
    """Takes for throws ``indices`` of the standard suite with ``seed``."""
    jobs = []
    for i in indices:
        st = suite_throw(seed, i, tuple(tiers))
        jobs.append(TakeJob(name=suite_take_name(seed, i, tiers), throw=st.throw, seed=episode_seed(seed, i),
                            strategy=strategy, arrival=tuple(st.arrival), flight_time=st.flight_time,
                            info={"suite_seed": int(seed), "index": int(i), "tier": st.tier,
                                  "tiers": list(tiers)}))
    return jobs


def list_jobs(items: list, *, seed: int = 0, strategy: str = "auto") -> list[TakeJob]:
    """Takes for a JSON list of throws: each item is ``ThrowSpec.from_dict``'s input (an aim
    {"release", "arrival", "flight_time"} or {"release", "velocity"}, optional "ball"), plus optional
    "name", "seed" (default ``seed`` + position) and "strategy". Raises ValueError naming the bad item."""
    if not isinstance(items, list) or not items:
        raise ValueError("the throws file must hold a non-empty JSON list of throws")
    jobs, names = [], set()
    for k, item in enumerate(items):
        where = f"throw {k} of the list"
        if not isinstance(item, dict):
            raise ValueError(f"{where} is not a JSON object")
        try:
            throw = ThrowSpec.from_dict(item)
        except (KeyError, TypeError) as e:
            raise ValueError(f"{where} lacks {e}; give release + arrival + flight_time, or release + velocity")
        except ValueError as e:
            raise ValueError(f"{where}: {e}") from e
        name = str(item.get("name", f"t{k:05d}"))
        if not name or any(c in name for c in '/\\:*?"<>|') or name in names:
            raise ValueError(f"{where}: name {name!r} is empty, repeated or not a file name")
        names.add(name)
        strat = str(item.get("strategy", strategy)).lower()
        CatchConfig(strategy=strat)                              # checks the value
        jobs.append(TakeJob(name=name, throw=throw, seed=int(item.get("seed", seed + k)), strategy=strat,
                            arrival=tuple(item["arrival"]) if "arrival" in item else None,
                            flight_time=float(item["flight_time"]) if "flight_time" in item else None,
                            info={"list_index": k}))
    return jobs


@dataclass(frozen=True)
class RenderOptions:
    """What ``--render`` makes. engine: WORKBENCH, EEVEE or CYCLES. resolution: (w, h) px.
    frame_step: render every n-th frame. video: an .mp4 instead of PNG frames."""

    engine: str = "WORKBENCH"
    resolution: tuple = (640, 360)
    frame_step: int = 1
    video: bool = False
    samples: int = 16

    def to_dict(self) -> dict:
        return {"engine": self.engine, "resolution": list(self.resolution), "frame_step": self.frame_step,
                "video": self.video, "samples": self.samples}


@dataclass
class BatchOptions:
    out: Path
    fps: int = 30
    render: RenderOptions | None = None
    single_file: bool = False
    blend_name: str = "batch"
    resume: bool = False
    jobs: int = 1
    summary_name: str | None = "summary.json"     # None: no summary (generate)
    command: str = "batch"
    flat: bool = False                              # take files in ``out`` itself, not ``out/takes``


# ---- simulation: in this process or in worker processes -------------------------------------------

def _config(job: TakeJob, fps: int) -> CatchConfig:
    return CatchConfig(fps=float(fps), strategy=job.strategy, schedule=job.schedule, policy=job.policy)


class WorkerPool:
    """``k`` simulation worker processes (``sim_worker.py``) fed JSON lines; see that module for why."""

    def __init__(self, k: int):
        import mujoco
        paths = []
        for mod in (np, mujoco):
            p = str(Path(mod.__file__).resolve().parent.parent)
            if p not in paths:
                paths.append(p)
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(paths + [env["PYTHONPATH"]] if env.get("PYTHONPATH") else paths)
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):   # one core per worker
            env.setdefault(var, "1")
        self.replies: queue.Queue = queue.Queue()
        self.procs = []
        for w in range(k):
            p = subprocess.Popen([sys.executable, str(WORKER_SCRIPT), str(EXTENSION_ROOT)], stdin=subprocess.PIPE,
                                 stdout=subprocess.PIPE, text=True, bufsize=1, env=env)
            threading.Thread(target=self._read, args=(w, p), daemon=True).start()
            self.procs.append(p)

    def _read(self, w: int, p) -> None:
        for line in p.stdout:
            try:
                self.replies.put((w, json.loads(line)))
            except json.JSONDecodeError:
                continue
        self.replies.put((w, None))          # the worker exited

    def run(self, work: list[tuple[str, dict]]):
        """Yield (id, reply) for every (id, job) in ``work`` in completion order. Each worker holds at most
        two jobs, so the parent can bake while the workers simulate."""
        pending = list(work)[::-1]
        busy = {w: [] for w in range(len(self.procs))}

        def feed(w):
            while pending and len(busy[w]) < 2 and self.procs[w].poll() is None:
                jid, job = pending.pop()
                busy[w].append(jid)
                try:
                    self.procs[w].stdin.write(json.dumps(dict(job, id=jid)) + "\n")
                    self.procs[w].stdin.flush()
                except OSError:
                    break

        for w in busy:
            feed(w)
        while any(busy.values()):
            w, reply = self.replies.get()
            if reply is None:              # worker died: its jobs fail, the others carry on
                for jid in busy[w]:
                    yield jid, {"ok": False, "error": "the worker process exited unexpectedly"}
                busy[w] = []
                alive = [v for v in busy if self.procs[v].poll() is None]
                if not alive:
                    while pending:
                        yield pending.pop()[0], {"ok": False, "error": "no worker process left"}
                continue
            busy[w].remove(reply["id"])
            feed(w)
            yield reply["id"], reply
            for v in busy:               # a dead worker's share goes to the others
                feed(v)

    def close(self) -> None:
        for p in self.procs:
            try:
                p.stdin.close()
            except OSError:
                pass
        for p in self.procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()


def start_pool(jobs: list, workers: int) -> "WorkerPool | None":
    """Worker processes for ``simulate_all`` (None when one process is enough). Start them early: each
    spends a moment importing and settling the catcher before its first take."""
    return WorkerPool(min(workers, len(jobs))) if workers > 1 and len(jobs) > 1 else None


def simulate_all(jobs: list[TakeJob], npz_paths: dict, *, fps: int, workers: int, pool=None):
    """Simulate ``jobs``, saving each result to ``npz_paths[name]``. Yields (job, EpisodeResult or None,
    error or None) as takes finish (in order with one worker, in completion order with several).
    pool: workers from ``start_pool`` (closed here), else they are started here if ``workers`` > 1."""
    if pool is None:
        pool = start_pool(jobs, workers)
    if pool is None:
        from ..sim_core.episode import simulate
        for job in jobs:
            try:
                result = simulate(job.throw, _config(job, fps), seed=job.seed)
                result.save(npz_paths[job.name])
                yield job, result, None
            except Exception as e:   # noqa: BLE001 - a failed take; the batch goes on
                yield job, None, f"{type(e).__name__}: {e}".splitlines()[0]
        return
    by_name = {j.name: j for j in jobs}
    try:
        work = [(j.name, {"throw": j.throw.to_dict(), "config": _config(j, fps).to_dict(), "seed": j.seed,
                          "out": str(npz_paths[j.name])}) for j in jobs]
        for name, reply in pool.run(work):
            job = by_name[name]
            if not reply.get("ok"):
                yield job, None, reply.get("error", "simulation failed")
                continue
            try:
                yield job, EpisodeResult.load(npz_paths[name]), None
            except ValueError as e:
                yield job, None, str(e)
    finally:
        pool.close()


# ---- Blender scenes -------------------------------------------------------------------------------

def fresh_file() -> None:
    """An empty file from the factory startup (no user startup file), keeping preferences and add-ons."""
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)


def _aim_target(job: TakeJob, result) -> tuple:
    """Where the scene's target empty goes: the aim's arrival, else the ball where it crosses Y = 0."""
    if job.arrival is not None:
        return tuple(job.arrival)
    t = job.throw.time_at_plane(0.0)
    return tuple(job.throw.position(t if np.isfinite(t) else 1.0))


class CatcherTemplate:
    """A file holding just the bundled catcher (built once with ``add_catcher``), reopened for every take:
    building the mannequin costs about 0.3 s, reopening the file a few milliseconds."""

    def __init__(self):
        import tempfile
        self.folder = Path(tempfile.mkdtemp(prefix="catch_motion_template_"))   # private: shards may share out
        self.path = self.folder / "catcher.blend"
        self.ready = False

    def prepare(self) -> None:
        """Build and save the template (once)."""
        if not self.ready:
            fresh_file()
            scene_setup.add_catcher(bpy.context, location=(0.0, 0.0, 0.0))
            bpy.ops.wm.save_as_mainfile(filepath=str(self.path), copy=True, check_existing=False)
            self.ready = True

    def open(self, context) -> "scene_setup.CatcherObjects":
        """A file with only the catcher, its thrower and target; returns them (the armature is active)."""
        self.prepare()
        bpy.ops.wm.open_mainfile(filepath=str(self.path), load_ui=False)
        context = bpy.context
        settings = context.scene.catch_motion
        arm = context.view_layer.objects.active
        return scene_setup.CatcherObjects(arm, bpy.data.objects[f"{arm.name} Mannequin"], settings.thrower,
                                          settings.target)

    def remove(self) -> None:
        import shutil
        shutil.rmtree(self.folder, ignore_errors=True)


def build_take(context, job: TakeJob, result, *, fps: int, take_name: str | None = None, objs=None):
    """In ``context.scene``: the catcher (``objs``, or a new one from ``add_catcher``) with its
    thrower/target aimed as ``job``, the panel settings of the job, and ``result`` baked.
    Returns (armature, keys.Take)."""
    scene = context.scene
    scene.render.fps, scene.render.fps_base = int(fps), 1.0
    scene.frame_start = 1
    if objs is None:
        objs = scene_setup.add_catcher(context, location=(0.0, 0.0, 0.0))
    objs.thrower.location = job.throw.release
    objs.target.location = _aim_target(job, result)
    settings = scene.catch_motion
    if job.flight_time is not None:
        settings.flight_time = job.flight_time
    settings.ball_mass, settings.ball_radius = job.throw.ball.mass, job.throw.ball.radius
    settings.strategy = job.strategy.upper()
    settings.seed = int(job.seed) if 0 <= job.seed < 2**31 else 0
    take = bake.bake_take(objs.armature, result, scene=scene, name=take_name or f"{keys.TAKE_PREFIX}.{job.name}")
    from .operators import take_summary
    settings.last_result = take_summary(take, result)
    return objs.armature, take


def key_hash(*actions) -> str:
    """SHA-1 of every key (frame, value) of ``actions`` with its data path: equal takes, equal hashes."""
    h = hashlib.sha1()
    for action in actions:
        for fc in sorted(keys.action_fcurves(action), key=lambda c: (c.data_path, c.array_index)):
            co = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
            fc.keyframe_points.foreach_get("co", co)
            h.update(f"{fc.data_path}[{fc.array_index}]".encode())
            h.update(co.tobytes())
    return h.hexdigest()


def stage_take(scene, armature, result, opts: RenderOptions | None) -> None:
    """Floor, camera framing the catcher and the ball, render settings (defaults without --render)."""
    opts = opts or RenderOptions()
    render.setup_stage(scene, armature, result, engine=opts.engine, resolution=opts.resolution,
                       samples=opts.samples)


def render_take(scene, armature, take, result, frames_dir: Path, video_path: Path, opts: RenderOptions) -> list[str]:
    """Render one take whose stage is set (``stage_take``): PNG frames or a video. Returns the files."""
    if opts.video:
        video_path.parent.mkdir(parents=True, exist_ok=True)
        return [render.render_video(scene, video_path, frame_step=opts.frame_step)]
    frames = range(take.frame_start, take.frame_end + 1, max(1, opts.frame_step))
    return render.render_frames(scene, frames, frames_dir)


def save_blend(path: Path) -> None:
    """Save the open file as ``path`` (replacing it without a .blend1 backup)."""
    path = Path(path)
    if path.exists():
        path.unlink()
    bpy.ops.wm.save_as_mainfile(filepath=str(path), check_existing=False)


# ---- files and the summary ------------------------------------------------------------------------

def check_writable(folder: Path) -> None:
    """Create ``folder`` if needed and prove that files can be written there; ValueError otherwise."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".catch_motion_write_test_{os.getpid()}"
        probe.write_text("ok")
        probe.unlink()
    except OSError as e:
        raise ValueError(f"cannot write to the output folder {str(folder)!r}: {e.strerror or e}") from None


def write_json(path: Path, data) -> None:
    """Write ``data`` as JSON to ``path`` atomically (a temporary file, then rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=1, default=jsonable) + "\n")
    os.replace(tmp, path)


def settings_of(job: TakeJob, opts: BatchOptions) -> dict:
    """What a finished take must match to be skipped by --resume."""
    return {"throw": job.throw.to_dict(), "seed": job.seed, "strategy": job.strategy, "fps": opts.fps,
            "schedule": job.schedule, "policy": job.policy,
            "render": opts.render.to_dict() if opts.render else None}


class Layout:
    """Paths of one batch folder (see the module docstring)."""

    def __init__(self, out: Path, blend_name: str = "batch", flat: bool = False):
        self.out = Path(out)
        self.takes = self.out if flat else self.out / "takes"
        self.blend_name = blend_name

    def json(self, name):
        return self.takes / f"{name}.json"

    def npz(self, name):
        return self.takes / f"{name}.npz"

    def blend(self, name):
        return self.takes / f"{name}.blend"

    def frames(self, name):
        return self.out / "frames" / name

    def video(self, name):
        return self.out / "video" / f"{name}.mp4"

    def single_blend(self):
        return self.out / f"{self.blend_name}.blend"

    def rel(self, path) -> str:
        return os.path.relpath(path, self.out).replace(os.sep, "/")


def finished_take(layout: Layout, job: TakeJob, opts: BatchOptions) -> dict | None:
    """The take's JSON if it is finished with the same settings and all its files exist, else None."""
    path = layout.json(job.name)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if data.get("status") != "ok" or data.get("settings") != json.loads(json.dumps(settings_of(job, opts))):
        return None
    files = data.get("files", {})
    listed = [files.get("result")] + list(files.get("frames", [])) + [files.get("video")]
    for f in listed:
        if f and not (layout.out / f).exists():
            return None
    if not files.get("result"):
        return None
    if not opts.single_file:             # its own .blend (a single file is rebuilt from the results anyway)
        if not layout.blend(job.name).exists():
            return None
        data["files"] = dict(files, blend=layout.rel(layout.blend(job.name)))
    else:
        data["files"] = dict(files, blend=layout.rel(layout.single_blend()))
    return data


def summary_entry(data: dict) -> dict:
    keys = ("name", "status", "seed", "suite_seed", "index", "tier", "outcome", "strategy", "reason",
            "catch_frame", "catch_time", "keys_sha1", "error", "files")
    return {k: data.get(k) for k in keys if k in data}


# ---- the batch ------------------------------------------------------------------------------------

@dataclass
class BatchReport:
    takes: list            # per take JSON dicts, in job order
    done: int
    skipped: int
    failed: int
    seconds: float
    summary_path: Path

    def counts(self) -> dict:
        out = {}
        for t in self.takes:
            key = t.get("outcome") if t.get("status") == "ok" else "failed"
            out[key] = out.get(key, 0) + 1
        return out


def run_batch(jobs: list[TakeJob], opts: BatchOptions, *, after_bake=None) -> BatchReport:
    """Make every take of ``jobs`` into ``opts.out`` (see the module docstring). Failed takes are recorded
    with their error and do not stop the others. ``after_bake(job, result, scene, armature, take)`` runs
    with each take's scene open, before it is saved (the demo renders its strip there)."""
    t0 = time.perf_counter()
    layout = Layout(opts.out, opts.blend_name, opts.flat)
    check_writable(layout.out)
    check_writable(layout.takes)
    names = [j.name for j in jobs]
    if len(set(names)) != len(names):
        raise ValueError("two takes of the batch have the same name")

    records: dict[str, dict] = {}
    todo = []
    for job in jobs:
        done = finished_take(layout, job, opts) if opts.resume else None
        if done is not None:
            records[job.name] = done
        else:
            todo.append(job)
    skipped = len(jobs) - len(todo)
    if skipped:
        log(f"resume: {skipped} of {len(jobs)} takes already finished, {len(todo)} to do")
    npz = {j.name: layout.npz(j.name) for j in todo}
    for j in todo:                                   # a redone take is unfinished until its JSON is back
        layout.json(j.name).unlink(missing_ok=True)

    template = CatcherTemplate()
    try:
        _run_todo(todo, npz, layout, opts, after_bake, template, records)
    finally:
        template.remove()
    failed = sum(records[j.name].get("status") != "ok" for j in todo)

    if opts.single_file:
        _write_single_file(jobs, records, layout, opts)
        failed = sum(records[j.name].get("status") != "ok" for j in jobs if j.name in records)

    takes = [records[j.name] for j in jobs]
    summary_path = layout.out / opts.summary_name if opts.summary_name else None
    report = BatchReport(takes, len(todo), skipped, failed, time.perf_counter() - t0, summary_path)
    if summary_path is not None:
        write_json(summary_path, {"command": opts.command, "fps": opts.fps,
                                  "render": opts.render.to_dict() if opts.render else None,
                                  "single_file": layout.rel(layout.single_blend()) if opts.single_file else None,
                                  "n": len(jobs), "counts": report.counts(),
                                  "takes": [summary_entry(t) for t in takes]})
    return report


def _run_todo(todo, npz, layout, opts, after_bake, template, records) -> None:
    pool = start_pool(todo, opts.jobs)
    if todo and not opts.single_file:
        template.prepare()                      # while the workers start
    t0 = time.perf_counter()
    for k, (job, result, error) in enumerate(simulate_all(todo, npz, fps=opts.fps, workers=opts.jobs, pool=pool),
                                             1):
        record = {"name": job.name, "seed": job.seed, **job.info, "throw": job.throw.to_dict(),
                  "strategy_requested": job.strategy, "settings": settings_of(job, opts)}
        if error is None:
            try:
                record.update(_make_take(job, result, layout, opts, after_bake, template))
                record["status"] = "ok"
            except Exception as e:  # noqa: BLE001
                error = f"{type(e).__name__}: {e}".splitlines()[0]
        if error is not None:
            record.update(status="failed", error=error)
        write_json(layout.json(job.name), record)
        records[job.name] = record
        what = record.get("outcome", "FAILED: " + str(record.get("error")))
        elapsed = time.perf_counter() - t0
        eta = elapsed / k * (len(todo) - k)
        log(f"[{k}/{len(todo)}] {job.name}: {what}   ({elapsed:.0f} s, about {eta:.0f} s to go)")


def _make_take(job, result, layout: Layout, opts: BatchOptions, after_bake, template: CatcherTemplate) -> dict:
    """Bake (and render) one take in a file of its own; returns its JSON fields."""
    objs = template.open(bpy.context)
    context = bpy.context
    context.scene.name = job.name
    armature, take = build_take(context, job, result, fps=opts.fps, objs=objs)
    stage_take(context.scene, armature, result, opts.render)
    files = {"result": layout.rel(layout.npz(job.name))}
    if after_bake is not None:
        files.update(after_bake(job, result, context.scene, armature, take) or {})
    if opts.render and not opts.single_file:
        out = render_take(context.scene, armature, take, result, layout.frames(job.name), layout.video(job.name),
                          opts.render)
        if opts.render.video:
            files["video"] = layout.rel(out[0])
        else:
            files["frames"] = [layout.rel(p) for p in out]
    info = json.loads(take.action[keys.RESULT_PROPERTY])
    if opts.single_file:
        files["blend"] = layout.rel(layout.single_blend())
    else:
        save_blend(layout.blend(job.name))
        files["blend"] = layout.rel(layout.blend(job.name))
    return {**info, "take": take.name, "frames_baked": take.frame_end - take.frame_start + 1,
            "keys_sha1": key_hash(take.action, take.ball_action), "files": files}


def _write_single_file(jobs, records, layout: Layout, opts: BatchOptions) -> None:
    """All finished takes in one .blend, one scene per take (named after it), rebaked from their .npz;
    with --render, each scene is rendered unless its frames are already there."""
    fresh_file()
    first = bpy.context.scene
    made = 0
    for job in jobs:
        rec = records.get(job.name)
        if not rec or rec.get("status") != "ok":
            continue
        try:
            result = EpisodeResult.load(layout.npz(job.name))
            scene = first if made == 0 else bpy.data.scenes.new(job.name)
            scene.name = job.name
            with _scene_context(scene) as context:
                armature, take = build_take(context, job, result, fps=opts.fps)
                stage_take(scene, armature, result, opts.render)
                if opts.render:
                    _render_missing(scene, armature, take, result, job, rec, layout, opts)
            made += 1
        except Exception as e:  # noqa: BLE001 - this take fails, the file gets the others
            rec.update(status="failed", error=f"{type(e).__name__}: {e}".splitlines()[0])
            write_json(layout.json(job.name), rec)
            log(f"{job.name}: FAILED in the single file: {rec['error']}")
    if made:
        if bpy.context.window is not None:
            bpy.context.window.scene = first
        save_blend(layout.single_blend())
        log(f"wrote {layout.single_blend()} ({made} scenes)")


def _render_missing(scene, armature, take, result, job, rec, layout, opts) -> None:
    """Render a take of the single file unless its frames (or video) are already there."""
    files = rec.setdefault("files", {})
    have = files.get("video") or files.get("frames")
    if have and all((layout.out / f).exists() for f in ([have] if isinstance(have, str) else have)):
        return
    out = render_take(scene, armature, take, result, layout.frames(job.name), layout.video(job.name), opts.render)
    if opts.render.video:
        files["video"] = layout.rel(out[0])
    else:
        files["frames"] = [layout.rel(p) for p in out]
    write_json(layout.json(job.name), rec)


class _scene_context:
    """Make ``scene`` the window's scene (or override the context) while building it."""

    def __init__(self, scene):
        self.scene = scene
        self.override = None

    def __enter__(self):
        win = bpy.context.window
        if win is not None:
            win.scene = self.scene
            return bpy.context
        self.override = bpy.context.temp_override(scene=self.scene, view_layer=self.scene.view_layers[0],
                                                  collection=self.scene.collection)
        self.override.__enter__()
        return bpy.context

    def __exit__(self, *exc):
        if self.override is not None:
            self.override.__exit__(*exc)
        return False
