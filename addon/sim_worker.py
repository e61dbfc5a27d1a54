"""A simulation worker process for ``batch --jobs K`` and ``sweep --jobs K``; never imports bpy.

Started by ``workers.WorkerPool`` as ``<python> sim_worker.py <extension root>``, with the parent's
module search path in ``PYTHONPATH`` (so numpy and mujoco resolve as in the parent: Blender's bundled
copies or the extension's wheels). It imports ``sim_core`` as a top-level package from the extension
root (sim_core uses only relative imports inside itself, so this is the same code the add-on runs as
``bl_ext.<repo>.catch_motion.sim_core``).

Why not ``multiprocessing``: inside Blender the add-on is ``bl_ext.<repo>.catch_motion``, a package that
exists only in a process where Blender registered the extension repository, so functions and dataclasses
pickled by reference cannot be unpickled in a plain Python child. Jobs and replies are JSON lines instead.

Protocol, one JSON object per line:
    stdin:  {"id": ..., "throw": ThrowSpec.to_dict(), "config": CatchConfig.to_dict(), "seed": int,
             "out": path of the .npz to write}
    stdout: {"id": ..., "ok": true, "outcome": ..., "strategy": ..., "wall": s}
            or {"id": ..., "ok": false, "error": "one line"}
"""

from __future__ import annotations

import json
import signal
import sys
import time


def serve(stdin, stdout) -> None:
    from sim_core.config import CatchConfig
    from sim_core.episode import simulate
    from sim_core.throws import ThrowSpec

    for line in stdin:
        if not line.strip():
            continue
        job = json.loads(line)
        t0 = time.perf_counter()
        try:
            result = simulate(ThrowSpec.from_dict(job["throw"]), CatchConfig(**job["config"]),
                              seed=int(job["seed"]))
            result.save(job["out"])
            reply = {"id": job["id"], "ok": True, "outcome": result.outcome, "strategy": result.strategy,
                     "wall": round(time.perf_counter() - t0, 4)}
        except Exception as e:   # noqa: BLE001 - reported to the parent as this take's failure
            reply = {"id": job["id"], "ok": False, "error": f"{type(e).__name__}: {e}".splitlines()[0]}
        stdout.write(json.dumps(reply) + "\n")
        stdout.flush()


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C reaches the whole group: the parent stops us
    sys.path[0] = sys.argv[1]     # the extension root instead of this script's folder (addon/)
    serve(sys.stdin, sys.stdout)
