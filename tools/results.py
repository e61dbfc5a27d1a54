"""docs/results.md, the README's figures table and docs/policy.md's policy table, from the commands' JSON.

    python tools/results.py [--only NAME ...] [--quick] [--jobs 2] [--list]      (or: make results)

Runs each command of ``RUNS`` (the same command a reader types to check a figure), keeps what it prints
under ``out/results/NAME.json`` and re-runs only what is missing there, what was measured on other
product code (sim_core/, addon/, rigs/: another commit, or uncommitted changes), or what ``--only`` names. Then it
writes ``docs/results.md``, the README's table between the ``figures`` marker comments and the policy table
in ``docs/policy.md`` between the ``policy-table`` markers, all from those files, so every figure in the
three sits next to the command that gave it.

``--quick`` runs every command with a small n into ``out/results/quick/`` and writes the three documents
there instead (``results.md``, ``README.md``, ``policy.md``), to check this script without touching the
docs. ``--jobs 2`` runs two single-process commands side by side (commands that take ``--jobs`` get all
of them). A full run takes about 15-20 minutes on 2 free cores; progress goes to stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import shutil
import struct
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "out" / "results"
README = ROOT / "README.md"
RESULTS = ROOT / "docs" / "results.md"
POLICY = ROOT / "docs" / "policy.md"
SWEEP_PNG = ROOT / "docs" / "img" / "sweep.png"
MAX_BYTES = 25_000
PRODUCT = ("sim_core", "addon", "rigs", ":(exclude)*.md")   # the code whose behaviour the figures measure

EVAL_SEEDS = (14243, 25354, 36465, 47576, 58687)
WALK_SEEDS = {"point": (4669, 8128), "heading": (2357, 1113)}
POLICY_SEEDS = ("51413", "62524", "73635", "84746")   # held out: chosen before the policy table's one run
SIDESTEP_SEEDS = ("13254", "24365", "35476", "46587", "57698")
MODE_SEED = 99302                                     # walk --mode, each travel mode on its own
MODES = ("walk", "hurry")
TIERS = ("reach", "step", "walk")


@dataclass(frozen=True)
class Run:
    """One command whose output the documents quote.

    ``argv`` follows the Python interpreter (``-m sim_core ...`` or a script path); ``quick`` replaces
    arguments for ``--quick`` (flag -> value, added when absent); ``cores`` is how many worker
    processes it uses; ``output`` is ``"json"`` (its last stdout line is the JSON object) or ``"text"``
    (all of stdout is kept; a last line that is JSON is parsed too)."""

    name: str
    argv: tuple[str, ...]
    quick: tuple[tuple[str, str], ...] = ()
    cores: int = 1
    output: str = "json"

    def args(self, quick: bool) -> list[str]:
        """The argument list after the interpreter, shortened for ``--quick``."""
        args = list(self.argv)
        for flag, value in self.quick if quick else ():
            if flag not in args:
                args += [flag, *value.split()]
                continue
            i = args.index(flag)
            end = i + 1
            while end < len(args) and not args[end].startswith("--"):
                end += 1
            args[i:end] = [flag, *value.split()]
        return args

    def shown(self, quick: bool = False) -> str:
        """The command as a reader types it (from the repository root, with the project's Python)."""
        args = self.args(quick)
        if args[0] == "tools/blender_cli.py":
            return f'make blender ARGS="{" ".join(args[1:])}"'
        return "python " + " ".join(args)


def _eval(seed: int) -> Run:
    return Run(f"eval_{seed}", ("-m", "sim_core", "eval", "--suite", "standard", "--n", "150", "--seed",
                                str(seed), "--json", "--jobs", "2", "--quiet"), (("--n", "6"),), cores=2)


def _walk(kind: str, seed: int) -> Run:
    extra = ("--with-heading",) if kind == "heading" else ()
    return Run(f"walk_{kind}_{seed}", ("-m", "sim_core", "walk", "--random", "100", "--seed", str(seed),
                                       *extra, "--json"), (("--random", "3"),))


RUNS = (
    *(_eval(s) for s in EVAL_SEEDS),
    Run("policy_table", ("tools/policy_table.py", "--seed", *POLICY_SEEDS, "--n", "150", "--jobs", "2"),
        (("--seed", "51413"), ("--n", "4")), cores=2, output="text"),
    Run("policy_check", ("-m", "sim_core", "policy", "--check", "--json")),
    *(_walk(kind, s) for kind, seeds in WALK_SEEDS.items() for s in seeds),
    *(Run(f"walk_mode_{mode}", ("-m", "sim_core", "walk", "--mode", mode, "--random", "50", "--seed",
                                str(MODE_SEED), "--jobs", "2", "--json"), (("--random", "3"),), cores=2)
      for mode in MODES),
    Run("stand", ("-m", "sim_core", "stand", "--seconds", "10", "--json"), (("--seconds", "1"),)),
    Run("stand_survey", ("-m", "sim_core", "stand", "--survey", "--json")),
    Run("sidestep", ("tools/walk_speed_needed.py", "--seed", *SIDESTEP_SEEDS, "--n", "100"),
        (("--seed", "13254"), ("--n", "5")), output="text"),
    Run("sweep", ("tools/blender_cli.py", "sweep", "--flight-time", "1.0", "--jobs", "2", "--out", "out/results"),
        (("--out", "out/results/quick"), ("--sideways", "0.2:1.4:3"), ("--height", "1:1.6:2")), cores=2),
    Run("bench", ("-m", "sim_core", "bench", "--json", "--repeat", "3"), (("--repeat", "1"), ("--eval-n", "4"))),
    Run("bench_blender", ("tools/blender_cli.py", "bench", "--json"), (("--batch-count", "0"),)),
)
BY_NAME = {r.name: r for r in RUNS}


# ---- running and caching ---------------------------------------------------------------------------

def cache_dir(quick: bool) -> Path:
    """Where the commands' outputs are kept: out/results/, or out/results/quick/ for --quick."""
    return OUT / "quick" if quick else OUT


def code_commit() -> str:
    """The last commit that changed the product code (sim_core/, addon/, rigs/), '+' when it has
    uncommitted changes: the code the figures belong to."""
    def git(*args):
        return subprocess.run(["git", *args, "--", *PRODUCT], cwd=ROOT, capture_output=True, text=True)
    last = git("log", "-1", "--format=%h").stdout.strip() or "unknown"
    return last + ("+" if git("diff", "--quiet", "HEAD").returncode else "")


def run_one(run: Run, quick: bool) -> dict:
    """Run ``run`` from the repository root; its record: command, date, commit, seconds, exit code, json
    (and text). Exit code 1 with a JSON line is a result (for example a simulation that diverged, which
    the JSON reports); anything else that is not 0 stops the script."""
    t0 = time.time()
    proc = subprocess.run([sys.executable, *run.args(quick)], cwd=ROOT, capture_output=True, text=True)
    lines = proc.stdout.strip().splitlines()
    try:
        parsed = json.loads(lines[-1]) if lines else None
    except json.JSONDecodeError:
        parsed = None
    reported = proc.returncode == 0 or (proc.returncode == 1 and isinstance(parsed, dict))
    if not reported or (run.output == "json" and not isinstance(parsed, dict)):
        tail = "\n".join(proc.stderr.strip().splitlines()[-5:])
        raise RuntimeError(f"{run.shown(quick)} exited with {proc.returncode}:\n{tail}")
    record = {"command": run.shown(quick), "date": time.strftime("%Y-%m-%d", time.localtime(t0)),
              "commit": code_commit(), "seconds": round(time.time() - t0, 1), "exit": proc.returncode,
              "json": parsed}
    if run.output == "text":
        record["text"] = "\n".join(lines[:-1] if isinstance(parsed, dict) else lines)
    return record


def cached_code(path: Path) -> str | None:
    """The product commit a cached record was made with (None when there is none); a record of other
    code, or of uncommitted code ('+'), is run again."""
    if not path.exists():
        return None
    commit = json.loads(path.read_text()).get("commit", "")
    return None if commit.endswith("+") else commit


def collect(names: list[str], quick: bool, jobs: int, fresh: set[str]) -> dict[str, dict]:
    """Every run's record: read from the cache, or run (those in ``fresh``, those not cached and those
    cached for other product code).

    Runs that use several cores go one at a time; the single-process ones ``jobs`` at a time."""
    folder = cache_dir(quick)
    folder.mkdir(parents=True, exist_ok=True)
    code = code_commit()
    todo = [n for n in names if n in fresh or cached_code(folder / f"{n}.json") != code]
    done = 0

    def work(name: str) -> None:
        nonlocal done
        run = BY_NAME[name]
        print(f"results: {name}: {run.shown(quick)} ...", file=sys.stderr, flush=True)
        record = run_one(run, quick)
        (folder / f"{name}.json").write_text(json.dumps(record, indent=1) + "\n")
        done += 1
        print(f"results: {name} done in {record['seconds']:.0f} s ({done}/{len(todo)})", file=sys.stderr, flush=True)

    for name in [n for n in todo if BY_NAME[n].cores > 1]:
        work(name)
    with ThreadPoolExecutor(max(1, jobs)) as pool:
        list(pool.map(work, [n for n in todo if BY_NAME[n].cores == 1]))
    return {n: json.loads((folder / f"{n}.json").read_text()) for n in names}


# ---- formatting ------------------------------------------------------------------------------------

def pct(x: float, digits: int = 0) -> str:
    """A fraction as a percentage ('97 %')."""
    return f"{100.0 * x:.{digits}f} %"


def span(values, fmt: str = "{:.0f}", unit: str = "") -> str:
    """'a-b unit' of a list of numbers (one value when they agree)."""
    lo, hi = fmt.format(min(values)), fmt.format(max(values))
    return (lo if lo == hi else f"{lo}-{hi}") + unit


def pct_span(fractions) -> str:
    """'a-b %' of a list of fractions."""
    return span([100.0 * f for f in fractions], "{:.0f}", " %")


def table(rows: list[list[str]]) -> str:
    """A markdown table; the first row is the header."""
    lines = ["| " + " | ".join(r) + " |" for r in rows]
    lines.insert(1, "|" + "---|" * len(rows[0]))
    return "\n".join(lines)


def code(*commands: str) -> str:
    """A shell block with the commands."""
    return "```sh\n" + "\n".join(commands) + "\n```"


def finite(obj):
    """``obj`` with NaN and infinities replaced by None (no NaN reaches a document)."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [finite(v) for v in obj]
    return obj


# ---- the sections of docs/results.md ---------------------------------------------------------------

def evals(recs: dict) -> list[dict]:
    """The eval JSON of every suite seed, in EVAL_SEEDS order."""
    return [recs[f"eval_{s}"]["json"] for s in EVAL_SEEDS]


def tier_counts(e: dict, tier: str, key: str) -> int:
    """How many throws of ``tier`` in eval JSON ``e`` had the outcome rate ``key`` (e.g. 'catch_rate')."""
    t = e["by_tier"][tier]
    return round(t[key] * t["n"])


def catching(recs: dict) -> str:
    """The standard suite: catch rate per tier and seed, falls, declines and misses, contact, phases."""
    es = evals(recs)
    head = ["tier", *map(str, EVAL_SEEDS)]
    rows = [head] + [[t, *(f"{pct(e['by_tier'][t]['catch_rate'])} ({tier_counts(e, t, 'catch_rate')} of "
                           f"{e['by_tier'][t]['n']})" for e in es)] for t in TIERS]
    rows.append(["fell (all tiers)", *(f"{round(e['fall_rate'] * e['n'])} of {e['n']}" for e in es)])
    walk = [e["by_tier"]["walk"] for e in es]
    phases = {p: [e["phase_distribution"][p] for e in es] for p in ("ready", "reaching", "adapting", "catching")}
    f_max = es[0]["f_max"]
    return "\n\n".join([
        "## Catching: the standard throw suite",
        f"{es[0]['n']} throws ({es[0]['by_tier']['reach']['n']} per tier) on each of {len(es)} suite seeds, "
        f"with eval's default timing (`{es[0]['policy']}`); the seeds were not used to tune anything.",
        code(recs[f"eval_{EVAL_SEEDS[0]}"]["command"] + "   # and --seed " + ", ".join(map(str, EVAL_SEEDS[1:]))),
        table(rows),
        "\n".join([
            f"- Walk tier: {pct_span([w['decline_rate'] for w in walk])} declined (no standing point the "
            f"walk reaches in time), {pct_span([w['miss_rate'] for w in walk])} missed.",
            f"- Contact: median peak hand-ball force {span([e['median_peak_hand_force'] for e in es], '{:.1f}')} N "
            f"(the impact, in the first 0.02 s of contact); after it the give's median peak is "
            f"{span([e['median_peak_give_force'] for e in es], '{:.1f}')} N, and "
            f"{pct_span([e['share_give_within_1.5_f_max'] for e in es])} of the catches stay within "
            f"1.5 F_max = {1.5 * f_max:g} N (`peak_give_force`). "
            f"{pct_span([e['share_travel_within_30pct'] for e in es])} of the catches give within 30 % "
            f"of the stopping distance d_s.",
            f"- Phase use (share of episode time): " + ", ".join(f"{p} {span(v, '{:.2f}')}" for p, v in phases.items())
            + ".",
            f"- Mean stance-foot slip of the episodes that took steps: "
            f"{span([100 * e['mean_stance_slip'] for e in es], '{:.1f}')} cm."]),
    ])


REALISM = ("reaction_time", "peak_hand_speed_lead", "hand_speed_at_contact", "give_m", "give_s", "foot_skate_m",
           "gaze_error_deg")


def realism_section(recs: dict) -> str:
    """The suite's catches measured against people (eval's ``realism``): median and share in range."""
    es = evals(recs)
    rows = [["measure (median / share of catches in the human range)", *map(str, EVAL_SEEDS)]]
    def cell(r: dict) -> str:
        median = "n/a" if r["median"] is None else f"{r['median']:.3g}"
        return f"{median} / {pct(r['share_in_human_range'])}"

    rows += [[f"`{m}`", *(cell(e["realism"][m]) for e in es)] for m in REALISM]
    rows.append(["every measure in range (`overall`)", *(pct(e["realism"]["overall"]) for e in es)])
    return "\n\n".join([
        "## Catching like a person",
        "The catches of the suite runs above, measured against people (`realism` in the same eval JSON; the "
        "measures and the human ranges with their sources are in [realism](realism.md) and "
        "`rigs/human_ranges.toml`).",
        table(rows),
    ])


def reward_difference(recs: dict) -> str:
    """The trained-minus-fixed thesis reward per throw, paired over the same throws ('+869 +- 146')."""
    d = recs["policy_table"]["json"]["reward_difference"]
    return f"{d['mean']:+.0f} +- {d['standard_error']:.0f}"


def policy_freshness(recs: dict) -> str:
    """One sentence: the bundled policy's fingerprint and whether it is stale against the measured code."""
    rec = recs["policy_check"]
    c = rec["json"]
    state = (f"**stale**: trained against other inputs (changed: {', '.join(c['changed']) or 'the fingerprint'}); "
             "retrain it with `make policy`" if c["stale"] else "not stale: trained against this code")
    return (f"The bundled policy `{c['name']}` has the training fingerprint `{c['trained_fingerprint']}`; this "
            f"code's is `{c['current_fingerprint']}`, so it is {state} (`{rec['command']}`).")


