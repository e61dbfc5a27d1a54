"""Tune controller gains by a random search over episodes, and write the best into rigs/catcher/gains.toml.

Each trial draws values for the named parameters (uniform in their ranges, log-uniform when the range
spans more than a factor of 4), runs suite throws on the training seeds and scores the trial by catch
rate minus fall rate (falls count double), the mean thesis reward breaking ties; walk trials by the share
arrived minus twice the falls (minus one more if the stance foot slips over 0.9 cm on average), the mean
time to arrive breaking ties. Seeds 1000 and up are for tuning; tests and docs use others.

    .venv/bin/python tools/tune.py --param phase_scale.hand_scale=1:6 --param reach.waist_share=0:0.5 \\
        --tier reach --trials 20 --n 30 --seed 1000 [--write]
    .venv/bin/python tools/tune.py --objective walk --param walk.step_time=0.3:0.5 ... --n 8 --seed 1000
    .venv/bin/python tools/tune.py --objective heading --param walk.turn_per_step=0.15:0.5 ... --n 12 --seed 1000

    .venv/bin/python tools/tune.py --objective hurry --param hurry.speed=0.7:1.6 ... --n 12 --seed 1000
    .venv/bin/python tools/tune.py --objective contact --tier reach --tier step --param transport.meet_lead=0.02:0.08 \\
        --param transport.meet_fraction=0.2:0.8 --n 100 --seed 1006

(``heading``: walks to random targets that also end facing a random heading within +-90 deg; ``hurry``:
the hurried walks of catchers to standing points 0.4-1.2 m aside, scored by the share that comes near,
minus twice the falls, twice the mean distance (m) they run past it beyond 15 cm, five times the mean
stance slip (m) beyond 1 cm and half the mean time (s) to come near; ``contact``: suite catches scored
like ``catch`` minus 0.005 per newton of the median peak hand-ball force, so 1 % more catches is worth
2 N more force; ``realism``: suite catches scored like ``catch`` plus a tenth of the mean over the
realism measures of the share of catches inside people's range (sim_core/realism.py,
rigs/human_ranges.toml), so 1 % more catches is worth 10 % more of them moving like a person.)

    .venv/bin/python tools/tune.py --objective realism --tier reach --param transport.time=0.3:0.9 \\
        --param transport.end=0:0.1 --height 1.55 --height 1.75 --height 1.95 --body rigs/bodies/rigify_metarig.toml \\
        --trials 12 --n 60 --seed 1010 --jobs 2

``--height H`` and ``--body FILE.toml`` (both repeatable) score every trial on bodies of those heights
(22 H^2 kg) and on those measured bodies (the gains scaled for each by the rule of sim_core/bodyspec.py)
and take the mean of their scores, so the one gains file is tuned for all of them; without either, on
the bundled body.

Re-run it after changing the character (rigs/catcher/*.xml, joints.toml). The search is seeded, so the
same command gives the same choice.
"""

from __future__ import annotations

import argparse
import copy
import json
import re
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sim_core.bodyspec import BodySpec  # noqa: E402
from sim_core.config import CatchConfig  # noqa: E402
from sim_core.evaluate import evaluate  # noqa: E402
from sim_core.walking import evaluate_hurry, evaluate_walks  # noqa: E402
from sim_core.skills import GAINS_TOML, load_gains  # noqa: E402
from sim_core.throws import TIERS  # noqa: E402


SLIP_LIMIT = 0.009    # m, mean stance-foot slip a walk trial may have (0.1 cm under the 1 cm allowed)
REALISM_WEIGHT = 0.1  # realism: score per mean share of catches inside people's range
OVERSHOOT_ALLOWED = 0.15  # m, mean distance a hurried walk may stray from its target after coming near it


def parse_param(text: str) -> tuple[str, str, float, float]:
    """'section.key=lo:hi' -> (section, key, lo, hi)."""
    try:
        name, span = text.split("=")
        section, key = name.rsplit(".", 1)
        lo, hi = (float(v) for v in span.split(":"))
    except ValueError:
        raise SystemExit(f"--param {text!r} must look like section.key=low:high")
    return section, key, lo, hi


