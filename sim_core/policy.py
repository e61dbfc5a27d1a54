"""The learned timing policy (thesis chapter 5): when to move on from one catching phase to the next.

State (thesis 5.3.1), all floats: ``d_ball`` m from the ball to the interception point, ``t_ball`` s the ball
still needs to get there, ``d_hand`` m from the catching palm(s) to their interception targets (mean),
``d_com`` m (horizontal) from the COM to the interception COM; and one the thesis's standing character did
not need: ``travel`` m, d_com at the episode's first decision, the way the plan asks the body to go (about
0 for a catch from the spot, 0.1-0.2 m for a lunge step, 0.4 m and more for a walk), which the arms wait
for. Actions (5.3.2): stay or move on, taken
every ``DECISION_INTERVAL`` = 40 ms (every 5th controller tick of 8 ms) while the phase is ready or
reaching; adapting is left only by contact (the catching phase is not chosen).

Actor: a linear preference per deciding phase over the state itself, ``h = actor[phase] . x`` with
``x = actor_features(state)`` (A,) = [1, t_ball, d_hand, d_com, d_ball, travel], each over its unit in
``ACTOR_SCALES``: h = 0 is a switching
plane in the state, a threshold on t_ball that moves with the distances the hand, the body and the ball
still have to go. Move on with probability sigmoid(h) (the two-action softmax with the stay preference
fixed at 0). ``Policy.from_schedule`` writes the fixed schedule in this form (h = k (threshold - t_ball)).
Deterministic use (evaluation, the planner): move on at the decision where the stochastic policy would have
moved on, since the phase began, with probability at least ``quantile`` (stored in the file; 0.5 = its
median switching time); or plain argmax (h > 0).

Critic: ``V = critic[phase] . phi`` over normalised Gaussian radial-basis features ``features(state)`` (F,)
= [1 (bias), a 2-D grid over (t_ball, d_hand) (8 x 5), 1-D grids over d_ball, d_com and travel (5 each)]:
the value of a state is far from linear (a late switch ends at -20000), so the critic gets the grids;
F = 56 per phase. Without travel the critic mixes walking catches (most arrive late, at a high reward)
with catches from the spot (most arrive early), and the actor learns to wait longer in the walks. The learning itself is in ``train.py``.

Policy file (``.npz`` without pickle, written with fixed zip timestamps so the same weights give the same
bytes): arrays ``format`` (str, "catch_motion.policy"), ``version`` (int, FORMAT_VERSION), ``features``
(K,) the feature layout, ``rule`` (2,) [decision interval s, quantile], ``actor`` (2, A) and ``critic``
(2, F) float64, ``meta`` (str, a JSON object: how it was trained, its fingerprint and validation table). ``Policy.load`` checks all of that and raises ValueError naming the file; there is no
fallback to another policy.
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import math
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

FORMAT = "catch_motion.policy"
FORMAT_VERSION = 2
DEFAULT_POLICY = Path(__file__).resolve().parent.parent / "rigs" / "policies" / "default.npz"
DECISION_INTERVAL = 0.040            # s between decisions (5 controller ticks of 8 ms)
STATE = ("d_ball", "t_ball", "d_hand", "d_com", "travel")   # the learning state (m, s, m, m, m), in this order
DECIDING = ("ready", "reaching")      # phases in which the policy chooses stay / move on
GREEDY = ("quantile", "argmax")      # deterministic decision rules (see PolicySchedule)

T_CENTRES = np.linspace(0.0, 1.4, 8)      # s, t_ball
HAND_CENTRES = np.linspace(0.0, 0.6, 5)   # m, d_hand
BALL_CENTRES = np.linspace(0.0, 8.0, 5)   # m, d_ball
COM_CENTRES = np.linspace(0.0, 2.0, 5)    # m, d_com
TRAVEL_CENTRES = np.linspace(0.0, 1.6, 5)  # m, travel
N_FEATURES = 1 + T_CENTRES.size * HAND_CENTRES.size + BALL_CENTRES.size + COM_CENTRES.size + TRAVEL_CENTRES.size
ACTOR_SCALES = np.array([1.0, 1.0, 1.0, 8.0, 0.5])   # the actor's units of t_ball (s), d_hand, d_com, d_ball,
                                                     # travel (m)
N_ACTOR = 1 + ACTOR_SCALES.size
ARRAY_NAMES = ("format", "version", "features", "rule", "actor", "critic", "meta")


def feature_layout() -> np.ndarray:
    """The feature definition as one float array (K,): the critic's four centre grids with their sizes in
    front, then the actor's scales. Stored in every policy file; a file made for another layout is refused."""
    grids = (T_CENTRES, HAND_CENTRES, BALL_CENTRES, COM_CENTRES, TRAVEL_CENTRES)
    return np.concatenate([[float(g.size) for g in grids], *grids, ACTOR_SCALES])


