"""Real ball tracks: read a ball-track CSV, fit the ballistic flight before the catch (the arc after the
last bounce), extend a track that starts mid-flight back to its release, describe the throw.

Pure numpy (no bpy, no MuJoCo). The CSV format is the one of the SkillMimic reference clip::

    frame,t_s,ball_x_yup,ball_y_yup,ball_z_yup,contact
    0,0.00000,0.24572,0.57219,-0.55878,0

Positions are metres in a Y-up frame (the frame of the BVH of the same clip); ``contact`` is 1 while a
hand touches the ball. Everything returned here is converted to Blender's Z-up frame the way Blender's
BVH importer converts the BVH (``axis_forward='-Z', axis_up='Y'``): (x, y, z)_yup -> (x, -z, y)_zup, so
the ball and the imported skeleton stay in one frame.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

G = 9.81  # m/s^2, standard gravity: the real ball of a recording falls under it
COLUMNS = ("frame", "t_s", "ball_x_yup", "ball_y_yup", "ball_z_yup", "contact")


def yup_to_zup(p) -> np.ndarray:
    """(..., 3) Y-up positions -> (..., 3) Z-up positions: (x, y, z) -> (x, -z, y). Same units."""
    p = np.asarray(p, dtype=float)
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)


@dataclass(frozen=True)
class BallTrack:
    """A tracked ball. frames: (N,) int source frame numbers; times: (N,) s clip time; pos: (N, 3) m,
    Z up; contact: (N,) bool, a hand touches the ball. source: the file it came from."""

    frames: np.ndarray
    times: np.ndarray
    pos: np.ndarray
    contact: np.ndarray
    source: str = ""

    @property
    def contact_index(self) -> int:
        """Index of the first sample labelled contact (the catch)."""
        return int(np.argmax(self.contact))

    @property
    def contact_time(self) -> float:
        """s, clip time of the first labelled contact."""
        return float(self.times[self.contact_index])

    @property
    def fps(self) -> float:
        """Samples per second (from the median time step)."""
        return float(1.0 / np.median(np.diff(self.times)))


def read_ball_csv(path) -> BallTrack:
    """Read a ball-track CSV (see the module docstring). Raises ValueError naming the file, the line and
    what is wrong: missing columns, non-numbers, too few rows, times not increasing, no contact."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as e:
        raise ValueError(f"cannot read ball track {path}: {e.strerror or e}") from e
    rows = list(csv.reader(text.splitlines()))
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows:
        raise ValueError(f"ball track {path} is empty; expected a header {','.join(COLUMNS)}")
    header = [c.strip() for c in rows[0]]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise ValueError(f"ball track {path} lacks the column(s) {', '.join(missing)}; "
                         f"the header must be {','.join(COLUMNS)} (found {','.join(header)})")
    cols = [header.index(c) for c in COLUMNS]
    data = []
    for line_no, row in enumerate(rows[1:], start=2):
        if len(row) < len(header):
            raise ValueError(f"ball track {path} line {line_no} has {len(row)} values, "
                             f"expected {len(header)}: {','.join(row)}")
        try:
            values = [float(row[i]) for i in cols]
        except ValueError:
            raise ValueError(f"ball track {path} line {line_no} has a value that is not a number: "
                             f"{','.join(row)}") from None
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"ball track {path} line {line_no} has a non-finite value: {','.join(row)}")
        data.append(values)
    if len(data) < 5:
        raise ValueError(f"ball track {path} has {len(data)} samples; at least 5 are needed for a fit")
    a = np.array(data)
    times = a[:, 1]
    if np.any(np.diff(times) <= 0):
        bad = int(np.argmax(np.diff(times) <= 0)) + 3
        raise ValueError(f"ball track {path}: times (t_s) must increase; line {bad} does not")
    contact = a[:, 5] > 0.5
    if not contact.any():
        raise ValueError(f"ball track {path} has no sample with contact=1, so there is no catch to fit "
                         "up to; label the first frame a hand touches the ball")
    return BallTrack(a[:, 0].astype(int), times, yup_to_zup(a[:, 2:5]), contact, str(path))