def draw(rng: np.random.Generator, lo: float, hi: float) -> float:
    if lo > 0 and hi / lo > 4:
        return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
    return float(rng.uniform(lo, hi))


def with_values(gains: dict, values: dict) -> dict:
    out = copy.deepcopy(gains)
    for (section, key), v in values.items():
        node = out
        for part in section.split("."):
            node = node[part]
        node[key] = v
    return out


def score(summary: dict, objective: str = "catch", slip_weight: float = 0.0) -> tuple[float, float]:
    """Higher is better: (success minus twice the falls, a tie-breaker), for ``summary`` of ``objective``;
    catches also lose ``slip_weight`` per metre of mean stance-foot slip beyond 1 cm."""
    if objective == "hurry":           # hurried walks: near the target, soon, without running past it
        past = max(summary["mean_overshoot"] - OVERSHOOT_ALLOWED, 0.0)
        slip = max(summary["mean_stance_slip"] - 0.01, 0.0)
        time_near = summary["mean_time_near"] or 10.0
        return (summary["near_rate"] - 2.0 * summary["fall_rate"] - 2.0 * past - 5.0 * slip - 0.5 * time_near,
                -time_near)
    if objective in ("walk", "heading"):   # walks: the sooner at rest on the target the better
        slipping = summary["mean_stance_slip"] > SLIP_LIMIT      # under 1 cm is allowed
        return (summary["success_rate"] - 2.0 * summary["fall_rate"] - slipping,
                -(summary["mean_time_to_arrive"] or 1e9))
    rate = summary["catch_rate"] - 2.0 * summary["fall_rate"]
    rate -= slip_weight * max((summary.get("mean_stance_slip") or 0.0) - 0.01, 0.0)
    if objective == "contact":
        rate -= 0.005 * summary.get("median_peak_hand_force", 100.0)
    if objective == "realism":
        rate += REALISM_WEIGHT * human_share(summary)
    return rate, summary["mean_reward"] or -1e9


def human_share(summary: dict) -> float:
    """The mean over the realism measures of ``summary`` (an eval summary) of the share of catches inside
    people's range (0-1)."""
    shares = [v["share_in_human_range"] for v in summary["realism"].values() if isinstance(v, dict)]
    return float(np.mean(shares)) if shares else 0.0


def run_trial(objective: str, a, tiers, gains: dict, body: BodySpec = BodySpec.bundled()) -> dict:
    """The summary of one trial's evaluation on ``body`` (``gains`` written for the bundled body)."""
    if objective == "hurry":
        return evaluate_hurry(a.n, a.seed, gains=gains, jobs=a.jobs, body=body)
    if objective in ("walk", "heading"):
        return evaluate_walks(a.n, a.seed, gains=gains, with_heading=objective == "heading", jobs=a.jobs, body=body)
    # the fixed schedule: the gains and thresholds it tunes are the baseline the learned policy is measured against
    config = CatchConfig(schedule="fixed", hold=a.hold, body=body)
    return evaluate(a.n, a.seed, tiers, config, gains=gains, jobs=a.jobs)


def bodies_of(heights, files=None) -> list[BodySpec]:
    """The bodies of ``--height`` (BMI 22) and of ``--body`` files, or the bundled one alone."""
    bodies = [BodySpec.from_height(h) for h in heights or ()] + [BodySpec.from_toml(f) for f in files or ()]
    return bodies or [BodySpec.bundled()]


