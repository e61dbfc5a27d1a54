"""Offline training of the timing policy (thesis 5.3): actor-critic with TD(lambda) over training throws.

``train(episodes=600, seed=S, out=PATH)`` learns a ``policy.Policy`` and writes it. Episodes are throws of
the standard suite with suite seed ``S`` (indices 0, 1, 2, ...; throws the planner declines are skipped:
they have no decision to learn from), caught in turn by the bodies of ``TRAIN_BODIES`` (the bundled one
and the ends of ``fingerprint.BODY_RANGE``; the suite's arrivals scale with each). Evaluate on other suite
seeds (held-out throws).

One episode: the catcher simulates the throw with a stochastic ``PolicySchedule`` (move on with
probability sigmoid(h) at every 40 ms decision in the ready and reaching phases) and ends as soon as the
terminal reward of thesis 5.3.3 is known (``Episode.stop_at_reward``): the hands arrived (palms within
5 cm of their targets before the ball reached the interception point, or a catching palm met the ball
there: R = 1000 - 200 d_com^2 - 800 d_ball^2, m) or the ball passed first (R = -20000). Rewards are multiplied by ``reward_scale`` (1e-3)
for the learner: a constant scale, which changes no preference between policies.

Learning, for the decisions s_0 .. s_{K-1} of an episode (phase-specific weight rows):
  delta_k = r_{k+1} + gamma V(s_{k+1}) - V(s_k)                        (thesis Eq. 5.1; V(terminal) = 0)
  e_c <- gamma lambda e_c + phi(s_k);           critic += alpha_critic delta_k e_c
  e_a <- gamma lambda e_a + (a_k - pi(s_k)) x(s_k);    actor += alpha_actor delta_k e_a
(phi: the critic's radial-basis features, x: the actor's features, ``policy.actor_features``), starting
from the fixed schedule of gains.toml written as a policy (``TrainOptions.start``), with r = 0 before the terminal reward unless shaping is switched on (``shaping="potential"``: the
potential-based term gamma Phi(s') - Phi(s) with Phi = -potential_scale d_hand, which leaves the best
policy unchanged; off by default). The updates are applied after each episode has run, in episode order,
to a copy of the weights that the next batch of ``batch`` (2) episodes starts from; the batches are the
same whether they run in 1 or 2 worker processes, so the same seed gives the same policy bit for bit.

After learning, the deterministic rule's quantile is calibrated: the learned weights run deterministically
with each of ``TrainOptions.quantiles`` on the same further training throws (one per ``calibration_every``
learning episodes), and the quantile with the best mean reward is written into the policy file. Last,
the finished policy and the fixed schedule catch the same validation throws (another suite seed, whole
episodes), and the table of both goes into the file's meta with the fingerprint of the training's inputs
(``fingerprint.py``).
"""

from __future__ import annotations

import math
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from . import __version__
from .config import CatchConfig
from .episode import Episode
from .evaluate import progress_bar
from .bodyspec import BodySpec
from .fingerprint import BODY_RANGE, fingerprint
from .planner import plan
from .policy import DECIDING, DECISION_INTERVAL, N_FEATURES, STATE, Policy, PolicySchedule, actor_features, features, sigmoid
from .skills import load_gains
from .throws import TIERS, episode_seed, suite_throw

# The bodies training throws are caught by, so the policy learns for the heights it is meant for
# (fingerprint.BODY_RANGE): the bundled body and the ends of the range at BMI 22 (``training_body``).
TRAIN_BODIES = (BodySpec.bundled(), BodySpec.from_height(BODY_RANGE[0]), BodySpec.from_height(BODY_RANGE[1]))
SHAPINGS = ("none", "potential")
STARTS = ("fixed", "bias")