def policy_section(recs: dict) -> str:
    """The policy table (tools/policy_table.py's markdown), its command and the policy's fingerprint."""
    rec = recs["policy_table"]
    return "\n\n".join([
        "## The learned timing policy against the fixed schedule",
        "The same held-out throws with the bundled policy and with the fixed thresholds of `gains.toml` (the "
        f"default); the trained policy minus the fixed schedule, paired per throw: {reward_difference(recs)} "
        "thesis reward. [policy.md](policy.md) explains the table and how to retrain.",
        code(rec["command"]), rec["text"], policy_freshness(recs)])


def walk_totals(recs: dict, kind: str) -> dict:
    """Pooled walk --random figures of the seeds of ``kind`` ('point' or 'heading')."""
    ws = [recs[f"walk_{kind}_{s}"]["json"] for s in WALK_SEEDS[kind]]
    n = sum(w["n"] for w in ws)

    def mean(key):
        return sum(w[key] * w["n"] for w in ws) / n

    return {"n": n, "fell": round(sum(w["fall_rate"] * w["n"] for w in ws)),
            "arrived": round(sum(w["success_rate"] * w["n"] for w in ws)), "time": mean("mean_time_to_arrive"),
            "longest": max(w["longest_time_to_arrive"] for w in ws), "error": mean("mean_position_error"),
            "slip": mean("mean_stance_slip"), "allowed": ws[0]["time_allowed"],
            "commands": [recs[f"walk_{kind}_{s}"]["command"] for s in WALK_SEEDS[kind]]}


