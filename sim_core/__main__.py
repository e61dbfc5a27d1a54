"""``python -m sim_core catch | eval | train | policy | stand | walk | bench ... [--json]``.

Each command prints one JSON object on one line as the last line of stdout (progress goes to stderr).
Exit codes: 0 success, 1 the command ran but its result is a failure (for example a simulation that
diverged), 2 bad arguments or input (a one-line message on stderr, before any work).
"""

from __future__ import annotations

import sys
import time

import mujoco
import numpy as np

from . import __version__
from .cli_args import (ArgumentParser, UsageError, add_body_args, add_config_args, add_throw_args,
                       body_from_args, check_output_file, config_from_args, finite_number, json_line,
                       positive_number, throw_from_args, whole_number)
from .bodyspec import BodySpec
from .config import CatchConfig
from .episode import Episode, simulate
from .simulation import standing_state
from .evaluate import evaluate, print_progress
from .model import BallSpec, load_model
from .fingerprint import check as check_fingerprint, stale_message
from .policy import DEFAULT_POLICY, load_policy
from .throws import TIERS, ThrowSpec
from .walking import LONGEST, MODES, evaluate_walks, push_survey, walk_to

MAX_JOBS = 64   # worker processes of eval and walk --random


def log(msg: str) -> None:
    """Progress and notes: stderr."""
    print(msg, file=sys.stderr, flush=True)


def motion_json(r, body: BodySpec = BodySpec.bundled()) -> tuple[dict, int]:
    """The stand/walk JSON object of ``r`` (a walking.walk_to result: its outcome, the reason of a fall and
    the diagnostics) with the ``body`` (its summary) and the exit code: a simulation that diverged is a
    fall with ``diverged`` true and exit code 1."""
    out = {"outcome": r.outcome, "reason": r.reason, **r.diagnostics, "body": body.summary()}
    if out.get("diverged"):
        out["outcome"], out["fell"] = "fell", True
        return out, 1
    return out, 0


# ---- catch ----------------------------------------------------------------------------------------

def add_catch(sub) -> None:
    """``catch``: one throw, simulated."""
    c = sub.add_parser("catch", help="simulate one catch")
    add_throw_args(c)
    add_config_args(c)
    c.add_argument("--out", help="save the result as .npz")
    c.set_defaults(run=cmd_catch)


def cmd_catch(a) -> tuple[dict, int]:
    """Simulate the throw of the arguments; optionally save the result to --out."""
    throw, config = throw_from_args(a), config_from_args(a)
    out = check_output_file(a.out) if a.out else None
    r = simulate(throw, config, seed=a.seed)
    if out:
        r.save(out)
        log(f"wrote {out}")
    return {**r.summary(), "body": config.body.summary()}, 1 if r.diagnostics.get("diverged") else 0


# ---- eval -----------------------------------------------------------------------------------------

def add_eval(sub) -> None:
    """``eval``: rates over the standard throw suite."""
    e = sub.add_parser("eval", help="evaluate over the standard throw suite")
    e.add_argument("--suite", default="standard", choices=("standard",))
    e.add_argument("--n", type=whole_number(1), default=50, help="throws")
    e.add_argument("--tier", action="append", type=str.lower, choices=TIERS, help="only these tiers (repeatable)")
    add_config_args(e, fps=False, seed_help="suite seed")
    e.add_argument("--jobs", type=whole_number(1, MAX_JOBS), default=1, help="worker processes")
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    e.set_defaults(run=cmd_eval)


def cmd_eval(a) -> tuple[dict, int]:
    """Catch, fall, miss and decline rates of --n suite throws."""
    config = config_from_args(a)
    tiers = tuple(a.tier) if a.tier else TIERS
    out = evaluate(a.n, a.seed, tiers, config, jobs=a.jobs, progress=None if a.quiet else print_progress)
    out.update({"suite": a.suite, "seed": a.seed, "tiers": list(tiers), "f_max": a.f_max, "schedule": a.schedule,
                "policy": _policy_name(config), "body": config.body.summary()})
    return out, 0