def _rbf(x: float, centres: np.ndarray) -> np.ndarray:
    """Gaussian bumps (n,) of ``x`` at ``centres`` (n,), width = the grid spacing; x is clipped to the grid."""
    width = centres[1] - centres[0]
    x = min(max(x, centres[0]), centres[-1])
    return np.exp(-0.5 * ((x - centres) / width) ** 2)


def features(state) -> np.ndarray:
    """The critic's features phi (N_FEATURES,) of ``state`` = (d_ball m, t_ball s, d_hand m, d_com m, travel m)."""
    d_ball, t_ball, d_hand, d_com, travel = (float(v) for v in state)
    grid = np.outer(_rbf(t_ball, T_CENTRES), _rbf(d_hand, HAND_CENTRES)).ravel()
    grid /= grid.sum()
    bumps = [_rbf(x, c) for x, c in ((d_ball, BALL_CENTRES), (d_com, COM_CENTRES), (travel, TRAVEL_CENTRES))]
    return np.concatenate([[1.0], grid, *(b / b.sum() for b in bumps)])


def actor_features(state) -> np.ndarray:
    """The actor's features x (N_ACTOR,) of ``state`` = (d_ball m, t_ball s, d_hand m, d_com m, travel m):
    [1, t_ball, d_hand, d_com, d_ball / 8, travel], each divided by its ACTOR_SCALES unit."""
    d_ball, t_ball, d_hand, d_com, travel = (float(v) for v in state)
    return np.concatenate([[1.0], np.array([t_ball, d_hand, d_com, d_ball, travel]) / ACTOR_SCALES])


def sigmoid(h: float) -> float:
    """Probability of moving on for preference h (numerically safe)."""
    if h >= 0:
        return 1.0 / (1.0 + math.exp(-h))
    e = math.exp(h)
    return e / (1.0 + e)


@dataclass
class Policy:
    """Weights of the timing policy. actor: (len(DECIDING), N_ACTOR), critic: (len(DECIDING), N_FEATURES)
    float64; meta: a JSON-ready
    dict describing how it was made; name: provenance string used in results; quantile: the deterministic
    rule moves on once the stochastic policy would have with this probability (see PolicySchedule)."""

    actor: np.ndarray
    critic: np.ndarray
    meta: dict = field(default_factory=dict)
    name: str = "policy:untrained"
    quantile: float = 0.5

    @classmethod
    def untrained(cls, bias: float = 0.0) -> "Policy":
        """Zero weights except the actor's bias ``bias`` (preference for moving on before any learning).
        Greedy, an untrained policy (bias <= 0) never moves on: it stays in the ready phase."""
        actor = np.zeros((len(DECIDING), N_ACTOR))
        actor[:, 0] = bias
        return cls(actor, np.zeros((len(DECIDING), N_FEATURES)), {"untrained": True, "bias": bias})

    @classmethod
    def from_schedule(cls, thresholds: dict, sharpness: float) -> "Policy":
        """The fixed schedule as an untrained policy: h = sharpness (thresholds[phase] - t_ball), 1/s times
        s, so it moves on around the phase's threshold (s of t_ball), within about 2 / sharpness s."""
        actor = np.zeros((len(DECIDING), N_ACTOR))
        for k, phase in enumerate(DECIDING):
            actor[k, :2] = sharpness * thresholds[phase], -sharpness * ACTOR_SCALES[0]
        meta = {"untrained": True, "thresholds": dict(thresholds), "sharpness": sharpness}
        return cls(actor, np.zeros((len(DECIDING), N_FEATURES)), meta)

    def preference(self, phase: str, x: np.ndarray) -> float:
        """Actor preference h for moving on from ``phase`` at actor features ``x`` (N_ACTOR,)."""
        return float(self.actor[DECIDING.index(phase)] @ x)

    def value(self, phase: str, phi: np.ndarray) -> float:
        """Critic value V (reward units of train.py) of ``phase`` at features ``phi``."""
        return float(self.critic[DECIDING.index(phase)] @ phi)

    def to_bytes(self) -> bytes:
        """The policy file's bytes: a .npz (zip of .npy, no pickle) with fixed timestamps, so identical
        weights give identical bytes (np.savez stamps the current time into the zip)."""
        arrays = {
            "format": np.array(FORMAT),
            "version": np.array(FORMAT_VERSION, dtype=np.int64),
            "features": feature_layout(),
            "rule": np.array([DECISION_INTERVAL, self.quantile], dtype=np.float64),
            "actor": np.ascontiguousarray(self.actor, dtype=np.float64),
            "critic": np.ascontiguousarray(self.critic, dtype=np.float64),
            "meta": np.array(json.dumps(self.meta, sort_keys=True)),
        }
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as z:
            for key in ARRAY_NAMES:
                info = zipfile.ZipInfo(key + ".npy", date_time=(1980, 1, 1, 0, 0, 0))
                info.external_attr = 0o644 << 16
                with z.open(info, "w") as f:
                    np.lib.format.write_array(f, arrays[key], allow_pickle=False)
        return buf.getvalue()

    def save(self, path) -> Path:
        """Write the policy file ``path`` (see ``to_bytes``) atomically; returns the path."""
        path = Path(path)
        data = self.to_bytes()
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_bytes(data)
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path) -> "Policy":
        """Read a policy file; raises ValueError naming ``path`` and what is wrong with it."""
        path = Path(path)
        try:
            raw = path.read_bytes()
        except OSError as e:
            raise ValueError(f"policy file {path}: cannot be read ({e.strerror or e})") from e
        arrays = _read_arrays(path, raw)
        _check_arrays(path, arrays)
        try:
            meta = json.loads(str(arrays["meta"]))
        except json.JSONDecodeError as e:
            raise ValueError(f"policy file {path}: array 'meta' is not JSON ({e})") from e
        if not isinstance(meta, dict):
            raise ValueError(f"policy file {path}: array 'meta' is not a JSON object")
        name = f"policy:{path.name}#{hashlib.sha256(raw).hexdigest()[:12]}"
        return cls(arrays["actor"].copy(), arrays["critic"].copy(), meta, name, float(arrays["rule"][1]))


