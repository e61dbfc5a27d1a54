"""Catch detection, alignment and per-frame metrics between a simulated take and reference mocap.

Plain numpy (no bpy), so everything here is testable without Blender. Positions are (F, J, 3) arrays of
joint world positions in metres, Z up, with the joints in the order of ``BODY_NAMES`` (the rig's bones;
a bone map picks the matching mocap joints). Times are (F,) seconds.

Definitions (also in docs/mocap_comparison.md):

- catch moment: the labelled first hand-ball contact when a ball track is given; otherwise detected from
  the hands (``detect_catch``): the first frame where the hands, after closing in on each other fast
  (closure >= 0.5 m/s) while moving fast (hand speed >= 1 m/s), stop closing (closure <= 0.1 m/s) while
  near each other (<= 0.45 m apart): two hands meeting on the ball.
- catch point: the mean of the catching hands' wrists; hand speed at catch: mean wrist speed of the
  catching hands at the catch; hand height: Z of the catch point at the catch.
- give: how far the catch point travels (straight-line, m) from the catch until it stops (its speed falls
  below 20 % of its speed at the catch, or reaches a local minimum below 50 %), and how long that takes (s).
- alignment: time by the catch moments; space by the root (pelvis) ground position and heading (from the
  hips, left minus right) at the catch; optionally scaled by body height.
- position error: per frame and joint, cm; mpjpe_cm: their mean over joints (per frame) and frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...sim_core.model import BODY_NAMES

J = {n: i for i, n in enumerate(BODY_NAMES)}
MIN_CATCH_FRAMES = 3     # a catch is looked for in at least this many frames (speeds by central differences)
HANDS = (J["hand.L"], J["hand.R"])


class CatchNotFound(ValueError):
    """No catch could be detected from the hands; the message says what was looked for."""


@dataclass(frozen=True)
class CatchEvent:
    """A catch moment. time: s on the clip's clock; frame: index of the nearest frame; hands: indices
    into BODY_NAMES of the catching hand(s); method: "ball track", "hands meet", "take" or "hand stop"."""

    time: float
    frame: int
    hands: tuple
    method: str


def velocities(pos: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(F, ..., 3) m -> (F, ..., 3) m/s by central differences over ``times`` (F,) s."""
    return np.gradient(np.asarray(pos, dtype=float), np.asarray(times, dtype=float), axis=0)


