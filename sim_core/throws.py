"""Ball throws: a release state, ballistic prediction, checks, and the standard throw suite.

All positions are in the catcher frame: metres, Z up, the catcher standing at the origin facing -Y
(its left is +X). Times are seconds after release. The ball flies without drag until it touches something.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .model import BallSpec

GRAVITY = np.array([0.0, 0.0, -9.81])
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
        release = np.asarray(self.release, dtype=float)
        velocity = np.asarray(self.velocity, dtype=float)
        if release.shape != (3,) or velocity.shape != (3,):
            raise ThrowError("release and velocity must be 3 numbers each (x, y, z)")
        if not (np.all(np.isfinite(release)) and np.all(np.isfinite(velocity))):
            raise ThrowError(f"throw has a non-finite value: release {release}, velocity {velocity}")
        if not 0.0 <= release[2] <= 4.0:
            raise ThrowError(f"release height {release[2]:.2f} m is outside 0-4 m; move the thrower")
        if float(np.hypot(release[0], release[1])) < BODY_RADIUS and release[2] < BODY_HEIGHT:
            raise ThrowError(f"the ball is released inside the catcher's body at {release.round(2)}; "
                             "move the thrower at least 1 m away")
        speed = float(np.linalg.norm(velocity))
        if speed > MAX_SPEED:
            raise ThrowError(f"release speed {speed:.1f} m/s is above {MAX_SPEED:.0f} m/s; "
                             "use a longer flight time or a nearer thrower")
        object.__setattr__(self, "release", tuple(float(v) for v in release))
        object.__setattr__(self, "velocity", tuple(float(v) for v in velocity))

    @classmethod
    def aimed(cls, release, arrival, flight_time: float, ball: BallSpec = BallSpec()) -> "ThrowSpec":
        """The throw from ``release`` (3,) m that passes ``arrival`` (3,) m after ``flight_time`` s."""
        if not (isinstance(flight_time, (int, float)) and math.isfinite(flight_time)):
            raise ThrowError(f"flight time {flight_time!r} is not a number of seconds")
        if not 0.0 < flight_time <= MAX_FLIGHT:
            raise ThrowError(f"flight time {flight_time:.3g} s must be above 0 and at most {MAX_FLIGHT:.0f} s")
        release = np.asarray(release, dtype=float)
        arrival = np.asarray(arrival, dtype=float)
        if release.shape != (3,) or arrival.shape != (3,) or not np.all(np.isfinite(np.r_[release, arrival])):
            raise ThrowError(f"release {release} and arrival {arrival} must be 3 finite numbers each")
        velocity = (arrival - release - 0.5 * GRAVITY * flight_time**2) / flight_time
        return cls(tuple(release), tuple(velocity), ball)

    def position(self, t) -> np.ndarray:
        """Predicted ball centre at times ``t`` (scalar or (n,) s): (3,) or (n, 3) m."""
        t = np.asarray(t, dtype=float)[..., None]
        return np.asarray(self.release) + np.asarray(self.velocity) * t + 0.5 * GRAVITY * t**2

    def velocity_at(self, t) -> np.ndarray:
        """Predicted ball velocity at times ``t``: (3,) or (n, 3) m/s."""
        t = np.asarray(t, dtype=float)[..., None]
        return np.asarray(self.velocity) + GRAVITY * t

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
    def from_dict(cls, d: dict) -> "ThrowSpec":
        """Inverse of ``to_dict``; also accepts an aim {"release", "arrival", "flight_time"[, "ball"]}."""
        ball = BallSpec(**d.get("ball", {}))
        if "velocity" in d:
            return cls(tuple(d["release"]), tuple(d["velocity"]), ball)
        return cls.aimed(d["release"], d["arrival"], d["flight_time"], ball)


# ---- the standard throw suite (design sketch) -------------------------------------------------------

TIERS = ("reach", "step", "walk")
TIER_OFFSET = {"reach": (0.0, 0.5), "step": (0.5, 1.2), "walk": (1.2, 2.0)}   # m, sideways at arrival


@dataclass(frozen=True)
class SuiteThrow:
    """A throw of the standard suite with its tier and the aim it was built from."""

    tier: str
    throw: ThrowSpec
    arrival: tuple[float, float, float]
    flight_time: float


def sample_throw(rng: np.random.Generator, tier: str, ball: BallSpec = BallSpec()) -> SuiteThrow:
    """One random throw of ``tier`` ("reach", "step" or "walk"), drawn from ``rng``."""
    if tier not in TIERS:
        raise ThrowError(f"unknown tier {tier!r}; choose one of {', '.join(TIERS)}")
    distance = rng.uniform(4.0, 8.0)
    bearing = np.radians(rng.uniform(-20.0, 20.0))
    release = np.array([distance * math.sin(bearing), -distance * math.cos(bearing), rng.uniform(1.2, 2.0)])
    lo, hi = TIER_OFFSET[tier]
    side = rng.choice([-1.0, 1.0])
    depth = rng.uniform(-0.8, 0.8) if tier == "walk" else 0.0
    arrival = np.array([side * rng.uniform(lo, hi), depth, rng.uniform(0.9, 2.0)])
    flight = rng.uniform(1.0, 1.8) if tier == "walk" else rng.uniform(0.8, 1.6)
    throw = ThrowSpec.aimed(release, arrival, flight, ball)
    return SuiteThrow(tier, throw, tuple(arrival), float(flight))


def standard_suite(n: int, seed: int, tiers=TIERS, ball: BallSpec = BallSpec()) -> list[SuiteThrow]:
    """``n`` throws cycling through ``tiers``; throw i depends only on (seed, i), so ranges shard cleanly."""
    return [suite_throw(seed, i, tiers, ball) for i in range(n)]


def episode_seed(seed: int, index: int) -> int:
    """The simulation seed of suite throw ``index`` of ``seed`` (eval, training and batches agree on it)."""
    return int(seed) * 100003 + int(index)


def suite_throw(seed: int, index: int, tiers=TIERS, ball: BallSpec = BallSpec()) -> SuiteThrow:
    """Throw ``index`` of the suite with ``seed``: its own generator seeded by (seed, index)."""
    rng = np.random.default_rng([int(seed), int(index)])
    return sample_throw(rng, tiers[index % len(tiers)], ball)