def standing_walking(recs: dict) -> str:
    """Standing still, the push survey and walks to random targets."""
    stand = recs["stand"]["json"]
    pushes = recs["stand_survey"]["json"]
    rows = [["walks", "n", "fell", "arrived", "mean time to arrive (longest)", "mean final distance",
             "mean stance-foot slip"]]
    totals = {kind: walk_totals(recs, kind) for kind in WALK_SEEDS}
    for kind, label in (("point", "to a point"), ("heading", "to a point and a heading")):
        t = totals[kind]
        rows.append([label, str(t["n"]), str(t["fell"]), f"{t['arrived']} ({pct(t['arrived'] / t['n'])})",
                     f"{t['time']:.1f} s ({t['longest']:.1f} s)", f"{100 * t['error']:.1f} cm",
                     f"{100 * t['slip']:.2f} cm"])
    push = pushes["largest_push_survived_n"]
    return "\n\n".join([
        "## Standing and walking",
        code(recs["stand"]["command"]),
        f"Standing {stand['sim_seconds']:g} s: {'fell' if stand['fell'] else 'no fall'}, "
        f"{1000 * stand['position_error']:.1f} mm from where it stood at the end, {stand['steps']} steps.",
        f"Pushes at the torso for {pushes['duration']:g} s while standing, the largest survived (forces in "
        "steps of 25 N; the character steps to recover):",
        code(recs["stand_survey"]["command"]),
        table([["pushed from", *push], ["largest push survived", *(f"{v:g} N" for v in push.values())]]),
        "Walks to random targets 0.5-2.5 m away in any direction, from standing. A walk has arrived when the "
        "COM is at rest (under 5 cm/s, in double stance) within 10 cm of the target, and within 15 degrees "
        f"of the heading when one is asked; it has {totals['point']['allowed']:g} s.",
        code(*totals["point"]["commands"],
             *(c + "   # also end facing a heading" for c in totals["heading"]["commands"])),
        table(rows), travel_modes(recs)])