def speeds(pos: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(F, ..., 3) m -> (F, ...) m/s."""
    return np.linalg.norm(velocities(pos, times), axis=-1)


def detect_catch(pos: np.ndarray, times: np.ndarray, *, close_m: float = 0.45, approach_speed: float = 1.0,
                 closing_fast: float = 0.5, closing_stop: float = 0.1, lookback_s: float = 0.3) -> CatchEvent:
    """The catch moment from the hands alone (no ball track): see the module docstring.

    pos: (F, 15, 3) m in BODY_NAMES order; times: (F,) s. Thresholds: close_m m, approach_speed m/s
    (hand speed reached within lookback_s before), closing_fast / closing_stop m/s (rate at which the
    hands' distance shrinks). Falls back to the sharpest slow-down of the fastest hand (one-handed
    catch) if the hands never meet. Raises CatchNotFound if the hands never move fast.
    """
    pos, times = np.asarray(pos, dtype=float), np.asarray(times, dtype=float)
    hands = pos[:, HANDS]
    gap = np.linalg.norm(hands[:, 0] - hands[:, 1], axis=1)
    closure = -np.gradient(gap, times)
    speed = speeds(hands, times)                                # (F, 2)
    mean_speed = speed.mean(axis=1)
    dt = float(np.median(np.diff(times)))
    back = max(1, int(round(lookback_s / dt)))
    for k in range(1, len(times)):
        if gap[k] > close_m or closure[k] > closing_stop:
            continue
        lo = max(0, k - back)
        if closure[lo:k].max(initial=-np.inf) >= closing_fast and mean_speed[lo:k + 1].max() >= approach_speed:
            return CatchEvent(float(times[k]), k, HANDS, "hands meet")
    # One-handed: the fastest hand's sharpest deceleration after its first fast stretch.
    h = int(np.argmax(speed.max(axis=0)))
    fast = np.flatnonzero(speed[:, h] >= 1.5 * approach_speed)
    if len(fast) == 0:
        raise CatchNotFound(f"no catch found: the hands never move faster than {1.5 * approach_speed:.1f} m/s "
                            f"and never meet (closest {gap.min():.2f} m, threshold {close_m:.2f} m); "
                            "give a ball track or set the catch frame by hand")
    accel = np.gradient(speed[:, h], times)
    start = fast[0]
    k = start + int(np.argmin(accel[start:start + 4 * back]))
    return CatchEvent(float(times[k]), int(k), (HANDS[h],), "hand stop")


def catch_from_ball(pos: np.ndarray, times: np.ndarray, contact_time: float, ball_at_contact=None,
                    *, two_hand_m: float = 0.45) -> CatchEvent:
    """The catch moment from a ball track's labelled contact (s, clip clock). The catching hands are both
    if the wrists are within two_hand_m of each other then, else the one nearer ``ball_at_contact`` (3,)."""
    times = np.asarray(times, dtype=float)
    k = int(np.argmin(np.abs(times - contact_time)))
    hands = np.asarray(pos, dtype=float)[k, HANDS]
    if np.linalg.norm(hands[0] - hands[1]) <= two_hand_m or ball_at_contact is None:
        which = HANDS
    else:
        which = (HANDS[int(np.argmin(np.linalg.norm(hands - np.asarray(ball_at_contact), axis=1)))],)
    return CatchEvent(float(contact_time), k, which, "ball track")


def hands_for_strategy(strategy: str) -> tuple:
    """Catching hands of a simulated take: "left", "right" or anything else (both)."""
    return {"left": (J["hand.L"],), "right": (J["hand.R"],)}.get(strategy, HANDS)


# ---- catch figures -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class CatchFigures:
    """Figures of one performer at its catch. catch_time s (its own clock); hand_speed m/s; hand_height m;
    give_m m and give_s s (see module docstring); peak_hand_speed m/s in the 0.5 s before the catch."""

    catch_time: float
    hand_speed: float
    hand_height: float
    give_m: float
    give_s: float
    peak_hand_speed: float

    def to_dict(self) -> dict:
        return {k: round(float(v), 4) for k, v in self.__dict__.items()}


def catch_figures(pos: np.ndarray, times: np.ndarray, event: CatchEvent, *, max_give_s: float = 0.6) -> CatchFigures:
    """Hand speed and height at ``event`` and the give after it. pos: (F, 15, 3) m; times: (F,) s."""
    pos, times = np.asarray(pos, dtype=float), np.asarray(times, dtype=float)
    hands = list(event.hands)
    k = int(event.frame)
    hand_speed = speeds(pos[:, hands], times)                 # (F, h)
    point = pos[:, hands].mean(axis=1)                         # (F, 3) catch point
    point_speed = speeds(point, times)
    v0 = float(point_speed[k])
    end = k
    limit = times[k] + max_give_s
    for i in range(k + 1, len(times)):
        if times[i] > limit:
            break
        end = i
        s = point_speed[i]
        local_min = i + 1 < len(times) and s <= point_speed[i - 1] and s <= point_speed[i + 1]
        if s <= 0.2 * v0 or (local_min and s <= 0.5 * v0):
            break
    before = (times >= times[k] - 0.5) & (times <= times[k])
    return CatchFigures(
        catch_time=float(event.time),
        hand_speed=float(hand_speed[k].mean()),
        hand_height=float(point[k, 2]),
        give_m=float(np.linalg.norm(point[end] - point[k])),
        give_s=float(times[end] - times[k]),
        peak_hand_speed=float(hand_speed[before].mean(axis=1).max()),
    )


# ---- alignment ---------------------------------------------------------------------------------------

def heading(pos_frame: np.ndarray) -> float:
    """Facing direction (rad, angle of the forward vector in the XY plane from +X) of one pose (15, 3):
    forward = (left hip - right hip) x up. The bundled catcher at rest faces -Y: -pi/2."""
    lr = pos_frame[J["thigh.L"]] - pos_frame[J["thigh.R"]]
    return float(np.arctan2(-lr[0], lr[1]))


def body_height(pose: np.ndarray) -> float:
    """A standing-height proxy (m) from one pose (15, 3): mean leg length (hip-knee-ankle) plus the
    pelvis-torso-head chain. Joint-to-joint lengths do not change with the pose, so any frame works."""
    seg = lambda a, b: float(np.linalg.norm(pose[J[a]] - pose[J[b]]))  # noqa: E731
    leg = 0.5 * sum(seg(f"thigh.{s}", f"shin.{s}") + seg(f"shin.{s}", f"foot.{s}") for s in "LR")
    return leg + seg("pelvis", "torso") + seg("torso", "head")


@dataclass(frozen=True)
class Alignment:
    """Maps mocap positions onto the take: p' = R (s (p - root)) + target. rotation: rad about Z;
    scale: body-height ratio (1 without scaling); root (3,) and target (3,): ground points (Z = 0) of the
    mocap and take pelvis at their catches. time_shift: s added to take times to get mocap clip times."""

    rotation: float
    scale: float
    root: np.ndarray
    target: np.ndarray
    time_shift: float

    def apply(self, pos: np.ndarray) -> np.ndarray:
        """(..., 3) mocap positions -> (..., 3) in the take's frame."""
        c, s = np.cos(self.rotation), np.sin(self.rotation)
        rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return (self.scale * (np.asarray(pos) - self.root)) @ rz.T + self.target


def align(take_pos, take_catch: int, mocap_pos, mocap_catch: int, *, take_time: float, mocap_time: float,
          scale_by_height: bool = False) -> Alignment:
    """Alignment of mocap onto the take at their catch frames (indices) and times (s, own clocks)."""
    take_pos, mocap_pos = np.asarray(take_pos, dtype=float), np.asarray(mocap_pos, dtype=float)
    a, b = take_pos[take_catch], mocap_pos[mocap_catch]
    scale = body_height(take_pos[0]) / body_height(mocap_pos[0]) if scale_by_height else 1.0
    ground = lambda p: np.array([p[J["pelvis"], 0], p[J["pelvis"], 1], 0.0])  # noqa: E731
    turn = (heading(a) - heading(b) + np.pi) % (2 * np.pi) - np.pi          # in [-pi, pi)
    return Alignment(float(turn), float(scale), ground(b), ground(a), mocap_time - take_time)


def resample(pos: np.ndarray, times: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Linear interpolation of (F, J, 3) positions at times ``at`` (n,) s; NaN outside [times[0], times[-1]]."""
    pos, times, at = np.asarray(pos, dtype=float), np.asarray(times, dtype=float), np.asarray(at, dtype=float)
    flat = pos.reshape(len(times), -1)
    out = np.stack([np.interp(at, times, flat[:, c], left=np.nan, right=np.nan) for c in range(flat.shape[1])],
                   axis=1)
    return out.reshape((len(at),) + pos.shape[1:])


# ---- per-frame errors --------------------------------------------------------------------------------

def joint_errors_cm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per frame and joint distance (F, J) in cm between two (F, J, 3) arrays in metres (NaN stays NaN)."""
    return 100.0 * np.linalg.norm(np.asarray(a, dtype=float) - np.asarray(b, dtype=float), axis=-1)


def mpjpe_cm(errors_cm: np.ndarray) -> np.ndarray:
    """Mean per-joint position error (F,) cm from per-joint errors (F, J) cm."""
    errors_cm = np.asarray(errors_cm, dtype=float)
    ok = np.isfinite(errors_cm)
    n = ok.sum(axis=1)
    total = np.where(ok, errors_cm, 0.0).sum(axis=1)
    return np.divide(total, n, out=np.full(len(errors_cm), np.nan), where=n > 0)


@dataclass
class Comparison:
    """The comparison of one take with one mocap clip, on the take's frames.

    times: (F,) s take clock; mocap_aligned: (F, J, 3) m mocap resampled at the take's frames and moved
    onto it (NaN where the clip has no frame); errors_cm (F, J); mpjpe_cm (F,); hand speed per frame of
    the catching hands (F,) m/s for take and mocap; take / mocap: CatchFigures; alignment.
    summary(): the JSON figures of ``compare --json``.
    """

    times: np.ndarray
    mocap_aligned: np.ndarray
    errors_cm: np.ndarray
    mpjpe_cm: np.ndarray
    take_hand_speed: np.ndarray
    mocap_hand_speed: np.ndarray
    take: CatchFigures
    mocap: CatchFigures
    alignment: Alignment
    catch_time_diff: float
    extra: dict = field(default_factory=dict)
    extra_columns: dict = field(default_factory=dict)

    def summary(self) -> dict:
        r = lambda v: None if v is None or not np.isfinite(v) else round(float(v), 4)  # noqa: E731
        valid = np.isfinite(self.mpjpe_cm)
        per_joint = np.nanmean(self.errors_cm[valid], axis=0) if valid.any() else np.full(len(BODY_NAMES), np.nan)
        return {
            "catch_time_diff": r(self.catch_time_diff),
            "mpjpe_cm": r(float(np.nanmean(self.mpjpe_cm)) if valid.any() else np.nan),
            "mpjpe_at_catch_cm": r(self.mpjpe_cm[int(np.argmin(np.abs(self.times - self.take.catch_time)))]),
            "hand_speed_at_catch": {"sim": r(self.take.hand_speed), "mocap": r(self.mocap.hand_speed)},
            "peak_hand_speed": {"sim": r(self.take.peak_hand_speed), "mocap": r(self.mocap.peak_hand_speed)},
            "hand_height_at_catch": {"sim": r(self.take.hand_height), "mocap": r(self.mocap.hand_height)},
            "give_m": {"sim": r(self.take.give_m), "mocap": r(self.mocap.give_m)},
            "give_s": {"sim": r(self.take.give_s), "mocap": r(self.mocap.give_s)},
            "joint_error_cm": {n: r(v) for n, v in zip(BODY_NAMES, per_joint)},
            "frames_compared": int(valid.sum()),
            "heading_offset_deg": r(np.degrees(self.alignment.rotation)),
            "scale": r(self.alignment.scale),
            **self.extra,
        }


def compare(take_pos, take_times, take_event: CatchEvent, mocap_pos, mocap_times, mocap_event: CatchEvent, *,
            scale_by_height: bool = False, take_time_offset: float = 0.0) -> Comparison:
    """Compare a take (F, 15, 3) m at take_times (F,) s with mocap (M, 15, 3) m at mocap_times (M,) s.

    The events give each catch on its own clock. take_time_offset: s on the mocap clock of the take's
    t = 0 (the fitted release time when the take reproduces the clip's throw, else 0); the catch-time
    difference is take catch + offset - mocap catch (s; positive: the simulation catches later).
    """
    take_pos, take_times = np.asarray(take_pos, dtype=float), np.asarray(take_times, dtype=float)
    mocap_pos, mocap_times = np.asarray(mocap_pos, dtype=float), np.asarray(mocap_times, dtype=float)
    for name, p, t in (("take", take_pos, take_times), ("mocap", mocap_pos, mocap_times)):
        if p.ndim != 3 or p.shape[1:] != (len(BODY_NAMES), 3) or len(t) != len(p):
            raise ValueError(f"{name} positions must be (F, {len(BODY_NAMES)}, 3) with F times; got {p.shape} "
                             f"and {t.shape}")
        if not np.all(np.isfinite(p)):
            raise ValueError(f"{name} positions have non-finite values")
    al = align(take_pos, take_event.frame, mocap_pos, mocap_event.frame, take_time=take_event.time,
               mocap_time=mocap_event.time, scale_by_height=scale_by_height)
    moved = al.apply(resample(mocap_pos, mocap_times, take_times + al.time_shift))
    errors = joint_errors_cm(take_pos, moved)
    take_fig = catch_figures(take_pos, take_times, take_event)
    mocap_fig = catch_figures(mocap_pos, mocap_times, mocap_event)
    take_speed = speeds(take_pos[:, list(take_event.hands)], take_times).mean(axis=1)
    mocap_speed = resample(speeds(mocap_pos[:, list(mocap_event.hands)], mocap_times).mean(axis=1)[:, None, None],
                           mocap_times, take_times + al.time_shift)[:, 0, 0]
    heights = {"hand_height_sim": take_pos[:, list(take_event.hands), 2].mean(axis=1),
               "hand_height_mocap": moved[:, list(mocap_event.hands), 2].mean(axis=1)}
    return Comparison(take_times, moved, errors, mpjpe_cm(errors), take_speed, mocap_speed, take_fig, mocap_fig,
                      al, float(take_event.time + take_time_offset - mocap_event.time), extra_columns=heights)


# ---- per-frame table ---------------------------------------------------------------------------------

def per_frame_columns(cmp: Comparison) -> dict:
    """Per-frame metrics of a comparison as named (F,) columns (NaN where the clip has no frame):
    frame (take frame index), time_s, mpjpe_cm, err_<bone>_cm for each bone, hand_speed_sim,
    hand_speed_mocap (m/s), hand_height_sim, hand_height_mocap (m; the catching hands' mean Z)."""
    cols = {"frame": np.arange(len(cmp.times), dtype=float), "time_s": cmp.times, "mpjpe_cm": cmp.mpjpe_cm}
    for j, name in enumerate(BODY_NAMES):
        cols[f"err_{name}_cm"] = cmp.errors_cm[:, j]
    cols["hand_speed_sim"] = cmp.take_hand_speed
    cols["hand_speed_mocap"] = cmp.mocap_hand_speed
    cols["hand_height_sim"] = cmp.extra_columns["hand_height_sim"]
    cols["hand_height_mocap"] = cmp.extra_columns["hand_height_mocap"]
    return cols


def write_csv(path, columns: dict, *, frame_offset: int = 0) -> None:
    """Write ``columns`` (name -> (F,)) as CSV with a header; ``frame`` is shifted by frame_offset (the
    scene frame of the take's first frame); NaN is written as an empty cell."""
    import csv
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(names)
        for row in data:
            out = []
            for n, v in zip(names, row):
                if not np.isfinite(v):
                    out.append("")
                elif n == "frame":
                    out.append(str(int(v) + frame_offset))
                else:
                    out.append(f"{v:.5g}")
            w.writerow(out)
