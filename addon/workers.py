"""Simulation for batches and sweeps: in this process, or in ``k`` worker processes (``sim_worker.py``)
fed JSON lines, so Blender bakes one take while the workers simulate the next ones."""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np

from ..sim_core.result import EpisodeResult
from .batch_jobs import TakeJob, job_config

EXTENSION_ROOT = Path(__file__).resolve().parent.parent
WORKER_SCRIPT = Path(__file__).resolve().parent / "sim_worker.py"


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
        """Let the workers finish (end of input) and wait for them; kill one that does not exit in 10 s."""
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

    def terminate(self) -> None:
        """Stop the workers now (the batch was interrupted or failed)."""
        for p in self.procs:
            if p.poll() is None:
                p.terminate()
        for p in self.procs:
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()


def start_pool(jobs: list, workers: int) -> "WorkerPool | None":
    """Worker processes for ``simulate_all`` (None when one process is enough). Start them early: each
    spends a moment importing and settling the catcher before its first take."""
    return WorkerPool(min(workers, len(jobs))) if workers > 1 and len(jobs) > 1 else None


def simulate_all(jobs: list[TakeJob], npz_paths: dict, *, fps: int, workers: int, pool=None):
    """Simulate ``jobs``, saving each result to ``npz_paths[name]``. Yields (job, EpisodeResult or None,
    error or None) as takes finish (in order with one worker, in completion order with several).
    pool: workers from ``start_pool`` (closed here, or terminated if the run is interrupted or the generator
    is closed early), else they are started here if ``workers`` > 1."""
    if pool is None:
        pool = start_pool(jobs, workers)
    if pool is None:
        from ..sim_core.episode import simulate
        for job in jobs:
            try:
                result = simulate(job.throw, job_config(job, fps), seed=job.seed)
                result.save(npz_paths[job.name])
                yield job, result, None
            except Exception as e:   # noqa: BLE001 - a failed take; the batch goes on
                yield job, None, f"{type(e).__name__}: {e}".splitlines()[0]
        return
    by_name = {j.name: j for j in jobs}
    try:
        work = [(j.name, {"throw": j.throw.to_dict(), "config": job_config(j, fps).to_dict(), "seed": j.seed,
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
    except BaseException:                # interrupted (or the caller stopped early): stop the workers now
        pool.terminate()
        raise
    pool.close()
