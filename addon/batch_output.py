"""The files of a batch and how they stay consistent.

Output folder::

    summary.json               this run's takes: seed, index, outcome, strategy, files (paths relative to it)
    takes/<name>.json          one take: the action's catch_motion_result plus status, throw, files, key hash
    takes/<name>.npz           the simulated EpisodeResult (rebaked for --single-file and by hand)
    takes/<name>.blend         the take's scene (not with --single-file: then <blend name>.blend, a scene
                               per take)
    frames/<name>/frame_NNNN.png   with --render (or video/<name>.mp4 with --video)

A take is finished when its JSON says "ok", every file it lists exists (and its own .blend, unless the
run writes one file for all) and its settings (throw, seeds, strategy, schedule, fps, render options)
match this run's; ``--resume`` skips finished takes.

Interrupted work leaves the folder consistent:

- a take's files are written under temporary names in a private staging folder
  (``.catch_motion_partial_<host>_<pid>``, removed at the end, or by the next run if the process was
  killed outright) and moved into place together by ``StagedTake.commit``, the take JSON
  last, so a take's files appear together or not at all and an interrupted take is never mistaken for a
  finished one;
- a take of this run whose files on disk were made with other settings is removed before the work starts;
- the summary is replaced atomically at the start and after every take, and always lists each take of the
  run as it is on disk: its JSON, or status "pending" while it has none.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
from pathlib import Path

from ..sim_core.cli_args import json_safe, probe_writable
from .batch_jobs import BatchOptions, TakeJob

STAGING_PREFIX = ".catch_motion_partial_"


def check_writable(folder: Path) -> None:
    """Create ``folder`` if needed and prove that files can be written there; ValueError otherwise."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe_writable(folder)
    except OSError as e:
        raise ValueError(f"cannot write to the output folder {str(folder)!r}: {e.strerror or e}") from None


def write_json(path: Path, data) -> None:
    """Write ``data`` as strict JSON (non-finite numbers as null) to ``path`` atomically (a temporary file,
    then rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(json_safe(data), indent=1, allow_nan=False) + "\n")
    os.replace(tmp, path)


def settings_of(job: TakeJob, opts: BatchOptions) -> dict:
    """What a finished take must match to be skipped by --resume."""
    return {"throw": job.throw.to_dict(), "seed": job.seed, "strategy": job.strategy, "fps": opts.fps,
            "schedule": job.schedule, "policy": job.policy,
            "render": opts.render.to_dict() if opts.render else None}


def _running(pid: int) -> bool:
    """Whether a process ``pid`` exists on this machine."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True                    # it exists, under another user
    return True


class Layout:
    """Paths of one batch folder (see the module docstring)."""

    def __init__(self, out: Path, blend_name: str = "batch", flat: bool = False):
        self.out = Path(out)
        self.takes = self.out if flat else self.out / "takes"
        self.blend_name = blend_name
        self.staging = self.out / f"{STAGING_PREFIX}{socket.gethostname()}_{os.getpid()}"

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

    def take_files(self, name) -> list[Path]:
        """Every path take ``name`` may own, its JSON first."""
        return [self.json(name), self.npz(name), self.blend(name), self.frames(name), self.video(name)]

    def staged(self, path) -> Path:
        """Where ``path`` (a final path in the folder) is written before its take is committed."""
        return self.staging / os.path.relpath(path, self.out)

    def unstaged(self, path) -> Path:
        """The final path of the staged ``path``."""
        return self.out / os.path.relpath(path, self.staging)

    def open_staging(self) -> None:
        """Create the staging folder (its takes/ part too, where workers write results), removing those
        of runs on this machine whose process is gone (killed outright)."""
        for folder in self.out.glob(f"{STAGING_PREFIX}{socket.gethostname()}_*"):
            pid = folder.name.rsplit("_", 1)[-1]
            if pid.isdigit() and not _running(int(pid)):
                shutil.rmtree(folder, ignore_errors=True)
        self.staged(self.takes).mkdir(parents=True, exist_ok=True)

    def remove_staging(self) -> None:
        """Delete the staging folder and whatever is left in it."""
        shutil.rmtree(self.staging, ignore_errors=True)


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
    """The summary's line of one take (its JSON without the throw and settings)."""
    keys = ("name", "status", "seed", "suite_seed", "index", "tier", "outcome", "strategy", "reason",
            "catch_frame", "catch_time", "keys_sha1", "error", "files")
    return {k: data.get(k) for k in keys if k in data}


