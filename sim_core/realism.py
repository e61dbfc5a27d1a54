"""How a catch compares with people's: the realism measures of one take, from its recorded frames.

Every measure is a pure function of arrays a take records (``result.EpisodeResult``: frame times, body
positions and orientations, the ball track, the catch time), so the same code measures a simulated catch
and a reference mocap take. The human range of each is data (rigs/human_ranges.toml, with its source);
docs/realism.md defines the measures and gives measured figures.

Positions are m in the catcher frame (Z up, the catcher facing -Y at rest), times s since release,
quaternions (w, x, y, z). Speeds come from finite differences of the frames, so a take recorded at a higher
frame rate measures finer: ``eval`` records at MEASURE_FPS (120 frames/s); for ``catch`` pass ``--fps 120``
to get the same figures.
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass

import numpy as np

from .gaze import EYES
from .model import RIGS
from .rotations import rotate

HUMAN_RANGES = RIGS / "human_ranges.toml"
MEASURES = ("reaction_time", "peak_hand_speed_lead", "hand_speed_at_contact", "give_m", "give_s",
            "foot_skate_m", "gaze_error_deg")

MEASURE_FPS = 120.0        # frames/s at which eval records its takes: the hands' last 40 ms before contact
                           # (planner.Meet) vanish between frames at 30 frames/s
MOVE_HAND_SPEED = 0.15     # m/s, a hand faster than this (relative to the pelvis) has started to move
MOVE_PELVIS_SPEED = 0.10   # m/s, a pelvis faster than this has started to move
REST_SPEED = 0.20          # m/s, a hand slower than this relative to the pelvis has come to rest (give),
STOP_SHARE = 0.5           # and so has one at a local minimum of its speed below this share of its peak
FLAT_HEIGHT = 0.01         # m, a foot within this of its height at frame 0 stands on the floor
FLAT_SECONDS = 0.1         # s, the shortest stance that counts for foot skate
SOLE = (0.0, -0.08, -0.07)  # m, the middle of the sole in a foot body's frame (the foot box, catcher.xml)
FORWARD = (0.0, -1.0, 0.0)  # the head's forward axis in its own frame (the catcher faces -Y at rest)


@dataclass(frozen=True)
class HumanRange:
    """The range people show on one measure: ``low`` <= value <= ``high`` in ``unit``; ``source`` says
    where it comes from."""

    low: float
    high: float
    unit: str
    what: str
    source: str

    def contains(self, value: float | None) -> bool:
        """Whether ``value`` lies in the range (None, a measure that could not be taken, does not)."""
        return value is not None and math.isfinite(value) and self.low <= value <= self.high


@functools.lru_cache(maxsize=2)
def human_ranges(path: str = str(HUMAN_RANGES)) -> dict[str, HumanRange]:
    """{measure: HumanRange} from ``path`` (rigs/human_ranges.toml); ValueError naming the file and the
    measure when one is missing or malformed."""
    with open(path, "rb") as f:
        table = tomllib.load(f)
    ranges = {}
    for name in MEASURES:
        row = table.get(name)
        try:
            ranges[name] = HumanRange(float(row["low"]), float(row["high"]), str(row["unit"]),
                                      str(row["what"]), " ".join(str(row["source"]).split()))
        except (TypeError, KeyError, ValueError) as e:
            raise ValueError(f"{path}: the human range [{name}] needs low, high, unit, what and source ({e})") from e
        if not ranges[name].low <= ranges[name].high:
            raise ValueError(f"{path}: [{name}] low {ranges[name].low:g} is above high {ranges[name].high:g}")
    return ranges


# ---- kinematics of the frames ---------------------------------------------------------------------------

def speeds(times: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """Speed (F,) m/s of a point track ``pos`` (F, 3) m at ``times`` (F,) s: the backward difference over
    the interval ending at each frame (frame 0: the forward one)."""
    times, pos = np.asarray(times, float), np.asarray(pos, float)
    if len(times) < 2:
        return np.zeros(len(times))
    step = np.linalg.norm(np.diff(pos, axis=0), axis=1) / np.maximum(np.diff(times), 1e-9)
    return np.concatenate([step[:1], step])


def in_frame(quat: np.ndarray, origin: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """Points (F, 3) m of ``pos`` (F, 3) in the moving frame of ``origin`` (F, 3) m and ``quat`` (F, 4)."""
    inverse = np.asarray(quat, float) * np.array([1.0, -1.0, -1.0, -1.0])
    return rotate(inverse, np.asarray(pos, float) - np.asarray(origin, float))


def first_index(mask: np.ndarray, start: int = 0) -> int | None:
    """The first index >= ``start`` where ``mask`` (F,) bool is True, or None."""
    hits = np.flatnonzero(np.asarray(mask, bool)[start:])
    return None if len(hits) == 0 else int(hits[0]) + start


def contact_frame(times: np.ndarray, catch_time: float) -> int:
    """The last frame index at or before ``catch_time`` s."""
    return max(int(np.searchsorted(np.asarray(times, float), catch_time + 1e-9, side="right")) - 1, 0)


# ---- the measures -------------------------------------------------------------------------------------

def reaction_time(times: np.ndarray, hands: np.ndarray, pelvis: np.ndarray, pelvis_quat: np.ndarray
                  ) -> float | None:
    """s from the release (time 0) to the first purposeful movement: the first frame where a hand moves
    faster than MOVE_HAND_SPEED relative to the pelvis or the pelvis faster than MOVE_PELVIS_SPEED.
    ``hands`` (F, H, 3) m, ``pelvis`` (F, 3) m, ``pelvis_quat`` (F, 4). None if nothing moves."""
    moving = speeds(times, pelvis) > MOVE_PELVIS_SPEED
    for h in range(np.shape(hands)[1]):
        moving |= speeds(times, in_frame(pelvis_quat, pelvis, hands[:, h])) > MOVE_HAND_SPEED
    moving[0] = False                      # frame 0 has no interval of its own
    i = first_index(moving)
    return None if i is None else float(0.5 * (times[i - 1] + times[i]))   # within the interval ending at i


def peak_hand_speed_lead(times: np.ndarray, hand: np.ndarray, catch_time: float, start: float = 0.0
                         ) -> float | None:
    """s from the catching hand's peak speed to contact: ``hand`` (F, 3) m, its world speed's largest
    value over the frames from ``start`` s to the contact frame (``contact_frame``), at the middle of its
    interval."""
    times = np.asarray(times, float)
    c = contact_frame(times, catch_time)
    v = speeds(times, hand)
    lo = max(first_index(times >= start) or 1, 1)
    if c < lo:
        return None
    i = lo + int(np.argmax(v[lo:c + 1]))
    return float(catch_time - 0.5 * (times[i] + times[i - 1]))


def hand_speed_at_contact(times: np.ndarray, hand: np.ndarray, catch_time: float) -> float | None:
    """m/s, the catching hand's world speed ``hand`` (F, 3) m over the frame interval that ends at the
    last frame at or before contact."""
    if len(times) < 2:
        return None
    c = max(contact_frame(times, catch_time), 1)
    return float(speeds(times, hand)[c])


def give(times: np.ndarray, hand: np.ndarray, pelvis: np.ndarray, pelvis_quat: np.ndarray,
         catch_time: float) -> tuple[float | None, float | None]:
    """(give_m m, give_s s): the catching hand's largest distance, relative to the pelvis frame, from
    where it was at contact, until it first comes to rest relative to the pelvis (``first_stop``), and
    how long after contact that is. ``hand`` (F, 3), ``pelvis`` (F, 3) m, ``pelvis_quat`` (F, 4).
    (None, None) if it never comes to rest within the take."""
    times = np.asarray(times, float)
    rel = in_frame(pelvis_quat, pelvis, hand)
    c = contact_frame(times, catch_time)
    rest = first_stop(speeds(times, rel), c + 1)
    if rest is None:
        return None, None
    start = rel[c] + (rel[min(c + 1, len(rel) - 1)] - rel[c]) * _share(times, c, catch_time)
    travel = np.linalg.norm(rel[c + 1:rest + 1] - start, axis=1)
    rest_time = float(times[rest - 1]) if rest - 1 > c else float(catch_time)
    return float(travel.max()) if len(travel) else 0.0, max(rest_time - catch_time, 0.0)


def first_stop(speed: np.ndarray, start: int) -> int | None:
    """The first index >= ``start`` where ``speed`` (F,) m/s has come to rest: below REST_SPEED, or a
    local minimum below STOP_SHARE of the largest speed since ``start`` (the hand's first stop, after
    which a person may go on to move the ball elsewhere). None if it never does."""
    peak = 0.0
    for i in range(start, len(speed)):
        peak = max(peak, float(speed[i]))
        if speed[i] < REST_SPEED:
            return i
        if 0 < i < len(speed) - 1 and speed[i] <= speed[i - 1] and speed[i] <= speed[i + 1] \
                and speed[i] < STOP_SHARE * peak:
            return i
    return None


def foot_skate(times: np.ndarray, soles: np.ndarray) -> float:
    """m, the largest horizontal slide of a foot while it stands on the floor: over each run of frames at
    least FLAT_SECONDS long with the sole within FLAT_HEIGHT of its height at frame 0, its largest
    horizontal distance from where the run began. ``times`` (F,) s; ``soles`` (F, 2, 3) m: the middle of
    each sole (SOLE)."""
    worst = 0.0
    times, soles = np.asarray(times, float), np.asarray(soles, float)
    for k in range(soles.shape[1]):
        track = soles[:, k]
        flat = np.abs(track[:, 2] - track[0, 2]) <= FLAT_HEIGHT
        for a, b in _runs(flat):
            if times[b - 1] - times[a] >= FLAT_SECONDS - 1e-9:
                slide = np.linalg.norm(track[a:b, :2] - track[a, :2], axis=1).max()
                worst = max(worst, float(slide))
    return worst


def gaze_error(head: np.ndarray, head_quat: np.ndarray, ball: np.ndarray, frames: slice) -> float | None:
    """deg, the median over ``frames`` of the angle between the head's forward axis (its -Y, FORWARD) and
    the ball seen from the eyes (EYES). ``head`` (F, 3) m, ``head_quat`` (F, 4), ``ball`` (F, 3) m."""
    head, head_quat, ball = (np.asarray(a, float)[frames] for a in (head, head_quat, ball))
    if len(head) == 0:
        return None
    sight = ball - (head + rotate(head_quat, EYES))
    forward = rotate(head_quat, FORWARD)
    cos = np.einsum("ij,ij->i", sight, forward) / np.maximum(np.linalg.norm(sight, axis=1), 1e-9)
    return float(np.median(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))))


# ---- one take -----------------------------------------------------------------------------------------

def take_measures(times: np.ndarray, body_names, body_pos: np.ndarray, body_quat: np.ndarray,
                  ball_pos: np.ndarray, catch_time: float | None, catch_hand: str | None = None) -> dict:
    """{measure: value or None} of one take (MEASURES): ``times`` (F,) s since release, ``body_pos``
    (F, B, 3) m and ``body_quat`` (F, B, 4) of the bodies named ``body_names`` (result.EpisodeResult's),
    ``ball_pos`` (F, 3) m, ``catch_time`` s of contact (None: no catch, only reaction and foot skate),
    ``catch_hand`` "L" or "R" (None: the hand nearer the ball at contact)."""
    names = list(body_names)
    part = {n: np.asarray(body_pos, float)[:, names.index(n)] for n in
            ("pelvis", "head", "hand.L", "hand.R", "foot.L", "foot.R")}
    quat = {n: np.asarray(body_quat, float)[:, names.index(n)] for n in ("pelvis", "head", "foot.L", "foot.R")}
    times = np.asarray(times, float)
    hands = np.stack([part["hand.L"], part["hand.R"]], axis=1)
    out = dict.fromkeys(MEASURES)
    out["reaction_time"] = reaction_time(times, hands, part["pelvis"], quat["pelvis"])
    soles = [part[f] + rotate(quat[f], SOLE) for f in ("foot.L", "foot.R")]
    out["foot_skate_m"] = foot_skate(times, np.stack(soles, axis=1))
    if catch_time is None or len(times) < 2:
        return _rounded(out)
    c = contact_frame(times, catch_time)
    side = catch_hand or nearer_hand(part["hand.L"][c], part["hand.R"][c], np.asarray(ball_pos, float)[c])
    hand = part[f"hand.{side}"]
    start = out["reaction_time"] or 0.0
    out["peak_hand_speed_lead"] = peak_hand_speed_lead(times, hand, catch_time, start)
    out["hand_speed_at_contact"] = hand_speed_at_contact(times, hand, catch_time)
    out["give_m"], out["give_s"] = give(times, hand, part["pelvis"], quat["pelvis"], catch_time)
    first = first_index(times >= start) or 0
    out["gaze_error_deg"] = gaze_error(part["head"], quat["head"], ball_pos, slice(first, c + 1))
    return _rounded(out)


def episode_measures(result) -> dict:
    """``take_measures`` of a result.EpisodeResult: of its catch if it caught, else reaction and foot
    skate only."""
    caught = result.outcome == "caught"
    return take_measures(result.times, result.body_names, result.body_pos, result.body_quat, result.ball_pos,
                         result.catch_time if caught else None, result.diagnostics.get("catch_hand"))


def nearer_hand(left: np.ndarray, right: np.ndarray, ball: np.ndarray) -> str:
    """"L" or "R": the hand (3,) m nearer ``ball`` (3,) m."""
    return "L" if np.linalg.norm(left - ball) <= np.linalg.norm(right - ball) else "R"


# ---- over many catches --------------------------------------------------------------------------------

def summarise(per_catch: list[dict], ranges: dict[str, HumanRange] | None = None) -> dict:
    """The ``realism`` object of ``eval --json`` over the catches' ``take_measures``: per measure its
    ``median`` (over the catches where it could be taken) and ``share_in_human_range`` (of all catches;
    one not taken is out of range), and ``overall``, the share of catches with every measure in range.
    Empty lists give None."""
    ranges = ranges or human_ranges()
    out = {}
    n = len(per_catch)
    for name in MEASURES:
        values = [m[name] for m in per_catch if m.get(name) is not None]
        inside = sum(ranges[name].contains(m.get(name)) for m in per_catch)
        out[name] = {"median": round(float(np.median(values)), 4) if values else None,
                     "share_in_human_range": round(inside / n, 4) if n else None}
    every = sum(all(ranges[k].contains(m.get(k)) for k in MEASURES) for m in per_catch)
    out["overall"] = round(every / n, 4) if n else None
    out["catches"] = n
    return out


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[(start, end)] index ranges (end exclusive) of the runs of True in ``mask`` (F,) bool."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(m))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def _share(times: np.ndarray, i: int, t: float) -> float:
    """Where ``t`` s lies between frames ``i`` and ``i + 1`` (0-1; 0 at the last frame)."""
    if i + 1 >= len(times):
        return 0.0
    return float(min(max((t - times[i]) / max(times[i + 1] - times[i], 1e-9), 0.0), 1.0))


def _rounded(measures: dict) -> dict:
    return {k: None if v is None else round(float(v), 4) for k, v in measures.items()}