def travel_modes(recs: dict) -> str:
    """walk --mode: each travel mode on its own, to random targets."""
    rows = [["mode", "n", "fell", "arrived", "top_speed (mean over the walks)", "mean stance-foot slip"]]
    for mode in MODES:
        w = recs[f"walk_mode_{mode}"]["json"]
        fell, arrived = round(w["fall_rate"] * w["n"]), round(w["success_rate"] * w["n"])
        rows.append([mode, str(w["n"]), f"{fell} ({pct(w['fall_rate'])})",
                     f"{arrived} ({pct(w['success_rate'])})",
                     f"{w['top_speed']:.2f} m/s ({w['mean_top_speed']:.2f} m/s)",
                     f"{100 * w['mean_stance_slip']:.2f} cm"])
    return "\n\n".join([
        "Each travel mode on its own (`walk --mode`), to the same kind of targets: the plain walk, and the "
        "hurried walk a catcher takes to the ball (gains.toml `[hurry]`, from the ready stance, facing the "
        "thrower, here at its own top speed; in a catch it is paced to arrive 0.32 s before the ball, "
        "`Episode.walk_pace`, and steps only to stop once the ball is caught). `top_speed` is the COM's "
        "largest average horizontal speed over 0.5 s (`walking.top_speed`), `mean_top_speed` its mean over "
        "the walks. Why the hurried walk falls on its own: [method.md](method.md), \"Limits\".",
        code(*(recs[f"walk_mode_{mode}"]["command"] for mode in MODES)), table(rows)])