@dataclass(frozen=True)
class TrainOptions:
    """Learning parameters. alpha_actor, alpha_critic: step sizes; gamma: discount per decision; lam:
    eligibility-trace decay; reward_scale: multiplies the thesis rewards; start: the actor's starting
    weights, "fixed" (the fixed schedule of gains.toml, ``Policy.from_schedule`` with ``sharpness`` 1/s) or
    "bias" (zero but the bias ``init_bias``: sigmoid(-2) = 12 % per 40 ms decision); shaping: "none" | "potential";
    potential_scale: (scaled reward)/m of the shaping potential; temperature: (first, last) exploration
    temperature tau, linear over the episodes: the training policy moves on with probability
    sigmoid(h / tau) (1 = the policy itself; lower = closer to its deterministic use); critic_warmup:
    the first episodes only train the critic (the actor keeps its starting weights); quantile: written
    into the policy file, the deterministic rule's switching probability (no effect on learning), unless
    calibration chooses it; quantiles, calibration_every: after learning, the deterministic rule is run
    with each of ``quantiles`` on the same further training throws (not learned from; one per
    calibration_every learning episodes, so 100 for 600) and the quantile with the best mean reward goes
    into the file (no calibration throws, as for a few episodes: keep ``quantile``); validation,
    validation_seed: the finished policy and the fixed schedule catch the first ``validation`` throws of
    suite seed ``validation_seed`` (at most one per 10 learning episodes; whole episodes, neither training
    nor held-out throws), and their
    caught / fell / missed counts and mean reward go into the file (0: no validation); tiers: suite tiers
    the throws cycle through; batch: episodes run on the same weights; chart_every: the history keeps the actor weights every
    n-th episode ran with, so tools/policy_charts.py can rerun it to its end for the phase chart."""

    alpha_actor: float = 0.05
    alpha_critic: float = 0.2
    gamma: float = 1.0
    lam: float = 0.5
    reward_scale: float = 1e-3
    start: str = "fixed"
    sharpness: float = 25.0
    init_bias: float = -2.0
    shaping: str = "none"
    potential_scale: float = 1.0
    tiers: tuple = TIERS
    batch: int = 2
    chart_every: int = 20
    temperature: tuple = (1.0, 1.0)
    critic_warmup: int = 100
    quantile: float = 0.5
    quantiles: tuple = (0.2, 0.4, 0.6)
    calibration_every: int = 6
    validation: int = 60
    validation_seed: int = 2024

    def __post_init__(self):
        if self.shaping not in SHAPINGS:
            raise ValueError(f"shaping {self.shaping!r} must be one of {', '.join(SHAPINGS)}")
        if self.start not in STARTS:
            raise ValueError(f"start {self.start!r} must be one of {', '.join(STARTS)}")
        for name in ("alpha_actor", "alpha_critic", "reward_scale", "sharpness"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} {v!r} must be a positive number")
        if not (0.0 < self.gamma <= 1.0 and 0.0 <= self.lam <= 1.0):
            raise ValueError(f"gamma {self.gamma!r} must be in (0, 1] and lam {self.lam!r} in [0, 1]")
        if len(self.temperature) != 2 or not all(0.05 <= t <= 10 for t in self.temperature):
            raise ValueError(f"temperature {self.temperature!r} must be two numbers in [0.05, 10]")
        if not all(0.0 < q < 1.0 for q in (self.quantile, *self.quantiles)) or not self.quantiles:
            raise ValueError(f"quantile {self.quantile!r} and quantiles {self.quantiles!r} must be between 0 and 1")
        if self.calibration_every < 1:
            raise ValueError(f"calibration_every {self.calibration_every!r} must be at least 1")
        if self.validation < 0 or self.validation_seed < 0:
            raise ValueError("validation and validation_seed must be 0 or more")
        if self.batch < 1 or self.chart_every < 1:
            raise ValueError("batch and chart_every must be at least 1")
        bad = [t for t in self.tiers if t not in TIERS]
        if bad or not self.tiers:
            raise ValueError(f"tiers {list(self.tiers)!r} must be some of {', '.join(TIERS)}")


@dataclass
class TrainResult:
    """What ``train`` returns: the policy, one dict per episode (``history``: n, index, tier, reward,
    arrived, decisions, td_error, phase_time {phase: s} until the reward was known, and for every
    chart_every-th episode ``actor``, the weights it ran with, as nested lists) and a summary."""

    policy: Policy
    history: list = field(default_factory=list)
    summary: dict = field(default_factory=dict)


def starting_policy(options: TrainOptions) -> Policy:
    """The policy training starts from (``TrainOptions.start``): the fixed schedule of gains.toml as a
    policy, or zero weights but the actor's bias."""
    if options.start == "bias":
        return Policy.untrained(options.init_bias)
    schedule = load_gains()["schedule"]
    thresholds = {"ready": schedule["reach_at"], "reaching": schedule["adapt_at"]}
    return Policy.from_schedule(thresholds, options.sharpness)