def _remove(path: Path) -> None:
    """Remove the file or folder ``path`` if it is there."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def remove_take(layout: Layout, name: str) -> None:
    """Remove every file of take ``name`` (its JSON first, so it is never seen half removed)."""
    for path in layout.take_files(name):
        _remove(path)


class StagedTake:
    """The files of one take, written under temporary names (``path``) and moved into place together
    (``commit``)."""

    def __init__(self, layout: Layout):
        self.layout = layout
        self.moves: list[tuple[Path, Path]] = []

    def path(self, final: Path) -> Path:
        """The temporary path to write ``final`` at (its folder is created)."""
        temp = self.layout.staged(final)
        temp.parent.mkdir(parents=True, exist_ok=True)
        if (temp, Path(final)) not in self.moves:
            self.moves.append((temp, Path(final)))
        return temp

    def commit_files(self) -> None:
        """Move every staged file that was written into place, replacing what was there."""
        for temp, final in self.moves:
            if temp.exists():
                _remove(final)
                final.parent.mkdir(parents=True, exist_ok=True)
                os.replace(temp, final)
        self.moves.clear()

    def commit(self, name: str, record: dict) -> None:
        """Replace take ``name``'s files by the staged ones, its JSON ``record`` first removed, then
        written last."""
        self.layout.json(name).unlink(missing_ok=True)
        self.commit_files()
        write_json(self.layout.json(name), record)


def _not_a_folder(path: Path) -> str:
    return f"cannot write into {str(path)!r}: it is a file, not a folder; remove it or choose another --out"


def check_files(paths) -> None:
    """ValueError with a one-line message if one of the file ``paths`` is a folder."""
    for path in paths:
        if Path(path).is_dir():
            raise ValueError(f"cannot write {str(path)!r}: it is a folder; remove it or choose another --out")


def check_outputs(layout: Layout, names: list[str], opts: BatchOptions) -> None:
    """Before any work: ValueError with a one-line message if a path the run writes cannot be written (a
    file where a folder goes, a folder where a file goes, a read-only folder); creates the folder."""
    folders = [layout.out, layout.takes] + ([layout.out / "frames", layout.out / "video"] if opts.render else [])
    for folder in folders:
        if folder.exists() and not folder.is_dir():
            raise ValueError(_not_a_folder(folder))
    files = [layout.out / opts.summary_name] if opts.summary_name else []
    files += [layout.single_blend()] if opts.single_file else []
    for name in names:
        files += [layout.json(name), layout.npz(name), layout.blend(name)]
        if opts.render and opts.render.video:
            files.append(layout.video(name))
        elif opts.render and layout.frames(name).exists() and not layout.frames(name).is_dir():
            raise ValueError(_not_a_folder(layout.frames(name)))
    check_files(files)
    for folder in folders[:2]:
        check_writable(folder)


def summary_counts(takes: list[dict]) -> dict:
    """Takes per outcome; "failed" and "pending" for takes that failed or are not made yet."""
    out = {}
    for t in takes:
        status = t.get("status")
        key = t.get("outcome") if status == "ok" else status if status == "pending" else "failed"
        out[key] = out.get(key, 0) + 1
    return out


def write_summary(layout: Layout, opts: BatchOptions, jobs: list[TakeJob], records: dict) -> None:
    """Replace the summary (atomically) with every take of ``jobs`` as it is on disk: its record, or
    status "pending" when it has none yet."""
    takes = [records.get(j.name) or {"name": j.name, "status": "pending"} for j in jobs]
    write_json(layout.out / opts.summary_name,
               {"command": opts.command, "fps": opts.fps, "render": opts.render.to_dict() if opts.render else None,
                "single_file": layout.rel(layout.single_blend()) if opts.single_file else None,
                "n": len(jobs), "complete": all(j.name in records for j in jobs), "counts": summary_counts(takes),
                "takes": [summary_entry(t) for t in takes]})