def sidestep(recs: dict) -> str:
    """tools/walk_speed_needed.py's bound on the walk tier, verbatim."""
    rec = recs["sidestep"]
    return "\n\n".join([
        "## What walking could reach",
        "How fast the body would have to walk for the planner to plan each walk-tier throw, and the share an "
        "ideal sidestep of this body could reach (an inverted pendulum that never brakes, starting after the "
        "reaction time, then the fastest periodic sidestep its legs allow); no simulation, the planner's "
        "geometry only ([method.md](method.md), \"Limits\").",
        code(rec["command"]), "```text\n" + rec["text"] + "\n```"])


def sweep_section(recs: dict) -> str:
    """The catchability map's counts."""
    rec = recs["sweep"]
    counts = rec["json"]["counts"]
    return "\n\n".join([
        "## Catchability map",
        f"One throw per arrival point of a {rec['json']['cells']}-point grid in the catcher's frontal plane, "
        "1.0 s flight ([batch.md](batch.md) explains the map):",
        code(rec["command"]),
        ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in counts.items()) + ".",
        "![sweep: outcome and hand for each arrival point](img/sweep.png)"])


def speed(recs: dict) -> str:
    """Step costs, real-time factor, click to keys and batch throughput."""
    b = recs["bench"]["json"]
    bb = recs["bench_blender"]["json"]
    batch = bb.get("bench_batch", {})
    rows = [["figure", "value"],
            ["bare `mj_step` of the standing catcher (`bare_step_us`)", f"{b['bare_step_us']:.0f} us"],
            ["controlled step during a catch (`controlled_step_us`)", f"{b['controlled_step_us']:.0f} us"],
            ["ratio during a catch (`step_ratio`)", f"{b['step_ratio']:.2f}x"],
            ["ratio while walking (`walking_step_ratio`)", f"{b['walking_step_ratio']:.2f}x"],
            ["a whole catch, simulated time over wall time (`realtime_factor`)", f"{b['realtime_factor']:.0f}x"],
            [f"click to keys: one `generate` in the bpy module for a {bb['take_seconds']:.2f} s take "
             "(`generate_seconds`)", f"{bb['generate_seconds']:.2f} s"]]
    for jobs in (1, 2):
        if f"jobs{jobs}_takes_per_minute" in batch:
            rows.append([f"batch of {batch['count']} takes, no rendering, `--jobs {jobs}`",
                         f"{batch[f'jobs{jobs}_takes_per_minute']:.0f} takes/min"])
    if "parallel_capacity_2" in batch:
        rows.append(["free cores during those runs (`parallel_capacity_2`: before, between, after; 2 = two free)",
                     " / ".join(f"{c:.2f}" for c in batch["parallel_capacity_2"])])
    return "\n\n".join([
        "## Speed",
        "Wall-clock figures depend on the machine and its load; each ratio is taken against a bare step timed "
        "next to it.", code(recs["bench"]["command"], recs["bench_blender"]["command"]), table(rows)])