@dataclass(frozen=True)
class BallisticFit:
    """A least-squares drag-free flight p(t) = p0 + v0 (t - t0) - 1/2 g (t - t0)^2 z.

    t0: s, time of the first fitted sample; p0: (3,) m and v0: (3,) m/s at t0 (Z up); gravity: m/s^2
    (the known 9.81, or fitted when fit_gravity); rms_m / max_m: residuals of the fitted samples (m);
    n: number of samples fitted.
    """

    t0: float
    p0: np.ndarray
    v0: np.ndarray
    gravity: float
    rms_m: float
    max_m: float
    n: int

    def position(self, t) -> np.ndarray:
        """Fitted positions at times t (scalar or (n,) s): (3,) or (n, 3) m."""
        dt = np.asarray(t, dtype=float)[..., None] - self.t0
        return self.p0 + self.v0 * dt + 0.5 * np.array([0.0, 0.0, -self.gravity]) * dt**2

    def velocity(self, t) -> np.ndarray:
        """Fitted velocity at times t: (3,) or (n, 3) m/s."""
        dt = np.asarray(t, dtype=float)[..., None] - self.t0
        return self.v0 + np.array([0.0, 0.0, -self.gravity]) * dt


def fit_ballistic(times, pos, *, gravity: float = G, fit_gravity: bool = False) -> BallisticFit:
    """Fit a drag-free flight to samples. times: (N,) s; pos: (N, 3) m, Z up; N >= 3 (4 with
    fit_gravity). With fit_gravity=False gravity is the known ``gravity`` (m/s^2, downwards -Z);
    with True it is a free parameter (a check: a real flight gives about 9.8)."""
    t = np.asarray(times, dtype=float)
    p = np.asarray(pos, dtype=float)
    if t.ndim != 1 or p.shape != (len(t), 3):
        raise ValueError(f"times must be (N,) and pos (N, 3); got {t.shape} and {p.shape}")
    need = 4 if fit_gravity else 3
    if len(t) < need:
        raise ValueError(f"{len(t)} samples are too few for a ballistic fit; need at least {need}")
    dt = t - t[0]
    ones = np.ones_like(dt)
    # x and y: straight lines; z: a parabola with known or free curvature.
    (px, vx), *_ = np.linalg.lstsq(np.c_[ones, dt], p[:, 0], rcond=None)
    (py, vy), *_ = np.linalg.lstsq(np.c_[ones, dt], p[:, 1], rcond=None)
    if fit_gravity:
        (pz, vz, a), *_ = np.linalg.lstsq(np.c_[ones, dt, 0.5 * dt**2], p[:, 2], rcond=None)
        g = -float(a)
    else:
        g = float(gravity)
        (pz, vz), *_ = np.linalg.lstsq(np.c_[ones, dt], p[:, 2] + 0.5 * g * dt**2, rcond=None)
    fit = BallisticFit(float(t[0]), np.array([px, py, pz]), np.array([vx, vy, vz]), g, 0.0, 0.0, len(t))
    err = np.linalg.norm(fit.position(t) - p, axis=1)
    return BallisticFit(fit.t0, fit.p0, fit.v0, g, float(np.sqrt(np.mean(err**2))), float(err.max()), len(t))


RELEASE_HEIGHT = 1.2   # m, a thrower's hand at a chest pass (about 0.7 of an adult's height)
LONGEST_LEAD = 1.0     # s, the most a mid-flight track is extended back to its release
BOUNCE_HEIGHT = 0.3    # m, a ball lower than this whose height turns from falling to rising has bounced