def training_body(index: int) -> BodySpec:
    """The body that catches training throw ``index``: TRAIN_BODIES in turn, each for a run of as many
    throws as there are tiers (so every body meets every tier)."""
    return TRAIN_BODIES[(index // len(TIERS)) % len(TRAIN_BODIES)]


def training_config(index: int, **fields) -> CatchConfig:
    """The CatchConfig of training throw ``index``: ``fields`` and its ``training_body``."""
    return CatchConfig(**fields, body=training_body(index))


def training_throws(episodes: int, seed: int, tiers=TIERS, config: CatchConfig = CatchConfig()) -> list[int]:
    """Suite indices (of suite seed ``seed``) of the first ``episodes`` throws the planner does not decline
    (each for its ``training_body``; ``config`` gives the other options)."""
    out, i = [], 0
    while len(out) < episodes:
        if i > 50 * episodes + 1000:
            raise ValueError(f"the planner declines almost every throw of tiers {list(tiers)}: nothing to train on")
        body = training_body(i)
        if not plan(suite_throw(seed, i, tiers, body=body).throw, replace(config, body=body)).declined:
            out.append(i)
        i += 1
    return out


def run_episode(job: tuple) -> dict:
    """Simulate one training episode (a picklable job). ``job`` = (suite seed, suite index, tiers, actor
    (2, F), rng seed (tuple of ints), full: run to the end). Returns the decision log (t (K,) s, phase
    (K,) index into DECIDING, state (K, 5), moved (K,) bool), reward (thesis units), arrived, phase_time,
    outcome (None unless full) and tier."""
    suite_seed, index, tiers, actor, rng_seed, full = job
    st = suite_throw(suite_seed, index, tiers, body=training_body(index))
    policy = Policy(actor, np.zeros_like(actor), name="policy:training")
    schedule = PolicySchedule(policy, np.random.default_rng(list(rng_seed)), record=True)
    ep = Episode(st.throw, training_config(index), episode_seed(suite_seed, index), schedule)
    ep.stop_at_reward = not full
    r = ep.run()
    log = [d for d in schedule.log if decided_before_reward(ep, d[0])]
    phase_time = Counter()
    for p in r.phases:
        phase_time[p["phase"]] += p["end"] - p["start"]
    return {
        "index": index, "tier": st.tier, "reward": ep.reward(), "arrived": ep.arrival.arrived is not None,
        "t": np.array([d[0] for d in log]), "phase": np.array([d[1] for d in log], int),
        "state": np.array([d[2] for d in log], float).reshape(-1, len(STATE)),
        "moved": np.array([d[3] for d in log], bool),
        "phase_time": {p: round(v, 4) for p, v in phase_time.items()},
        "outcome": r.outcome if full else None,
    }


def run_deterministic(job: tuple) -> float:
    """Terminal reward (thesis units) of one calibration episode (a picklable job): ``job`` = (suite seed,
    suite index, tiers, actor (2, F), quantile); the deterministic rule, the episode shortened at the reward."""
    suite_seed, index, tiers, actor, quantile = job
    st = suite_throw(suite_seed, index, tiers, body=training_body(index))
    schedule = PolicySchedule(Policy(actor, np.zeros_like(actor)), quantile=quantile)
    ep = Episode(st.throw, training_config(index), episode_seed(suite_seed, index), schedule)
    ep.stop_at_reward = True
    ep.run()
    return ep.reward()


def run_validation(job: tuple) -> tuple:
    """(tier, outcome, reward) of one whole validation episode (a picklable job): ``job`` = (suite seed,
    suite index, actor (2, A) and quantile of the policy, or None and None for the fixed schedule)."""
    suite_seed, index, actor, quantile = job
    st = suite_throw(suite_seed, index)
    schedule = None if actor is None else PolicySchedule(Policy(actor, np.zeros((len(DECIDING), N_FEATURES)),
                                                                quantile=quantile))
    ep = Episode(st.throw, CatchConfig(schedule="fixed"), episode_seed(suite_seed, index), schedule)
    r = ep.run()
    return st.tier, r.outcome, ep.reward()


def validation_stats(runs: list) -> dict:
    """caught, fell, missed, declined counts and the mean reward (thesis units, the throws not declined)
    of validation runs [(tier, outcome, reward)]."""
    rewards = [r for _, _, r in runs if r is not None]
    counts = Counter(o for _, o, _ in runs)
    return {**{k: counts[k] for k in ("caught", "fell", "missed", "declined")},
            "mean_reward": round(float(np.mean(rewards)), 1) if rewards else None}


def decided_before_reward(ep: Episode, t: float) -> bool:
    """Whether a decision at ``t`` s came before the episode's terminal reward was known (the decisions an
    episode shortened by ``stop_at_reward`` makes too)."""
    if ep.arrival.arrived is not None and t > ep.arrival.arrived[0]:
        return False
    if ep.contact_time is not None and t >= ep.contact_time:
        return False
    return t < ep.plan.interception_time


def td_update(actor: np.ndarray, critic: np.ndarray, episode: dict, opts: TrainOptions, tau: float = 1.0,
              learn_actor: bool = True) -> float:
    """Actor-critic TD(lambda) over one episode's decisions, in place on ``actor`` and ``critic`` (2, F);
    the episode explored at temperature ``tau`` (pi = sigmoid(h / tau)). Returns the mean |delta|."""
    k_max = len(episode["phase"])
    if k_max == 0:
        return 0.0
    phis = [features(s) for s in episode["state"]]
    xs = [actor_features(s) for s in episode["state"]]
    phases, moved = episode["phase"], episode["moved"].astype(float)
    e_c, e_a = np.zeros_like(critic), np.zeros_like(actor)
    decay = opts.gamma * opts.lam
    deltas = []
    for k in range(k_max):
        ph, phi = phases[k], phis[k]
        v = critic[ph] @ phi
        if k + 1 < k_max:
            v_next, r = critic[phases[k + 1]] @ phis[k + 1], shaping(episode["state"], k, opts)
        else:
            v_next, r = 0.0, episode["reward"] * opts.reward_scale + shaping(episode["state"], k, opts)
        delta = r + opts.gamma * v_next - v
        e_c *= decay
        e_c[ph] += phi
        e_a *= decay
        e_a[ph] += (moved[k] - sigmoid(float(actor[ph] @ xs[k]) / tau)) * xs[k] / tau
        critic += opts.alpha_critic * delta * e_c
        if learn_actor:
            actor += opts.alpha_actor * delta * e_a
        deltas.append(abs(delta))
    return float(np.mean(deltas))


def shaping(states: np.ndarray, k: int, opts: TrainOptions) -> float:
    """Shaping reward for the transition out of decision ``k`` (scaled units; 0 unless switched on):
    gamma Phi(s_{k+1}) - Phi(s_k), Phi(s) = -potential_scale d_hand, Phi(terminal) = 0."""
    if opts.shaping == "none":
        return 0.0
    phi_now = -opts.potential_scale * states[k][2]
    phi_next = -opts.potential_scale * states[k + 1][2] if k + 1 < len(states) else 0.0
    return opts.gamma * phi_next - phi_now


class Trainer:
    """Training in steps (one batch of learning episodes per ``step()``, or a ``chunk`` of calibration or
    validation episodes: 8 per worker, the batch size with one process), so a UI can show progress and
    cancel. ``jobs`` worker processes (at most the batch size are used). Call ``close()`` when done."""

    def __init__(self, episodes: int = 600, seed: int = 0, options: TrainOptions = TrainOptions(), jobs: int = 1):
        if not (isinstance(episodes, int) and episodes >= 0):
            raise ValueError(f"episodes {episodes!r} must be a whole number, 0 or more (0: the untrained policy)")
        self.episodes, self.seed, self.options = episodes, int(seed), options
        calibrating = episodes // options.calibration_every
        indices = training_throws(episodes + calibrating, self.seed, options.tiers)
        self.indices = indices[:episodes]
        self.calibration = [(i, q) for q in options.quantiles for i in indices[episodes:]]
        self.calibration_rewards: list[float] = []
        self.n_validation = min(options.validation, episodes // 10)
        self.validation = [(kind, i) for kind in ("policy", "fixed") for i in range(self.n_validation)]
        self.validation_runs: list[tuple] = []
        start = starting_policy(options)
        self.actor, self.critic = start.actor.copy(), start.critic.copy()
        self.history: list[dict] = []
        self.jobs = max(1, min(int(jobs), options.batch))
        self.chunk = options.batch if self.jobs == 1 else 8 * self.jobs   # calibration, validation per step
        self.pool = ProcessPoolExecutor(self.jobs) if self.jobs > 1 else None
        self.started = time.perf_counter()

    @property
    def done(self) -> int:
        """Learning episodes finished so far."""
        return len(self.history)

    @property
    def calibrated(self) -> bool:
        """Whether learning and calibration are both done."""
        return self.done >= self.episodes and len(self.calibration_rewards) >= len(self.calibration)

    @property
    def finished(self) -> bool:
        """Whether learning, calibration and validation are all done."""
        return self.calibrated and len(self.validation_runs) >= len(self.validation)

    @property
    def total(self) -> int:
        """Learning, calibration and validation episodes."""
        return self.episodes + len(self.calibration) + len(self.validation)

    @property
    def completed(self) -> int:
        """Learning, calibration and validation episodes finished so far."""
        return self.done + len(self.calibration_rewards) + len(self.validation_runs)

    def step(self) -> list[dict]:
        """Run and learn from the next batch of episodes, or run the next batch of calibration, then of
        validation episodes once learning is over; returns the learning episodes' history entries ([]
        otherwise)."""
        n0 = self.done
        if self.calibrated:
            self.validate_some()
            return []
        if n0 >= self.episodes:
            self.calibrate_some()
            return []
        o = self.options
        actor = self.actor.copy()
        batch = range(n0, min(n0 + o.batch, self.episodes))
        jobs = [self.job(n, actor / self.tau(n)) for n in batch]
        results = list(self.pool.map(run_episode, jobs)) if self.pool else [run_episode(j) for j in jobs]
        entries = []
        for n, ep in enumerate(results, n0):
            td = td_update(self.actor, self.critic, ep, o, self.tau(n), learn_actor=n >= o.critic_warmup)
            entry = {"n": n, "index": ep["index"], "tier": ep["tier"], "reward": ep["reward"],
                     "arrived": ep["arrived"], "decisions": int(len(ep["phase"])), "td_error": round(td, 4),
                     "phase_time": ep["phase_time"]}
            if n % o.chart_every == 0:
                entry["actor"] = (actor / self.tau(n)).tolist()     # the weights the episode ran with
            self.history.append(entry)
            entries.append(entry)
        if not (np.all(np.isfinite(self.actor)) and np.all(np.isfinite(self.critic))):
            raise ValueError(f"the learning diverged by episode {self.done} (weights that are not finite numbers); "
                             "nothing was written: train with smaller alpha_critic, alpha_actor or lam")
        return entries

    def calibrate_some(self) -> None:
        """Run the next ``chunk`` calibration episodes with the learned weights."""
        k = len(self.calibration_rewards)
        jobs = [(self.seed, i, tuple(self.options.tiers), self.actor, q)
                for i, q in self.calibration[k:k + self.chunk]]
        run = self.pool.map(run_deterministic, jobs) if self.pool else map(run_deterministic, jobs)
        self.calibration_rewards.extend(run)

    def validate_some(self) -> None:
        """Run the next ``chunk`` validation episodes (the learned policy, then the fixed schedule)."""
        k, q = len(self.validation_runs), self.quantile()
        jobs = [(self.options.validation_seed, i, self.actor if kind == "policy" else None, q)
                for kind, i in self.validation[k:k + self.chunk]]
        run = self.pool.map(run_validation, jobs) if self.pool else map(run_validation, jobs)
        self.validation_runs.extend(run)

    def validation_table(self) -> dict:
        """The validation table (see TrainOptions.validation) once done, else {}."""
        n = self.n_validation
        if not n or len(self.validation_runs) < len(self.validation):
            return {}
        return {"throws": f"suite seed {self.options.validation_seed}, throws 0-{n - 1}, whole episodes",
                "policy": validation_stats(self.validation_runs[:n]),
                "fixed": validation_stats(self.validation_runs[n:])}

    def calibration_table(self) -> dict:
        """Mean reward (thesis units) of the calibration throws per quantile, {quantile: mean}, once done."""
        if not self.calibration or len(self.calibration_rewards) < len(self.calibration):
            return {}
        r = np.array(self.calibration_rewards).reshape(len(self.options.quantiles), -1)
        return {q: round(float(m), 2) for q, m in zip(self.options.quantiles, r.mean(axis=1))}

    def quantile(self) -> float:
        """The deterministic rule's quantile: the calibrated best (the first of equals), else the option's."""
        table = self.calibration_table()
        return max(table, key=table.get) if table else self.options.quantile

    def tau(self, n: int) -> float:
        """Exploration temperature of episode ``n``."""
        first, last = self.options.temperature
        return first + (last - first) * n / max(self.episodes - 1, 1)

    def job(self, n: int, actor: np.ndarray, full: bool = False) -> tuple:
        """The run_episode job of training episode ``n`` (0-based) with weights ``actor`` (2, F)."""
        return (self.seed, self.indices[n], tuple(self.options.tiers), actor, (self.seed, n, 1), full)

    def policy(self) -> Policy:
        """The current weights as a Policy, with a description of the training (no timings: the same seed
        gives the same file)."""
        import mujoco
        o = self.options
        meta = {"format": "catch_motion.policy", "episodes_done": self.done, "episodes": self.episodes,
                "seed": self.seed, "options": {**asdict(o), "tiers": list(o.tiers)},
                "throws": f"standard suite, suite seed {self.seed}, the first {self.done} throws the planner "
                          "does not decline",
                "decision_interval": DECISION_INTERVAL, "deciding_phases": list(DECIDING),
                "sim_core": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
                "fingerprint": fingerprint()}
        calibration = self.calibration_table()
        if calibration:
            meta["calibration"] = {"throws": f"the next {len(self.calibration) // len(o.quantiles)} throws "
                                             "of the suite seed the planner does not decline",
                                   "mean_reward": {str(q): r for q, r in calibration.items()}}
        if self.validation_table():
            meta["validation"] = self.validation_table()
        return Policy(self.actor.copy(), self.critic.copy(), meta, name="policy:trained", quantile=self.quantile())

    def close(self) -> None:
        if self.pool:
            self.pool.shutdown()
            self.pool = None


def summarise(history: list[dict], window: int = 100) -> dict:
    """Mean reward and arrival rate of the first and last ``window`` episodes, and over all."""
    def stats(es):
        return {"mean_reward": round(float(np.mean([e["reward"] for e in es])), 2),
                "arrival_rate": round(float(np.mean([e["arrived"] for e in es])), 4)} if es else {}
    return {"first": stats(history[:window]), "last": stats(history[-window:]), "all": stats(history)}


def train(episodes: int = 600, seed: int = 0, out=None, progress=None, *, jobs: int = 2,
          options: TrainOptions = TrainOptions()) -> TrainResult:
    """Train the timing policy on ``episodes`` training throws of suite seed ``seed`` and write it to ``out``
    (a .npz path; None = do not write). ``episodes=0`` writes the untrained starting policy.
    ``progress(i, n, entry)`` is called after every learning episode (its history entry) and every batch of
    calibration or validation episodes (entry None). ``jobs``: worker processes (1 or 2; the result does not depend on it)."""
    trainer = Trainer(episodes, seed, options, jobs)
    try:
        while not trainer.finished:
            entries = trainer.step()
            if progress:
                for entry in entries:
                    progress(entry["n"] + 1, trainer.total, entry)
                if not entries:
                    progress(trainer.completed, trainer.total, None)
    finally:
        trainer.close()
    wall = time.perf_counter() - trainer.started
    policy = trainer.policy()
    summary = {"episodes": episodes, "seed": seed, "jobs": trainer.jobs, "wall_seconds": round(wall, 2),
               "options": {**asdict(options), "tiers": list(options.tiers)}, **summarise(trainer.history),
               "quantile": policy.quantile,
               "calibration": {str(q): r for q, r in trainer.calibration_table().items()},
               "validation": trainer.validation_table()}
    if out is not None:
        path = policy.save(out)
        import hashlib
        summary["out"] = str(path)
        summary["sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
    return TrainResult(policy, trainer.history, summary)


def print_progress(i: int, n: int, entry: dict, _recent: list = []) -> None:   # noqa: B006 (running mean)
    """A one-line progress bar on stderr with the mean reward of the last 20 episodes (``entry`` None:
    calibrating or validating)."""
    if entry is None:
        progress_bar(i, n, "calibrating the deterministic rule, then validating")
        return
    if i == 1:
        _recent.clear()
    _recent.append(entry["reward"])
    del _recent[:-20]
    progress_bar(i, n, f"reward(last 20) {np.mean(_recent):9.1f}")