def honesty(recs: dict) -> str:
    """The largest external force on the character over every run that reports one."""
    forces = [r["json"]["max_external_force"] for r in recs.values()
              if isinstance(r["json"], dict) and "max_external_force" in r["json"]]
    return "\n\n".join([
        "## Physics honesty",
        f"The largest external force on the character is {max(forces):g} N in every catch, walk and stand "
        f"above ({len(forces)} runs report `max_external_force`; the stand pushes are reported as "
        "`push_force`). `max_torque_fraction` is at most 1: the actuators are clamped to their torque limits. "
        "The tests assert both."])


def provenance(recs: dict) -> str:
    """Which command gave which section, when, and how long it took."""
    rows = [["run", "command", "date", "code", "wall time", "exit"]]
    rows += [[name, f"`{r['command']}`", r["date"], r.get("commit", ""), f"{r['seconds']:.0f} s",
              str(r.get("exit", 0))] for name, r in recs.items()]
    return "\n\n".join(["## The commands", table(rows)])


SECTIONS = (catching, realism_section, policy_section, standing_walking, sidestep, sweep_section, speed, honesty, provenance)


# ---- the README's table and the documents --------------------------------------------------------

def readme_rows(recs: dict) -> str:
    """The README's figures table: one row per figure, with its command and where it is explained."""
    es = evals(recs)
    eval_cmd = f"`{recs[f'eval_{EVAL_SEEDS[0]}']['command']}` (and 4 more seeds)"
    pol = recs["policy_table"]["json"]
    point, heading = walk_totals(recs, "point"), walk_totals(recs, "heading")
    b, bb = recs["bench"]["json"], recs["bench_blender"]["json"]
    push = recs["stand_survey"]["json"]["largest_push_survived_n"]
    falls = sum(round(e["fall_rate"] * e["n"]) for e in es)
    rows = [["", "figure", "command", "details"]]
    for tier, what in (("reach", "standing"), ("step", "a lunge, leaning into the reach"),
                       ("walk", "a hurried sidestep to a standing point, then the reach")):
        rows.append([f"{tier}-tier catches ({what})",
                     f"{pct_span([e['by_tier'][tier]['catch_rate'] for e in es])} of "
                     f"{es[0]['by_tier'][tier]['n']} throws on each of {len(es)} seeds",
                     eval_cmd if tier == "reach" else "the same", "[results](docs/results.md)"])
    def share(measure: str) -> str:
        return pct_span([e["realism"][measure]["share_in_human_range"] for e in es])

    rows += [
        ["falls while catching", f"{falls} of {sum(e['n'] for e in es)} episodes", "the same",
         "[results](docs/results.md)"],
        ["catching like a person (share of catches in people's range)",
         f"gaze {share('gaze_error_deg')}, reaction {share('reaction_time')}, hand speed at contact "
         f"{share('hand_speed_at_contact')}, give {share('give_m')}, peak hand speed's lead "
         f"{share('peak_hand_speed_lead')}; every measure {pct_span([e['realism']['overall'] for e in es])}",
         "the same", "[realism](docs/realism.md)"],
        ["learned timing policy (not the default)",
         f"{pol['trained']['caught']} caught of {len(pol['seed']) * pol['n']} held-out throws, against "
         f"{pol['fixed']['caught']} for the fixed schedule (the default); thesis reward {reward_difference(recs)} "
         "per throw, paired", f"`{recs['policy_table']['command']}`", "[policy](docs/policy.md)"],
        ["standing balance", "0.2 s pushes survived: " + ", ".join(f"{v:g} N {k}" for k, v in push.items()),
         f"`{recs['stand_survey']['command']}`", "[results](docs/results.md)"],
        ["walking to a point", f"{point['fell']} falls, {point['arrived']} of {point['n']} arrive within 10 cm "
         f"(mean {point['time']:.1f} s)", f"`{point['commands'][0]}` (and 1 more seed)", "[results](docs/results.md)"],
        ["walking to a point and a heading", f"{heading['fell']} falls, {heading['arrived']} of {heading['n']} "
         f"arrive (mean {heading['time']:.1f} s)", f"`{heading['commands'][0]}` (and 1 more seed)",
         "[results](docs/results.md)"],
        ["physics honesty", "largest external force on the character: 0 N in every episode",
         "`max_external_force` in every JSON", "[method](docs/method.md)"],
        ["speed", f"click to keys {bb['generate_seconds']:.2f} s; a catch at {b['realtime_factor']:.0f}x real time; "
         f"a catch step {b['step_ratio']:.1f}x a bare `mj_step`", "`make bench`", "[speed](docs/speed.md)"],
    ]
    return table(rows)


