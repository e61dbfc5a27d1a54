"""What a batch makes: its takes (``TakeJob``, from the standard suite or a JSON list of throws) and its
options (frame rate, rendering, file layout, workers).

A take is identified by its name, which is derived from what defines it, never from the order of a run:
suite take ``s<seed>_i<index>`` is throw ``index`` of the standard suite with ``seed``
(``sim_core.throws.suite_throw``, which depends only on (seed, index)), simulated with seed
``seed * 100003 + index`` (the same as ``python -m sim_core eval``). So a batch over indices [0, 10) gives
the same takes as two batches over [0, 5) and [5, 10), on one machine or many.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..sim_core.config import CatchConfig
from ..sim_core.throws import TIERS, ThrowSpec, episode_seed, suite_throw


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
    """How a batch runs: output folder ``out``, frame rate, rendering (None: no renders), one .blend for
    all takes (``single_file``, named ``blend_name``), skipping finished takes (``resume``), the number of
    simulation worker processes (``jobs``) and the summary file's name."""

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


def job_config(job: TakeJob, fps: int) -> CatchConfig:
    """The simulation settings of ``job`` at ``fps`` output frames/s."""
    return CatchConfig(fps=float(fps), strategy=job.strategy, schedule=job.schedule, policy=job.policy)