def _policy_name(config: CatchConfig) -> str:
    """The name of the schedule ``config`` asks for: the policy's own name, or "fixed"."""
    return load_policy(config.policy).name if config.schedule == "policy" else "fixed"


# ---- train ----------------------------------------------------------------------------------------

def add_train(sub) -> None:
    """``train``: the timing policy."""
    t = sub.add_parser("train", help="train the timing policy (actor-critic) on training throws")
    t.add_argument("--episodes", type=whole_number(), default=600)
    t.add_argument("--seed", type=whole_number(), default=0, help="suite seed of the training throws and exploration")
    t.add_argument("--out", required=True, help="policy file to write (.npz)")
    t.add_argument("--jobs", type=whole_number(1, 2), default=2, help="worker processes, 1 or 2 (same result)")
    t.add_argument("--shaping", default="none", choices=("none", "potential"), help="reward shaping (docs/policy.md)")
    t.add_argument("--log", help="also write the learning curve (per-episode JSON) here")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(run=cmd_train)


def cmd_train(a) -> tuple[dict, int]:
    """Train the timing policy (sim_core.train) and write it to --out (and the curve to --log)."""
    out = check_output_file(a.out)
    curve = check_output_file(a.log, "--log") if a.log else None
    from .train import TrainOptions, print_progress as train_progress, train
    result = train(a.episodes, a.seed, out, progress=None if a.quiet else train_progress, jobs=a.jobs,
                   options=TrainOptions(shaping=a.shaping))
    log(f"wrote {out}")
    if curve:
        curve.write_text(json_line({"summary": result.summary, "history": result.history}) + "\n")
        log(f"wrote {curve}")
    return result.summary, 0


# ---- policy ---------------------------------------------------------------------------------------

def add_policy(sub) -> None:
    """``policy``: the timing policy file's fingerprint against this checkout."""
    p = sub.add_parser("policy", help="whether a timing policy was trained against this checkout")
    p.add_argument("--check", action="store_true", help="exit 1 when the policy is stale")
    p.add_argument("--policy", default="", help="policy file (default: the bundled rigs/policies/default.npz)")
    p.set_defaults(run=cmd_policy)


def cmd_policy(a) -> tuple[dict, int]:
    """The policy's trained and current fingerprints and the inputs that changed; with --check, exit
    code 1 (and a note saying how to retrain) when it is stale."""
    policy = load_policy(a.policy)
    path = a.policy or str(DEFAULT_POLICY)
    report = check_fingerprint(policy.meta)
    out = {"stale": report.pop("stale"), "policy": path, **report, "name": policy.name,
           "validation": policy.meta.get("validation")}
    if out["stale"]:
        log(stale_message(out, path, bundled=not a.policy))
    return out, 1 if a.check and out["stale"] else 0


# ---- stand and walk -------------------------------------------------------------------------------

def add_stand(sub) -> None:
    """``stand``: balance, optionally pushed."""
    s = sub.add_parser("stand", help="stand still (optionally pushed) and report balance")
    s.add_argument("--seconds", type=positive_number(LONGEST, "s"), default=10.0, help="s to stand")
    s.add_argument("--push", nargs=2, type=finite_number, metavar=("FX", "FY"), help="push at the torso, N, at 0.5 s")
    s.add_argument("--duration", type=positive_number(LONGEST, "s"), default=0.2, help="push duration, s")
    s.add_argument("--survey", action="store_true", help="largest push survived in four directions")
    add_body_args(s)
    s.set_defaults(run=cmd_stand)


def cmd_stand(a) -> tuple[dict, int]:
    """Stand for --seconds, optionally pushed at the torso; or survey the largest pushes survived."""
    body = body_from_args(a)
    if a.survey:
        if a.push is not None:
            raise UsageError("--survey tries its own pushes: give --survey or --push FX FY, not both")
        return {"largest_push_survived_n": push_survey(duration=a.duration, body=body), "duration": a.duration,
                "body": body.summary()}, 0
    push = None if a.push is None else (np.array([a.push[0], a.push[1], 0.0]), 0.5, a.duration)
    return motion_json(walk_to(None, push=push, max_time=a.seconds, body=body), body)


