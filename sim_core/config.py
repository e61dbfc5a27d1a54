"""Options of one catch episode, as a frozen dataclass with documented fields and checks."""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass

from .bodyspec import BodySpec

STRATEGIES = ("auto", "left", "right", "both")
SCHEDULES = ("fixed", "policy")


def shown(value) -> str:
    """``value`` as messages write it: numbers with ``:g`` (infinities as "infinite"), text quoted."""
    if isinstance(value, float) and math.isinf(value):
        return "infinite" if value > 0 else "minus infinite"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, str):
        return repr(value)
    return str(value)


@dataclass(frozen=True)
class CatchConfig:
    """How to simulate a catch.

    fps: output frame rate of the result (frames/s), 1-240. strategy: "auto" lets the planner choose,
    or force "left", "right" or "both". schedule: "fixed" (the documented thresholds of gains.toml, the
    default) or "policy" (the learned timing policy: on held-out throws it does not catch as many as the
    fixed schedule, so it is not the default; docs/policy.md).
    policy: path of a policy .npz for schedule "policy" ("" = the bundled default).
    f_max: N, the largest force the hand may apply to stop the ball (thesis Eq. 4.2), in (0, 1000].
    hold: s, how long the episode runs after the catch (at least 0.5 s, the design's caught rule).
    max_time: s, hard end of the episode.
    body: the catcher's body (bodyspec.BodySpec; the bundled 1.75 m, 70 kg one by default): the model,
    the gains (scaled by the rule of bodyspec) and the planner's reach all follow it.
    """

    fps: float = 30.0
    strategy: str = "auto"
    schedule: str = "fixed"
    policy: str = ""
    f_max: float = 8.0
    hold: float = 1.0
    max_time: float = 4.0
    body: BodySpec = BodySpec.bundled()

    def __post_init__(self):
        if not _within(self.fps, 1.0, 240.0):
            raise ValueError(f"frame rate (--fps) {shown(self.fps)} frames/s must be between 1 and 240 frames/s")
        if self.strategy not in STRATEGIES:
            raise ValueError(f"strategy {shown(self.strategy)} must be one of {', '.join(STRATEGIES)}")
        if self.schedule not in SCHEDULES:
            raise ValueError(f"schedule {shown(self.schedule)} must be 'fixed' or 'policy'")
        if not (_within(self.f_max, 0.0, 1000.0) and self.f_max > 0):
            raise ValueError(f"max hand force (--f-max) {shown(self.f_max)} N must be above 0 and at most 1000 N")
        if not _within(self.hold, 0.5, 5.0):
            raise ValueError(f"hold {shown(self.hold)} s must be between 0.5 and 5 s")
        if not _within(self.max_time, 1.0, 20.0):
            raise ValueError(f"episode length (max_time) {shown(self.max_time)} s must be between 1 and 20 s")
        if isinstance(self.body, dict):          # CatchConfig(**config.to_dict()) gives the body back
            object.__setattr__(self, "body", BodySpec.from_summary(self.body))
        if not isinstance(self.body, BodySpec):
            raise ValueError(f"body {shown(self.body)} must be a BodySpec (sim_core.bodyspec)")

    def to_dict(self) -> dict:
        """The fields as a plain dict (the body as its ``summary()``)."""
        out = asdict(self)
        out["body"] = self.body.summary()
        return out


def is_number(value) -> bool:
    """Whether ``value`` is a real number (an int, float or numpy number; bools are not)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _within(value, low: float, high: float) -> bool:
    """Whether ``value`` is a number in [low, high]."""
    return is_number(value) and low <= value <= high