def _read_arrays(path: Path, raw: bytes) -> dict:
    """All members of the .npz bytes ``raw`` as arrays (never unpickling); ValueError names ``path``."""
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as z:
            names = set(z.files)
            missing = [n for n in ARRAY_NAMES if n not in names]
            extra = sorted(names - set(ARRAY_NAMES))
            if missing or extra:
                what = [f"missing array(s) {', '.join(missing)}"] if missing else []
                what += [f"unexpected array(s) {', '.join(extra)}"] if extra else []
                raise ValueError(f"policy file {path}: {'; '.join(what)} (is it a Catch Motion policy?)")
            return {n: z[n] for n in ARRAY_NAMES}
    except ValueError as e:
        if str(e).startswith(f"policy file {path}"):
            raise
        raise ValueError(f"policy file {path}: not a valid .npz policy ({e})") from e
    except (OSError, EOFError, zipfile.BadZipFile, KeyError) as e:
        raise ValueError(f"policy file {path}: not a valid .npz policy, corrupt or truncated ({e})") from e


def _check_arrays(path: Path, a: dict) -> None:
    """Format, version, feature layout, shapes, dtypes and finiteness; ValueError naming ``path``."""
    def bad(msg):
        raise ValueError(f"policy file {path}: {msg}")

    if a["format"].shape != () or a["format"].dtype.kind != "U" or str(a["format"]) != FORMAT:
        bad(f"array 'format' is not {FORMAT!r} (is it a Catch Motion policy?)")
    if a["version"].shape != () or a["version"].dtype.kind not in "iu":
        bad("array 'version' must be one integer")
    if int(a["version"]) != FORMAT_VERSION:
        bad(f"format version {int(a['version'])}, but this Catch Motion reads version {FORMAT_VERSION}; "
            "train the policy again (python -m sim_core train)")
    layout = feature_layout()
    if a["features"].shape != layout.shape or not np.array_equal(a["features"], layout):
        bad(f"feature layout {a['features'].shape} differs from this version's {layout.shape}; "
            "train the policy again")
    rule = a["rule"]
    if rule.dtype != np.float64 or rule.shape != (2,) or not np.all(np.isfinite(rule)):
        bad(f"array 'rule' must be 2 finite float64 numbers (decision interval s, quantile), not {rule.shape} "
            f"{rule.dtype}")
    if rule[0] != DECISION_INTERVAL:
        bad(f"it decides every {rule[0]:g} s, this Catch Motion every {DECISION_INTERVAL:g} s; train it again")
    if not 0.0 < rule[1] < 1.0:
        bad(f"quantile {rule[1]:g} in array 'rule' must be between 0 and 1")
    for name, width in (("actor", N_ACTOR), ("critic", N_FEATURES)):
        shape = (len(DECIDING), width)
        if a[name].dtype != np.float64:
            bad(f"array {name!r} has dtype {a[name].dtype}, expected float64")
        if a[name].shape != shape:
            bad(f"array {name!r} has shape {a[name].shape}, expected {shape}")
        if not np.all(np.isfinite(a[name])):
            bad(f"array {name!r} has {int(np.sum(~np.isfinite(a[name])))} non-finite value(s)")
    if a["meta"].shape != () or a["meta"].dtype.kind != "U":
        bad("array 'meta' must be one string")


