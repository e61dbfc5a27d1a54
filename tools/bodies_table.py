"""Measure the catcher's bodies and write the tables of docs/bodies.md.

For each body (the bundled one, Winter's proportions at 1.55, 1.75 and 1.95 m, and the bodies measured
from the Rigify metarig and the Mixamo test rig) it runs

    python -m sim_core eval --suite standard --tier reach|step --n 150 --seed S --json --jobs 2 [body]

on each seed of SEEDS, and ``walk --random 50 --json`` for the three heights, then replaces the part of
docs/bodies.md between ``<!-- bodies:begin -->`` and ``<!-- bodies:end -->``. About 15 minutes on two
cores. It prints the tables too; ``--quick`` runs 6 throws per eval and 2 walks and only prints.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "bodies.md"
SEEDS = (94001, 94002, 94003)
BODIES = (
    ("bundled (1.75 m, 70 kg; no body options)", ()),
    ("`--height 1.55` (52.9 kg)", ("--height", "1.55")),
    ("`--height 1.75` (67.4 kg)", ("--height", "1.75")),
    ("`--height 1.95` (83.7 kg)", ("--height", "1.95")),
    ("`--body rigs/bodies/rigify_metarig.toml`", ("--body", "rigs/bodies/rigify_metarig.toml")),
    ("`--body rigs/bodies/mixamo_test.toml`", ("--body", "rigs/bodies/mixamo_test.toml")),
)
WALKS = BODIES[:2] + BODIES[3:4]


def run(args: list[str]) -> dict:
    """The JSON object on the last stdout line of ``python -m sim_core ARGS``."""
    out = subprocess.run([sys.executable, "-m", "sim_core", *args], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def tier_table(tier: str, n: int) -> str:
    """One markdown table: per body and seed the catches and falls of ``tier``, and the three seeds' sum."""
    rows = [f"| body | {' | '.join(f'seed {s}' for s in SEEDS)} | all: caught, fell, largest external force |",
            "|---" * (len(SEEDS) + 2) + "|"]
    for label, body in BODIES:
        cells, caught, fell, force, total = [], 0, 0, 0.0, 0
        for seed in SEEDS:
            e = run(["eval", "--suite", "standard", "--tier", tier, "--n", str(n), "--seed", str(seed),
                     "--json", "--jobs", "2", "--quiet", *body])
            c, f = round(e["catch_rate"] * e["n"]), round(e["fall_rate"] * e["n"])
            cells.append(f"{100 * e['catch_rate']:.1f} % ({c} of {e['n']}), {f} fell")
            caught, fell, total = caught + c, fell + f, total + e["n"]
            force = max(force, e["max_external_force"])
        rows.append(f"| {label} | {' | '.join(cells)} | {100 * caught / total:.1f} %, "
                    f"{100 * fell / total:.1f} %, {force:g} N |")
    return "\n".join(rows)


def walk_table(n: int) -> str:
    """Walks to random points per body: arrivals, falls, times, errors, slip, external force."""
    rows = ["| body | arrived | fell | mean / longest time to arrive | mean position error | mean stance slip "
            "| external force |", "|---" * 7 + "|"]
    for label, body in WALKS:
        w = run(["walk", "--random", str(n), "--json", *body])
        arrived, fell = round(w["success_rate"] * w["n"]), round(w["fall_rate"] * w["n"])
        rows.append(f"| {label} | {arrived} of {w['n']} | {fell} | {w['mean_time_to_arrive']:.1f} s / "
                    f"{w['longest_time_to_arrive']:.1f} s | {100 * w['mean_position_error']:.1f} cm | "
                    f"{100 * w['mean_stance_slip']:.1f} cm | {w['max_external_force']:g} N |")
    return "\n".join(rows)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="6 throws per eval, 2 walks; print, do not write")
    a = p.parse_args(argv)
    n, walks = (6, 2) if a.quick else (150, 50)
    body = "\n\n".join([f"### reach tier\n\n{tier_table('reach', n)}", f"### step tier\n\n{tier_table('step', n)}",
                        f"### walks (`walk --random {walks}`)\n\n{walk_table(walks)}"])
    print(body)
    if a.quick:
        return 0
    text = DOC.read_text()
    pattern = re.compile(r"(<!-- bodies:begin -->\n).*?(<!-- bodies:end -->)", re.S)
    if not pattern.search(text):
        raise SystemExit(f"{DOC} has no <!-- bodies:begin --> ... <!-- bodies:end --> markers")
    DOC.write_text(pattern.sub(lambda m: m.group(1) + body + "\n" + m.group(2), text))
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
