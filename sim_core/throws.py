"""Ball throws: a release state, ballistic prediction, checks, and the standard throw suite.

All positions are in the catcher frame: metres, Z up, the catcher standing at the origin facing -Y
(its left is +X). Times are seconds after release. The ball flies without drag until it touches something.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

import numpy as np

from .body import catcher_body
from .bodyspec import BodySpec
from .config import is_number, shown
from .model import BallSpec

BODY_RADIUS = 0.35   # m: a release point closer than this to the catcher's vertical axis is inside the body
BODY_HEIGHT = 1.9    # m
MAX_SPEED = 40.0     # m/s: faster releases are refused as absurd
MAX_FLIGHT = 5.0     # s


class ThrowError(ValueError):
    """A throw that cannot be simulated; the message says which value is wrong and how to fix it."""


@dataclass(frozen=True)
class ThrowSpec:
    """One throw: where the ball leaves the thrower's hand and how fast.

    release: (3,) m, catcher frame. velocity: (3,) m/s. ball: mass and radius.
    Build from an aim with ``ThrowSpec.aimed(release, arrival, flight_time)``.
    """

    release: tuple[float, float, float]
    velocity: tuple[float, float, float]
    ball: BallSpec = field(default_factory=BallSpec)

    def __post_init__(self):
        release = vector3(self.release, "release point")
        velocity = vector3(self.velocity, "release velocity")
        if not 0.0 <= release[2] <= 4.0:
            raise ThrowError(f"release height {shown(float(release[2]))} m is outside 0-4 m; move the thrower")
        distance = float(np.hypot(release[0], release[1]))
        if distance < BODY_RADIUS and release[2] < BODY_HEIGHT:
            raise ThrowError(f"the ball is released inside the catcher's body, {distance:.2f} m from its axis; "
                             f"move the thrower at least {BODY_RADIUS:g} m away (or above {BODY_HEIGHT:g} m)")
        speed = float(np.linalg.norm(velocity))
        if speed > MAX_SPEED:
            raise ThrowError(f"release speed {speed:.3g} m/s is above {MAX_SPEED:g} m/s; "
                             "use a longer flight time or a nearer thrower")
        object.__setattr__(self, "release", tuple(float(v) for v in release))
        object.__setattr__(self, "velocity", tuple(float(v) for v in velocity))

    @classmethod
    def aimed(cls, release, arrival, flight_time: float, ball: BallSpec = BallSpec()) -> "ThrowSpec":
        """The throw from ``release`` (3,) m that passes ``arrival`` (3,) m after ``flight_time`` s."""
        if not (is_number(flight_time) and math.isfinite(flight_time)):
            raise ThrowError(f"flight time {shown(flight_time)} is not a finite number of seconds")
        if not 0.0 < flight_time <= MAX_FLIGHT:
            raise ThrowError(f"flight time {shown(float(flight_time))} s must be above 0 and at most "
                             f"{MAX_FLIGHT:g} s")
        release = vector3(release, "release point")
        arrival = vector3(arrival, "arrival point")
        velocity = (arrival - release - 0.5 * catcher_body().gravity * flight_time**2) / flight_time
        return cls(tuple(release), tuple(velocity), ball)

    def position(self, t) -> np.ndarray:
        """Predicted ball centre at times ``t`` (scalar or (n,) s): (3,) or (n, 3) m."""
        t = np.asarray(t, dtype=float)[..., None]
        return np.asarray(self.release) + np.asarray(self.velocity) * t + 0.5 * catcher_body().gravity * t**2

    def velocity_at(self, t) -> np.ndarray:
        """Predicted ball velocity at times ``t``: (3,) or (n, 3) m/s."""
        t = np.asarray(t, dtype=float)[..., None]
        return np.asarray(self.velocity) + catcher_body().gravity * t

    def time_at_plane(self, y: float = 0.0) -> float:
        """Time s at which the ball crosses the plane Y = y (the catcher's frontal plane for y=0); inf if never."""
        vy = self.velocity[1]
        if abs(vy) < 1e-9:
            return math.inf
        t = (y - self.release[1]) / vy
        return t if t > 0 else math.inf

    def to_dict(self) -> dict:
        """Plain JSON-ready description."""
        return {"release": list(self.release), "velocity": list(self.velocity), "ball": asdict(self.ball)}

    @classmethod
    def from_dict(cls, d) -> "ThrowSpec":
        """Inverse of ``to_dict``; also accepts an aim {"release", "arrival", "flight_time"[, "ball"]}.
        ThrowError names the missing or bad entry."""
        if not isinstance(d, Mapping) or "release" not in d:
            raise ThrowError("a throw needs release + arrival + flight_time, or release + velocity")
        ball = ball_from_dict(d.get("ball", {}))
        if "velocity" in d:
            if "arrival" in d or "flight_time" in d:
                raise ThrowError("give velocity or arrival + flight_time, not both")
            return cls(d["release"], d["velocity"], ball)
        if "arrival" not in d or "flight_time" not in d:
            raise ThrowError("release needs arrival + flight_time (or velocity)")
        return cls.aimed(d["release"], d["arrival"], d["flight_time"], ball)


def vector3(value, what: str) -> np.ndarray:
    """``value`` as a (3,) float array; ThrowError naming ``what`` unless it is 3 finite numbers."""
    try:
        items = None if isinstance(value, (str, bytes, Mapping)) else list(value)
    except TypeError:
        items = None
    if items is None or len(items) != 3 or not all(is_number(v) for v in items):
        raise ThrowError(f"{what} {shown(value)} must be 3 numbers (x, y, z)")
    v = np.asarray(items, dtype=float)
    if not np.all(np.isfinite(v)):
        raise ThrowError(f"{what} ({', '.join(shown(float(x)) for x in v)}) must be 3 finite numbers (x, y, z)")
    return v


def ball_from_dict(d) -> BallSpec:
    """The BallSpec of {"mass": kg, "radius": m} (either may be left out); ThrowError if it is not one."""
    if not isinstance(d, Mapping) or set(d) - {"mass", "radius"} or not all(map(is_number, d.values())):
        raise ThrowError(f'ball {shown(d)} must be {{"mass": kg, "radius": m}} (numbers)')
    try:
        return BallSpec(**{k: float(v) for k, v in d.items()})
    except ValueError as e:
        raise ThrowError(str(e)) from None


# ---- the standard throw suite (design sketch) -------------------------------------------------------

TIERS = ("reach", "step", "walk")
TIER_OFFSET = {"reach": (0.0, 0.5), "step": (0.5, 1.2), "walk": (1.2, 2.0)}   # m, sideways at arrival
# The arrival's sideways offset, its depth (walk tier) and its height scale with the catcher's height
# (bodyspec.BodySpec.scale, height / 1.75 m), so a tier asks the same of every body; the thrower's place,
# the release height and the flight time do not.


@dataclass(frozen=True)
class SuiteThrow:
    """A throw of the standard suite with its tier and the aim it was built from."""

    tier: str
    throw: ThrowSpec
    arrival: tuple[float, float, float]
    flight_time: float


def sample_throw(rng: np.random.Generator, tier: str, ball: BallSpec = BallSpec(),
                 body: BodySpec = BodySpec.bundled()) -> SuiteThrow:
    """One random throw of ``tier`` ("reach", "step" or "walk"), drawn from ``rng``, for a catcher of
    ``body`` (its arrival scaled by the body's length ratio: the same draws for every body)."""
    if tier not in TIERS:
        raise ThrowError(f"unknown tier {tier!r}; choose one of {', '.join(TIERS)}")
    distance = rng.uniform(4.0, 8.0)
    bearing = np.radians(rng.uniform(-20.0, 20.0))
    release = np.array([distance * math.sin(bearing), -distance * math.cos(bearing), rng.uniform(1.2, 2.0)])
    lo, hi = TIER_OFFSET[tier]
    side = rng.choice([-1.0, 1.0])
    depth = rng.uniform(-0.8, 0.8) if tier == "walk" else 0.0
    k = body.scale
    arrival = np.array([side * rng.uniform(lo, hi) * k, depth * k, rng.uniform(0.9, 2.0) * k])
    flight = rng.uniform(1.0, 1.8) if tier == "walk" else rng.uniform(0.8, 1.6)
    throw = ThrowSpec.aimed(release, arrival, flight, ball)
    return SuiteThrow(tier, throw, tuple(arrival), float(flight))


def standard_suite(n: int, seed: int, tiers=TIERS, ball: BallSpec = BallSpec(),
                   body: BodySpec = BodySpec.bundled()) -> list[SuiteThrow]:
    """``n`` throws cycling through ``tiers`` for a catcher of ``body``; throw i depends only on (seed, i),
    so ranges shard cleanly."""
    return [suite_throw(seed, i, tiers, ball, body) for i in range(n)]


def episode_seed(seed: int, index: int) -> int:
    """The simulation seed of suite throw ``index`` of ``seed`` (eval, training and batches agree on it)."""
    return int(seed) * 100003 + int(index)


def suite_throw(seed: int, index: int, tiers=TIERS, ball: BallSpec = BallSpec(),
                body: BodySpec = BodySpec.bundled()) -> SuiteThrow:
    """Throw ``index`` of the suite with ``seed`` for a catcher of ``body``: its own generator seeded by
    (seed, index)."""
    rng = np.random.default_rng([int(seed), int(index)])
    return sample_throw(rng, tiers[index % len(tiers)], ball, body)