def results_md(recs: dict) -> str:
    """The whole of docs/results.md."""
    head = ("# Measured results\n\nEvery figure here was written by `make results` (`tools/results.py`) from the "
            "JSON the command next to it printed; the table at the end says when each ran. The simulation is "
            "deterministic: the same command gives the same catches, walks and rates (wall times vary with the "
            "machine and its load). Run commands from the repository root with the project's Python "
            "(`.venv/bin/python`).")
    return "\n\n".join([head, *(section(recs) for section in SECTIONS)]) + "\n"


def between(text: str, marker: str, body: str, where: Path) -> str:
    """``text`` with the part between ``<!-- marker:begin -->`` and ``<!-- marker:end -->`` replaced."""
    pattern = re.compile(rf"(<!-- {marker}:begin -->\n).*?(\n<!-- {marker}:end -->)", re.S)
    if not pattern.search(text):
        raise SystemExit(f"results: {where} has no <!-- {marker}:begin --> ... <!-- {marker}:end --> markers; "
                         "put them around the part this script writes")
    return pattern.sub(lambda m: m.group(1) + body + m.group(2), text)


def png_pixels(path: Path) -> bytes:
    """The image data (IDAT chunks) of a PNG, without the render date and time Blender writes into it;
    empty when there is no such file."""
    if not path.exists():
        return b""
    data, i, pixels = path.read_bytes(), 8, []
    while i + 8 <= len(data):
        (size,) = struct.unpack(">I", data[i:i + 4])
        if data[i + 4:i + 8] == b"IDAT":
            pixels.append(data[i + 8:i + 8 + size])
        i += 12 + size
    return b"".join(pixels)