def add_walk(sub) -> None:
    """``walk``: to a point, or to random points."""
    w = sub.add_parser("walk", help="walk to a point and stand")
    w.add_argument("--to", nargs=2, type=finite_number, metavar=("X", "Y"), help="COM target, m")
    w.add_argument("--heading", type=finite_number, help="facing at the end, degrees (0 faces -Y)")
    w.add_argument("--mode", choices=sorted(MODES), default="walk",
                   help="travel mode: walk (the plain gait) or hurry (the hurried gait of a catcher on its way to "
                        "the ball, from its ready stance)")
    w.add_argument("--random", type=whole_number(1), help="evaluate N random targets 0.5-2.5 m away instead")
    w.add_argument("--with-heading", action="store_true", help="with --random: ask for random headings too")
    w.add_argument("--episodes", action="store_true", help="with --random: list every walk")
    w.add_argument("--seed", type=whole_number(), default=0, help="seed of the --random targets")
    w.add_argument("--jobs", type=whole_number(1, MAX_JOBS), default=1, help="with --random: worker processes")
    w.add_argument("--out", help="save the walk as .npz")
    add_body_args(w)
    w.set_defaults(run=cmd_walk)


def cmd_walk(a) -> tuple[dict, int]:
    """Walk to --to X Y (optionally ending at --heading), or evaluate --random N targets."""
    body = body_from_args(a)
    if a.random is not None:
        if a.to is not None or a.heading is not None or a.out:
            raise UsageError("give --to X Y (with --heading, --out) or --random N (with --with-heading), not both")
        out = evaluate_walks(a.random, a.seed, with_heading=a.with_heading, jobs=a.jobs, body=body, mode=a.mode)
        if not a.episodes:
            out.pop("episodes")
        return {**out, "body": body.summary()}, 0
    if a.to is None:
        raise UsageError("give --to X Y (metres), or --random N")
    path = check_output_file(a.out) if a.out else None
    r = walk_to(a.to, a.heading, body=body, hurry=MODES[a.mode])
    if path:
        r.save(path)
        log(f"wrote {path}")
    out, code = motion_json(r, body)
    return {"mode": a.mode, **out}, code


# ---- bench ----------------------------------------------------------------------------------------

BENCH_THROW = ThrowSpec.aimed([0.5, -6.0, 1.6], [0.3, 0.0, 1.3], 1.0)


def add_bench(sub) -> None:
    """``bench``: step cost and catch speed."""
    b = sub.add_parser("bench", help="step cost and catch speed")
    b.add_argument("--repeat", type=whole_number(1), default=5, help="runs; the figures are medians")
    b.add_argument("--eval-n", type=whole_number(), default=40,
                   help="suite throws evaluated with 1 and with 2 workers for eval_jobs2_speedup (0: skip)")
    b.set_defaults(run=cmd_bench)


def _bare_step_seconds(model, qpos: np.ndarray, qvel: np.ndarray, n: int = 2000) -> float:
    """Wall seconds of one bare ``mj_step``: the mean over ``n`` steps from the settled standing state."""
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_forward(model, data)
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, data)
    return (time.perf_counter() - t0) / n


def _bench_once(model, qpos, qvel) -> dict:
    """One bench run: the bare step s (timed before and after), the catch's wall s, simulated s and
    controlled step s, and the walking step s."""
    bare = _bare_step_seconds(model, qpos, qvel)
    t0 = time.perf_counter()
    r = Episode(BENCH_THROW, CatchConfig(), seed=0).run()
    wall = time.perf_counter() - t0
    sim = r.diagnostics["sim_seconds"]
    w = walk_to((1.0, -1.0)).diagnostics            # a 1.4 m walk, then standing
    bare = 0.5 * (bare + _bare_step_seconds(model, qpos, qvel))
    return {"bare": bare, "wall": wall, "sim": sim, "catch_step": wall / (sim / model.opt.timestep),
            "walk_step": w["wall_seconds"] / (w["sim_seconds"] / model.opt.timestep), "outcome": r.outcome}