def write_values(path: Path, values: dict) -> None:
    """Replace ``key = number`` lines inside their [section] of the TOML text, keeping comments."""
    text = path.read_text()
    for (section, key), v in values.items():
        header = re.search(rf"^\[{re.escape(section)}\]\s*$", text, re.M)
        if not header:
            raise SystemExit(f"no [{section}] section in {path}")
        nxt = re.search(r"^\[", text[header.end():], re.M)
        end = header.end() + (nxt.start() if nxt else len(text) - header.end())
        body = text[header.end():end]
        body, n = re.subn(rf"^({re.escape(key)}\s*=\s*)[-0-9.eE+]+", lambda m: f"{m.group(1)}{v:.4g}", body,
                          count=1, flags=re.M)
        if n != 1:
            raise SystemExit(f"no numeric {key} in [{section}] of {path}")
        text = text[:header.end()] + body + text[end:]
    path.write_text(text)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--objective", choices=("catch", "contact", "realism", "walk", "heading", "hurry"), default="catch",
                   help="catch: suite throws (--tier); walk: walks to random targets 0.5-2.5 m away; "
                        "heading: the same walks ending at a random heading too; hurry: hurried walks "
                        "to a catch's standing point 0.4-1.2 m aside; contact: catch, with softer catches scoring higher; "
                        "realism: catch, with catches that move like a person's scoring higher")
    p.add_argument("--param", action="append", required=True, help="section.key=low:high (repeatable)")
    p.add_argument("--tier", action="append", choices=TIERS)
    p.add_argument("--trials", type=int, default=20)
    p.add_argument("--n", type=int, default=30, help="throws per trial")
    p.add_argument("--seed", type=int, default=1000, help="training suite seed (use 1000 and up)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes of each trial's evaluation (the same result)")
    p.add_argument("--slip-weight", type=float, default=0.0,
                   help="catch and contact: score lost per metre of mean stance-foot slip beyond 1 cm")
    p.add_argument("--hold", type=float, default=CatchConfig.hold,
                   help="s each catch episode runs on after contact: longer holds count the falls that come after a catch")
    p.add_argument("--height", action="append", type=float,
                   help="score each trial on a body this tall (m, 22 H^2 kg; repeatable; default: the bundled body)")
    p.add_argument("--body", action="append", type=Path, metavar="FILE.toml",
                   help="score each trial on this measured body too (rigs/bodies/*.toml; repeatable)")
    p.add_argument("--write", action="store_true", help=f"write the best values into {GAINS_TOML}")
    a = p.parse_args(argv)
    params = [parse_param(t) for t in a.param]
    tiers = tuple(a.tier) if a.tier else TIERS
    base = load_gains()
    rng = np.random.default_rng(a.seed)
    current = {(s, k): _get(base, s, k) for s, k, _, _ in params}
    trials = [current] + [{(s, k): draw(rng, lo, hi) for s, k, lo, hi in params} for _ in range(a.trials)]
    best = None
    bodies = bodies_of(a.height, a.body)
    for i, values in enumerate(trials):
        summaries = [run_trial(a.objective, a, tiers, with_values(base, values), body) for body in bodies]
        scores = [score(s, a.objective, a.slip_weight) for s in summaries]
        sc = tuple(float(np.mean(parts)) for parts in zip(*scores))
        summary = {**summaries[0], **{k: float(np.mean([s[k] for s in summaries])) for k in
                                      ("catch_rate", "success_rate", "near_rate", "fall_rate") if k in summaries[0]}}
        label = " ".join(f"{s}.{k}={v:.4g}" for (s, k), v in values.items())
        peak = f"peak {summary['median_peak_hand_force']:.1f} N  " if "median_peak_hand_force" in summary else ""
        if a.objective == "realism":
            peak += f"human {np.mean([human_share(s) for s in summaries]):.3f}  "
        rate = summary.get("catch_rate", summary.get("success_rate", summary.get("near_rate")))
        print(f"trial {i:3d} {'(current)' if i == 0 else '':9} success {rate:.3f} fall {summary['fall_rate']:.3f} "
              f"tie {sc[1]:9.3f}  {peak}{label}", file=sys.stderr, flush=True)
        if best is None or sc > best[0]:
            best = (sc, values, summary)
    sc, values, summary = best
    if a.write:
        write_values(GAINS_TOML, values)
    print(json.dumps({"best": {f"{s}.{k}": v for (s, k), v in values.items()}, "score": list(sc),
                      "fall_rate": summary["fall_rate"], "written": a.write}))
    return 0


def _get(gains: dict, section: str, key: str) -> float:
    node = gains
    for part in section.split("."):
        node = node[part]
    return float(node[key])


if __name__ == "__main__":
    sys.exit(main())
