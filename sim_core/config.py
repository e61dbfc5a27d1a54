"""Options of one catch episode, as a frozen dataclass with documented fields and checks."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

STRATEGIES = ("auto", "left", "right", "both")


@dataclass(frozen=True)
class CatchConfig:
    """How to simulate a catch.

    fps: output frame rate of the result (frames/s), 1-240. strategy: "auto" lets the planner choose,
    or force "left", "right" or "both". schedule: "policy" (the learned timing policy, the default: on
    held-out throws it catches about as many as the fixed schedule and falls least, docs/policy.md) or
    "fixed" (the documented thresholds of gains.toml, the baseline).
    policy: path of a policy .npz for schedule "policy" ("" = the bundled default).
    f_max: N, the largest force the hand may apply to stop the ball (thesis Eq. 4.2), in (0, 1000].
    hold: s, how long the episode runs after the catch (at least 0.5 s, the design's caught rule).
    max_time: s, hard end of the episode.
    """

    fps: float = 30.0
    strategy: str = "auto"
    schedule: str = "policy"
    policy: str = ""
    f_max: float = 8.0
    hold: float = 1.0
    max_time: float = 4.0

    def __post_init__(self):
        if not (math.isfinite(self.fps) and 1.0 <= self.fps <= 240.0):
            raise ValueError(f"fps {self.fps!r} must be between 1 and 240")
        if self.strategy not in STRATEGIES:
            raise ValueError(f"strategy {self.strategy!r} must be one of {', '.join(STRATEGIES)}")
        if self.schedule not in ("fixed", "policy"):
            raise ValueError(f"schedule {self.schedule!r} must be 'fixed' or 'policy'")
        if not (math.isfinite(self.f_max) and 0 < self.f_max <= 1000):
            raise ValueError(f"f_max {self.f_max!r} N must be above 0 and at most 1000 N")
        if not (math.isfinite(self.hold) and 0.5 <= self.hold <= 5.0):
            raise ValueError(f"hold {self.hold!r} s must be between 0.5 and 5")
        if not (math.isfinite(self.max_time) and 1.0 <= self.max_time <= 20.0):
            raise ValueError(f"max_time {self.max_time!r} s must be between 1 and 20")

    def to_dict(self) -> dict:
        return asdict(self)