def _eval_seconds(n: int, jobs: int) -> float:
    """Wall seconds of ``evaluate`` over ``n`` throws of suite seed 0 with ``jobs`` workers."""
    t0 = time.perf_counter()
    evaluate(n, 0, jobs=jobs)
    return time.perf_counter() - t0


def cmd_bench(a) -> tuple[dict, int]:
    """Cost of a bare MuJoCo step and of a controlled step on the same model, catch speed against the
    physics limit (bare_realtime_factor: simulated s per wall s of bare steps), and how eval scales with
    two workers (--eval-n throws with 2 workers against 1).

    The machine's load changes while the bench runs, so a bare step is timed next to each controlled
    episode and each ratio is taken against its own bare step; the figures are medians over --repeat.
    """
    ball = BallSpec()
    qpos, qvel, _ = standing_state(ball)
    model = load_model(ball)
    simulate(BENCH_THROW)                              # warm caches (settled standing state)
    runs = [_bench_once(model, qpos, qvel) for _ in range(a.repeat)]
    median = lambda f: float(np.median([f(r) for r in runs]))       # noqa: E731
    t0 = time.perf_counter()
    simulate(BENCH_THROW)
    whole = time.perf_counter() - t0
    sim = median(lambda r: r["sim"])
    speedup = _eval_seconds(a.eval_n, 1) / _eval_seconds(a.eval_n, 2) if a.eval_n else None
    return {"bare_step_us": round(median(lambda r: r["bare"]) * 1e6, 2),
            "controlled_step_us": round(median(lambda r: r["catch_step"]) * 1e6, 2),
            "step_ratio": round(median(lambda r: r["catch_step"] / r["bare"]), 3),
            "walking_step_us": round(median(lambda r: r["walk_step"]) * 1e6, 2),
            "walking_step_ratio": round(median(lambda r: r["walk_step"] / r["bare"]), 3),
            "realtime_factor": round(sim / median(lambda r: r["wall"]), 1),
            "bare_realtime_factor": round(model.opt.timestep / median(lambda r: r["bare"]), 1),
            "eval_jobs2_speedup": None if speedup is None else round(speedup, 2),
            "catch_seconds_simulated": sim, "catch_wall_seconds": round(whole, 4),
            "generate_seconds": None, "outcome": runs[-1]["outcome"]}, 0


# ---- the command line -----------------------------------------------------------------------------

COMMANDS = {"catch": add_catch, "eval": add_eval, "train": add_train, "policy": add_policy, "stand": add_stand,
            "walk": add_walk, "bench": add_bench}


def parser() -> ArgumentParser:
    """The parser of every command; its errors raise UsageError."""
    p = ArgumentParser(prog="python -m sim_core", description="Catch Motion simulation core")
    p.add_argument("--version", action="version", version=__version__)
    sub = p.add_subparsers(dest="command", metavar="command")
    for add in COMMANDS.values():
        add(sub)
    for q in sub.choices.values():
        q.add_argument("--json", action="store_true", help="print the result as one JSON line (always done)")
    return p


def main(argv=None) -> int:
    """Run one command (``argv`` without the program name); returns the exit code (0, 1 or 2)."""
    try:
        args = parser().parse_args(argv)
        if not args.command:
            raise UsageError(f"give a command: {', '.join(COMMANDS)} (--help lists them)")
        out, code = args.run(args)
    except ValueError as e:                 # UsageError, ThrowError and the checks' ValueErrors
        message = " ".join(str(e).split())
        log(f"error: {message}")
        print(json_line({"error": message}))
        return 2
    print(json_line(out))
    return code


if __name__ == "__main__":
    sys.exit(main())