@dataclass(frozen=True)
class ThrowFit:
    """The real throw recovered from a ball track (Z up, metres, the clip's frame and clock).

    fit: the flight fitted to the free samples before the first contact (after the last bounce, if the
    ball bounced). release / velocity: (3,) m and m/s at the release, ``lead`` s before the first fitted
    sample (time fit.t0; lead 0: the release is that sample). contact_time: s, first labelled contact.
    contact_point: (3,) m, tracked ball at contact; incoming_velocity: (3,) m/s, fitted velocity at contact.
    gravity_check: m/s^2 fitted with free gravity on the same samples (a real flight gives ~9.8).
    bounce_time: s, when the ball last bounced before the contact (None: it did not).
    """

    fit: BallisticFit
    release: np.ndarray
    velocity: np.ndarray
    contact_time: float
    contact_point: np.ndarray
    incoming_velocity: np.ndarray
    gravity_check: float
    lead: float = 0.0
    bounce_time: float | None = None

    @property
    def release_time(self) -> float:
        """s on the clip's clock of the release (before the clip's first frame when extended back)."""
        return self.fit.t0 - self.lead

    @property
    def residual_m(self) -> float:
        """RMS distance (m) between the fitted flight and the tracked samples."""
        return self.fit.rms_m

    @property
    def flight_time(self) -> float:
        """s from the release to the contact."""
        return self.contact_time - self.release_time

    def to_dict(self) -> dict:
        """JSON-ready summary (rounded)."""
        r = lambda a: [round(float(v), 4) for v in a]  # noqa: E731
        return {"t0": round(self.fit.t0, 4), "release": r(self.release), "velocity": r(self.velocity),
                "contact_time": round(self.contact_time, 4), "contact_point": r(self.contact_point),
                "incoming_speed": round(float(np.linalg.norm(self.incoming_velocity)), 3),
                "flight_time": round(self.flight_time, 4), "fit_residual_m": round(self.residual_m, 4),
                "fit_max_m": round(self.fit.max_m, 4), "gravity_check": round(self.gravity_check, 3),
                "n_samples": self.fit.n, "lead": round(self.lead, 4), "release_time": round(self.release_time, 4),
                "bounce_time": None if self.bounce_time is None else round(self.bounce_time, 4)}


def last_bounce(pos: np.ndarray) -> int | None:
    """Index of the sample where the ball last bounced in ``pos`` (N, 3) m, Z up: the last local minimum
    of its height below BOUNCE_HEIGHT (falling before it, rising after), or None."""
    z = np.asarray(pos, float)[:, 2]
    for i in range(len(z) - 2, 0, -1):
        if z[i] < BOUNCE_HEIGHT and z[i] <= z[i - 1] and z[i] < z[i + 1]:
            return i
    return None


def fit_throw(track: BallTrack, *, gravity: float = G, skip_last: int = 0,
              release_height: float | None = RELEASE_HEIGHT, longest: float = LONGEST_LEAD) -> ThrowFit:
    """Fit the flight of ``track`` before its first labelled contact, arc by arc: a ball that bounced is
    fitted from the sample after its last bounce on (the arc that reaches the hands).

    Uses every sample of that arc before the contact except the last ``skip_last`` (a hand may brush the
    ball a frame before the label). Raises ValueError if fewer than 4 free samples remain. A track that
    starts mid-flight is extended back along the fitted path to its release (``extend_to_release``: where
    the path rises through ``release_height`` m, at most ``longest`` s earlier; None: no extension), so a
    catcher sees the ball as long as the person did.
    """
    k = track.contact_index
    end = k - int(skip_last)
    bounce = last_bounce(track.pos[:end])
    start = 0 if bounce is None else bounce + 1
    if end - start < 4:
        where = "after its bounce" if bounce is not None else "before the first contact"
        raise ValueError(f"ball track {track.source} has only {max(end - start, 0)} samples {where} "
                         f"(t = {track.contact_time:.3f} s); at least 4 free-flight samples are needed")
    t, p = track.times[start:end], track.pos[start:end]
    fit = fit_ballistic(t, p, gravity=gravity)
    check = fit_ballistic(t, p, fit_gravity=True).gravity
    tc = track.contact_time
    lead = 0.0 if release_height is None or bounce is not None else extend_to_release(fit, release_height, longest)
    t_release = fit.t0 - lead
    return ThrowFit(fit, fit.position(t_release), fit.velocity(t_release), tc, track.pos[k].copy(),
                    fit.velocity(tc), check, lead, None if bounce is None else float(track.times[bounce]))


def extend_to_release(fit: BallisticFit, height: float = RELEASE_HEIGHT, longest: float = LONGEST_LEAD) -> float:
    """s before ``fit.t0`` at which the fitted path, followed back, comes down to ``height`` m (where it
    left a thrower's hand), at most ``longest`` s; 0 if it is no higher than that at t0."""
    z0, vz, g = float(fit.p0[2]), float(fit.v0[2]), fit.gravity
    if z0 <= height:
        return 0.0
    # z(t0 - s) = z0 - vz s - g s^2 / 2 = height, the smallest s > 0
    s = (-vz + math.sqrt(vz * vz + 2.0 * g * (z0 - height))) / g
    return float(min(max(s, 0.0), longest))