@functools.lru_cache(maxsize=8)
def _load_cached(path: str, mtime_ns: int, size: int) -> Policy:
    policy = Policy.load(path)
    policy.actor.setflags(write=False)
    policy.critic.setflags(write=False)
    return policy


def load_policy(path="") -> Policy:
    """The policy in ``path`` ("" = the bundled rigs/policies/default.npz), cached while the file is
    unchanged. The arrays are read-only (shared); ValueError names the file if it is missing or bad."""
    path = Path(path) if str(path) else DEFAULT_POLICY
    try:
        st = path.stat()
    except OSError as e:
        raise ValueError(f"policy file {path}: cannot be read ({e.strerror or e})") from e
    return _load_cached(str(path), st.st_mtime_ns, st.st_size)


class PolicySchedule:
    """Phase timing by a policy, for ``Episode`` (the schedule interface of planner.FixedSchedule).

    ``move_on(phase, t_ball, d_hand, d_com, d_ball=, t=)`` is asked every controller tick; the policy
    decides only every DECISION_INTERVAL s (other ticks: stay). ``rng`` None = deterministic (for use);
    a numpy Generator = stochastic (training exploration: move on with probability sigmoid(h)).
    Deterministic rules (``greedy``): "quantile" moves on once the running product of (1 - sigmoid(h))
    over the phase's decisions has fallen to 1 - ``quantile`` (default: the policy's own), i.e. when the
    stochastic policy would have moved on with that probability; "argmax" moves on iff h > 0 (a policy
    that learned a moderate per-decision hazard may then never move on). ``record`` keeps every decision
    in ``log`` as (t s, phase index, state (5,), moved) for the learner.
    """

    full_state = True    # Episode passes d_ball and t as keywords to schedules that say so

    def __init__(self, policy: Policy, rng: np.random.Generator | None = None, record: bool = False,
                 greedy: str = "quantile", quantile: float | None = None):
        if greedy not in GREEDY:
            raise ValueError(f"greedy {greedy!r} must be one of {', '.join(GREEDY)}")
        quantile = policy.quantile if quantile is None else quantile
        if not 0.0 < quantile < 1.0:
            raise ValueError(f"quantile {quantile!r} must be between 0 and 1")
        self.stay_limit = math.log1p(-quantile)
        self.policy, self.rng, self.record, self.greedy = policy, rng, record, greedy
        self.name = policy.name
        self.log: list[tuple[float, int, tuple, bool]] = []
        self._next_t = None
        self._last_t = None
        self._phase = None
        self._stay_log = 0.0         # log P(still in this phase) under the stochastic policy
        self._travel = None          # m, d_com at the episode's first decision

    def due(self, t: float) -> bool:
        """Whether a decision is due at time ``t`` s: the first call, then every DECISION_INTERVAL.
        Time going backwards means a new episode, and restarts the clock."""
        if self._last_t is None or t < self._last_t:
            self._next_t = t
            self._phase, self._travel = None, None
        self._last_t = t
        if t + 1e-9 < self._next_t:
            return False
        while self._next_t <= t + 1e-9:
            self._next_t += DECISION_INTERVAL
        return True

    def move_on(self, phase: str, t_ball: float, d_hand: float, d_com: float, *, d_ball: float | None = None,
                t: float | None = None) -> bool:
        """Whether to leave ``phase`` now. t_ball s, d_hand m, d_com m, d_ball m (required), t s since
        release (None: decide at every call)."""
        if phase not in DECIDING:
            return False
        if d_ball is None:
            raise ValueError("PolicySchedule needs d_ball (the Episode passes it to schedules with full_state)")
        if t is not None and not self.due(t):
            return False
        if self._travel is None:
            self._travel = float(d_com)
        state = (float(d_ball), float(t_ball), float(d_hand), float(d_com), self._travel)
        h = self.policy.preference(phase, actor_features(state))
        if phase != self._phase:
            self._phase, self._stay_log = phase, 0.0
        if self.rng is not None:
            moved = bool(self.rng.random() < sigmoid(h))
        elif self.greedy == "argmax":
            moved = bool(h > 0.0)
        else:
            self._stay_log += math.log1p(-sigmoid(h)) if h < 30 else -30.0
            moved = bool(self._stay_log <= self.stay_limit)
        if self.record:
            self.log.append((float(t) if t is not None else math.nan, DECIDING.index(phase), state, moved))
        return moved


def policy_schedule(path="", rng=None, record: bool = False) -> PolicySchedule:
    """A PolicySchedule of the policy file ``path`` ("" = bundled default)."""
    return PolicySchedule(load_policy(path), rng, record)
