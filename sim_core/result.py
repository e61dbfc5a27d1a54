"""The plain result of one simulated episode: arrays at the output frame rate plus events and diagnostics.

It holds no MuJoCo or Blender objects, so it can be saved (``.npz`` without pickle), sent between
processes and baked later. Positions and orientations are in the catcher frame (metres, Z up, facing -Y);
quaternions are (w, x, y, z).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .realism import episode_measures

PHASES = ("ready", "reaching", "adapting", "catching")
OUTCOMES = ("caught", "fell", "missed", "declined")
FORMAT_VERSION = 1


@dataclass
class EpisodeResult:
    """One episode.

    fps: output frames per second. times: (F,) s since release (frame 0 is the release).
    body_names: the 15 body (= bone) names. body_pos: (F, 15, 3) m; body_quat: (F, 15, 4) world
    orientation of each body frame. rest_pos (15, 3), rest_quat (15, 4): the body frames in the model's
    rest pose (the bone rest pose of the bundled rig). ball_pos: (F, 3) m. phase: (F,) index into PHASES.
    outcome: one of OUTCOMES; reason: why (for "declined" and "fell" especially). strategy: "left",
    "right" or "both". catch_time: s of the first hand-ball contact that became a grasp, or None.
    interception_point / interception_com: (3,) m planned hand point on the path and standing COM.
    phases: [{"phase", "start", "end"}] in s. diagnostics: floats such as max_external_force (N, must be
    0), max_torque_fraction, peak_hand_force (N, of everything but gravity on the ball after contact),
    peak_give_force (N, the same from grasp.IMPACT_TIME s after contact: the give, without the impact),
    hand_travel (m), stopping_distance (m), catch_hand ("L" or "R": the hand that touched first, or
    None), sim_seconds, wall_seconds. throw: ThrowSpec.to_dict(). seed,
    policy, version: provenance.
    """

    fps: float
    times: np.ndarray
    body_names: tuple
    body_pos: np.ndarray
    body_quat: np.ndarray
    rest_pos: np.ndarray
    rest_quat: np.ndarray
    ball_pos: np.ndarray
    phase: np.ndarray
    outcome: str
    strategy: str
    reason: str = ""
    catch_time: float | None = None
    interception_point: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    interception_com: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    phases: list = field(default_factory=list)
    diagnostics: dict = field(default_factory=dict)
    throw: dict = field(default_factory=dict)
    seed: int = 0
    policy: str = "fixed"
    version: str = ""

    ARRAYS = ("times", "body_pos", "body_quat", "rest_pos", "rest_quat", "ball_pos", "phase",
              "interception_point", "interception_com")

    @property
    def n_frames(self) -> int:
        return len(self.times)

    @property
    def catch_frame(self) -> int | None:
        """Output frame index (0-based from release) of the first frame at or after the catch, or None."""
        if self.catch_time is None:
            return None
        return int(math.ceil(self.catch_time * self.fps - 1e-9))

    def summary(self) -> dict:
        """The ``catch --json`` object of the design sketch, with the take's ``realism`` measures
        (realism.episode_measures)."""
        d = {
            "outcome": self.outcome,
            "reason": self.reason,
            "strategy": self.strategy,
            "catch_time": self.catch_time,
            "interception_point": _list(self.interception_point),
            "interception_com": _list(self.interception_com),
            "phases": self.phases,
            "seed": self.seed,
            "policy": self.policy,
            "throw": self.throw,
        }
        d.update(self.diagnostics)
        d["realism"] = episode_measures(self)
        return finite(d)

    def save(self, path) -> Path:
        """Write ``path`` (.npz, no pickle). Returns the path written."""
        path = Path(path)
        meta = {k: getattr(self, k) for k in ("fps", "outcome", "strategy", "reason", "catch_time", "phases",
                                              "diagnostics", "throw", "seed", "policy", "version")}
        meta["body_names"] = list(self.body_names)
        meta["format_version"] = FORMAT_VERSION
        arrays = {k: np.asarray(getattr(self, k)) for k in self.ARRAYS}
        with open(path, "wb") as f:
            np.savez_compressed(f, meta=np.array(json.dumps(finite(meta), allow_nan=False)), **arrays)
        return path

    @classmethod
    def load(cls, path) -> "EpisodeResult":
        """Read a file written by ``save``; raises ValueError naming the file if it is not one."""
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                arrays = {k: z[k] for k in cls.ARRAYS}
        except (OSError, KeyError, ValueError) as e:
            raise ValueError(f"{path} is not a Catch Motion take (.npz): {e}") from e
        if meta.pop("format_version", None) != FORMAT_VERSION:
            raise ValueError(f"{path} was written by another Catch Motion version; simulate it again")
        meta["body_names"] = tuple(meta["body_names"])
        return cls(**meta, **arrays)


def jsonable(o):
    """``json.dumps(default=...)`` for numpy scalars and arrays."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o)}")


def finite(o):
    """``o`` (a JSON-like object) with every non-finite float (NaN, Infinity) replaced by None, at any depth:
    JSON has no such numbers."""
    if isinstance(o, dict):
        return {k: finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [finite(v) for v in o]
    if isinstance(o, (float, np.floating)) and not math.isfinite(o):
        return None
    return o


def _list(a) -> list | None:
    a = np.asarray(a, dtype=float)
    return None if not np.all(np.isfinite(a)) else [round(float(v), 4) for v in a]