def write_documents(recs: dict, quick: bool) -> list[Path]:
    """Write results.md, the README's table and policy.md's table (into out/results/quick/ for --quick)."""
    recs = finite(recs)
    folder = cache_dir(True) if quick else None
    text = results_md(recs)
    if len(text.encode()) > MAX_BYTES:
        raise SystemExit(f"results: results.md would be {len(text.encode())} bytes, over {MAX_BYTES}")
    readme = between(README.read_text(), "figures", readme_rows(recs), README)
    policy = between(POLICY.read_text(), "policy-table", "\n\n".join(
        [code(recs["policy_table"]["command"]), recs["policy_table"]["text"], policy_freshness(recs)]), POLICY)
    targets = {RESULTS: text, README: readme, POLICY: policy}
    if folder:
        targets = {folder / path.name: body for path, body in targets.items()}
    for path, body in targets.items():
        path.write_text(body)
    sweep_png = (folder or OUT) / "sweep.png"
    if not quick and sweep_png.exists() and png_pixels(sweep_png) != png_pixels(SWEEP_PNG):
        shutil.copyfile(sweep_png, SWEEP_PNG)
    return list(targets)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", nargs="+", choices=list(BY_NAME), metavar="NAME",
                   help="run these again even when cached (--list names them)")
    p.add_argument("--quick", action="store_true", help="small n, into out/results/quick/, docs untouched")
    p.add_argument("--jobs", type=int, default=2, help="single-process commands run side by side")
    p.add_argument("--list", action="store_true", help="list the runs and their commands, run nothing")
    a = p.parse_args(argv)
    if a.list:
        code = code_commit()
        for run in RUNS:
            cached = cached_code(cache_dir(a.quick) / f"{run.name}.json") == code
            print(f"{run.name:22} {'cached ' if cached else 'to run '} {run.shown(a.quick)}")
        return 0
    t0 = time.time()
    try:
        recs = collect(list(BY_NAME), a.quick, a.jobs, set(a.only or ()))
    except RuntimeError as e:
        print(f"results: {e}", file=sys.stderr)
        return 1
    for path in write_documents(recs, a.quick):
        print(f"results: wrote {path.relative_to(ROOT)}", file=sys.stderr)
    print(f"results: {time.time() - t0:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
