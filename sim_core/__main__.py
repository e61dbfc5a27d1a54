"""``python -m sim_core catch | eval | stand | walk | bench ... [--json]``.

Each command prints one JSON object on one line as the last line of stdout (progress goes to stderr).
Exit codes: 0 success, 1 the command ran but its result is a failure (for example an error in a file),
2 bad arguments or input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from . import __version__
from .config import CatchConfig
from .episode import Episode, simulate, standing_state
from .evaluate import evaluate, print_progress
from .model import BallSpec
from .result import jsonable
from .policy import load_policy
from .throws import TIERS, ThrowError, ThrowSpec, suite_throw
from .walking import evaluate_walks, push_survey, walk_to


def _vec3(text: list[str]) -> list[float]:
    return [float(v) for v in text]


def add_throw_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("throw (an aim, a release velocity, or a suite throw)")
    g.add_argument("--release", nargs=3, type=float, metavar=("X", "Y", "Z"), help="release point, m")
    g.add_argument("--arrival", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="where the ball should be after --flight-time, m")
    g.add_argument("--flight-time", type=float, help="s from release to arrival")
    g.add_argument("--velocity", nargs=3, type=float, metavar=("VX", "VY", "VZ"), help="release velocity, m/s")
    g.add_argument("--suite-seed", type=int, help="take throw --index of the standard suite with this seed")
    g.add_argument("--index", type=int, default=0)
    g.add_argument("--tier", choices=TIERS, help="with --suite-seed: only this tier")
    g.add_argument("--mass", type=float, default=BallSpec.mass, help="ball mass, kg")
    g.add_argument("--radius", type=float, default=BallSpec.radius, help="ball radius, m")


def throw_from_args(a: argparse.Namespace) -> ThrowSpec:
    """The ThrowSpec the arguments describe (raises ThrowError/ValueError with a readable message)."""
    ball = BallSpec(a.mass, a.radius)
    if a.suite_seed is not None:
        tiers = (a.tier,) if a.tier else TIERS
        return suite_throw(a.suite_seed, a.index, tiers, ball).throw
    if a.release is None:
        raise ThrowError("give --release with --arrival and --flight-time, or --velocity, or --suite-seed")
    if a.velocity is not None:
        return ThrowSpec(tuple(a.release), tuple(a.velocity), ball)
    if a.arrival is None or a.flight_time is None:
        raise ThrowError("--release needs --arrival and --flight-time (or --velocity)")
    return ThrowSpec.aimed(a.release, a.arrival, a.flight_time, ball)


def config_from_args(a: argparse.Namespace) -> CatchConfig:
    return CatchConfig(fps=a.fps, strategy=a.strategy, f_max=a.f_max, schedule=a.schedule, policy=a.policy)


def add_schedule_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--schedule", default=CatchConfig.schedule, choices=("fixed", "policy"),
                   help="phase timing: the learned policy or the fixed thresholds of gains.toml")
    p.add_argument("--policy", default="", metavar="PATH",
                   help="policy .npz for --schedule policy (default: rigs/policies/default.npz)")


def check_schedule(config: CatchConfig) -> str:
    """The name of the schedule ``config`` asks for; a bad policy file raises ValueError naming it."""
    return load_policy(config.policy).name if config.schedule == "policy" else "fixed"


def add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--strategy", default="auto", choices=("auto", "left", "right", "both"))
    p.add_argument("--fps", type=float, default=30.0, help="output frame rate")
    p.add_argument("--f-max", type=float, default=CatchConfig.f_max, help="N, hand force limit of the give")
    add_schedule_args(p)


def cmd_catch(a) -> tuple[dict, int]:
    throw, config = throw_from_args(a), config_from_args(a)
    r = simulate(throw, config, seed=a.seed)
    if a.out:
        r.save(a.out)
        print(f"wrote {a.out}", file=sys.stderr)
    return r.summary(), 0


def cmd_eval(a) -> tuple[dict, int]:
    if a.suite != "standard":
        raise ValueError(f"unknown suite {a.suite!r}; the only suite is 'standard'")
    if a.n < 1:
        raise ValueError("--n must be at least 1")
    tiers = tuple(a.tier) if a.tier else TIERS
    config = CatchConfig(strategy=a.strategy, f_max=a.f_max, schedule=a.schedule, policy=a.policy)
    name = check_schedule(config)
    out = evaluate(a.n, a.seed, tiers, config, jobs=a.jobs, progress=None if a.quiet else print_progress)
    out.update({"suite": a.suite, "seed": a.seed, "tiers": list(tiers), "f_max": a.f_max, "schedule": a.schedule,
                "policy": name})
    return out, 0


def cmd_train(a) -> tuple[dict, int]:
    """Train the timing policy (sim_core.train) and write it; progress on stderr."""
    from .train import TrainOptions, print_progress as train_progress, train
    if a.jobs not in (1, 2):
        raise ValueError(f"--jobs {a.jobs} must be 1 or 2 (the result does not depend on it)")
    result = train(a.episodes, a.seed, a.out, progress=None if a.quiet else train_progress, jobs=a.jobs,
                   options=TrainOptions(shaping=a.shaping))
    print(f"wrote {a.out}", file=sys.stderr)
    if a.log:
        with open(a.log, "w") as f:
            json.dump({"summary": result.summary, "history": result.history}, f)
        print(f"wrote {a.log}", file=sys.stderr)
    return result.summary, 0


def cmd_stand(a) -> tuple[dict, int]:
    """Stand for --seconds, optionally pushed at the torso; or survey the largest pushes survived."""
    if a.survey:
        return {"largest_push_survived_n": push_survey(duration=a.duration), "duration": a.duration}, 0
    push = None
    if a.push is not None:
        if not a.duration > 0:
            raise ValueError("--duration must be above 0 s")
        push = (np.array([a.push[0], a.push[1], 0.0]), 0.5, a.duration)
    r = walk_to(None, push=push, max_time=a.seconds)
    return {"outcome": r.outcome, **r.diagnostics}, 0


def cmd_walk(a) -> tuple[dict, int]:
    """Walk to --to X Y (optionally ending at --heading), or evaluate --random N targets."""
    if a.random:
        out = evaluate_walks(a.random, a.seed, with_heading=a.with_heading)
        if not a.episodes:
            out.pop("episodes")
        return out, 0
    if a.to is None:
        raise ValueError("give --to X Y (metres), or --random N")
    r = walk_to(a.to, a.heading)
    if a.out:
        r.save(a.out)
    return {"outcome": r.outcome, **r.diagnostics}, 0


def _bare_step_seconds(model, qpos: np.ndarray, qvel: np.ndarray, n: int = 2000) -> float:
    """Wall seconds of one bare ``mj_step``: the mean over ``n`` steps from the settled standing state."""
    import mujoco
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_forward(model, data)
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, data)
    return (time.perf_counter() - t0) / n


def cmd_bench(a) -> tuple[dict, int]:
    """Cost of a bare MuJoCo step and of a controlled step on the same model, and catch speed.

    The machine's load changes while the bench runs, so a bare step is timed next to each controlled
    episode and each ratio is taken against its own bare step; the figures are medians over --repeat.
    """
    from .model import load_model
    ball = BallSpec()
    qpos, qvel, _ = standing_state(ball)
    model = load_model(ball)
    throw = ThrowSpec.aimed([0.5, -6.0, 1.6], [0.3, 0.0, 1.3], 1.0)
    simulate(throw)                                   # warm caches (settled standing state)
    bares, catches, walks = [], [], []
    for _ in range(a.repeat):
        bare = _bare_step_seconds(model, qpos, qvel)
        ep = Episode(throw, CatchConfig(), seed=0)
        t0 = time.perf_counter()
        r = ep.run()
        wall = time.perf_counter() - t0
        sim = r.diagnostics["sim_seconds"]
        w = walk_to((1.0, -1.0)).diagnostics            # a 1.4 m walk, then standing
        bare = 0.5 * (bare + _bare_step_seconds(model, qpos, qvel))
        bares.append(bare)
        catches.append((wall, sim, wall / (sim / model.opt.timestep)))
        walks.append(w["wall_seconds"] / (w["sim_seconds"] / model.opt.timestep))
    bare = float(np.median(bares))
    controlled = float(np.median([c[2] for c in catches]))
    walking = float(np.median(walks))
    wall, sim = float(np.median([c[0] for c in catches])), float(np.median([c[1] for c in catches]))
    t0 = time.perf_counter()
    simulate(throw)
    whole = time.perf_counter() - t0
    return {"bare_step_us": round(bare * 1e6, 2), "controlled_step_us": round(controlled * 1e6, 2),
            "step_ratio": round(float(np.median([c[2] / b for c, b in zip(catches, bares)])), 3),
            "walking_step_us": round(walking * 1e6, 2),
            "walking_step_ratio": round(float(np.median([w / b for w, b in zip(walks, bares)])), 3),
            "realtime_factor": round(sim / wall, 1),
            "catch_seconds_simulated": sim, "catch_wall_seconds": round(whole, 4),
            "generate_seconds": None, "outcome": r.outcome}, 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m sim_core", description="Catch Motion simulation core")
    p.add_argument("--version", action="version", version=__version__)
    sub = p.add_subparsers(dest="command", required=True)

    c = sub.add_parser("catch", help="simulate one catch")
    add_throw_args(c)
    add_config_args(c)
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--out", help="save the result as .npz")
    c.set_defaults(run=cmd_catch)

    e = sub.add_parser("eval", help="evaluate over the standard throw suite")
    e.add_argument("--suite", default="standard")
    e.add_argument("--n", type=int, default=50)
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--tier", action="append", choices=TIERS, help="only these tiers (repeatable)")
    e.add_argument("--strategy", default="auto", choices=("auto", "left", "right", "both"))
    e.add_argument("--f-max", type=float, default=CatchConfig.f_max, help="N, hand force limit of the give")
    e.add_argument("--jobs", type=int, default=1, help="worker processes")
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    add_schedule_args(e)
    e.set_defaults(run=cmd_eval)

    t = sub.add_parser("train", help="train the timing policy (actor-critic) on training throws")
    t.add_argument("--episodes", type=int, default=600)
    t.add_argument("--seed", type=int, default=0, help="suite seed of the training throws and exploration")
    t.add_argument("--out", required=True, help="policy file to write (.npz)")
    t.add_argument("--jobs", type=int, default=2, help="worker processes, 1 or 2")
    t.add_argument("--shaping", default="none", choices=("none", "potential"), help="reward shaping (docs/policy.md)")
    t.add_argument("--log", help="also write the learning curve (per-episode JSON) here")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(run=cmd_train)

    s = sub.add_parser("stand", help="stand still (optionally pushed) and report balance")
    s.add_argument("--seconds", type=float, default=10.0)
    s.add_argument("--push", nargs=2, type=float, metavar=("FX", "FY"), help="push at the torso, N, at 0.5 s")
    s.add_argument("--duration", type=float, default=0.2, help="push duration, s")
    s.add_argument("--survey", action="store_true", help="largest push survived in four directions")
    s.set_defaults(run=cmd_stand)

    w = sub.add_parser("walk", help="walk to a point and stand")
    w.add_argument("--to", nargs=2, type=float, metavar=("X", "Y"), help="COM target, m")
    w.add_argument("--heading", type=float, help="facing at the end, degrees (0 faces -Y)")
    w.add_argument("--random", type=int, help="evaluate N random targets 0.5-2.5 m away instead")
    w.add_argument("--with-heading", action="store_true", help="with --random: ask for random headings too")
    w.add_argument("--episodes", action="store_true", help="with --random: list every walk")
    w.add_argument("--seed", type=int, default=0)
    w.add_argument("--out", help="save the walk as .npz")
    w.set_defaults(run=cmd_walk)

    b = sub.add_parser("bench", help="step cost and catch speed")
    b.add_argument("--repeat", type=int, default=5)
    b.set_defaults(run=cmd_bench)

    for q in (c, e, t, s, w, b):
        q.add_argument("--json", action="store_true", help="print the result as one JSON line (always done)")
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        out, code = args.run(args)
    except (ThrowError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        print(json.dumps({"error": str(e)}))
        return 2
    print(json.dumps(out, default=jsonable))
    return code


if __name__ == "__main__":
    sys.exit(main())
