"""Make the figures of docs/realism.md (matplotlib):

    .venv/bin/python tools/figures/realism.py [--seed 93011] [--n 45]

- docs/img/realism_hand_speed.png: the catching hand's speed against time before contact, for the caught
  throws of the first ``--n`` standard-suite throws of ``--seed`` (takes at realism.MEASURE_FPS) and for
  the people of the SkillMimic clips in tests/data/mocap, with the human bands of rigs/human_ranges.toml (the peak's lead
  and the speed at contact).
- docs/img/realism_gaze_strip.png: one suite catch (``--strip``) seen from the side, five moments from
  the release to contact: the body's segments, the head's forward axis (its -Y) and the line of sight.

It uses the same measures (sim_core/realism.py) and the same ``compare`` reading of the clips
(addon/mocap/cli.py) as ``eval`` and ``compare``; it prints the figures it plots.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import bpy_bootstrap  # noqa: E402  (tools/bpy_bootstrap.py)

ROOT = Path(bpy_bootstrap.REPO_ROOT)
DATA = ROOT / "tests" / "data" / "mocap"
IMG = ROOT / "docs" / "img"
PKG = bpy_bootstrap.ADDON_MODULE
CLIPS = ("012", "013", "014", "015", "017", "018", "021", "022", "023")
BEFORE = 1.0      # s before contact shown
SEGMENTS = (("pelvis", "torso"), ("torso", "head"), ("torso", "upper_arm.L"), ("upper_arm.L", "forearm.L"),
            ("forearm.L", "hand.L"), ("torso", "upper_arm.R"), ("upper_arm.R", "forearm.R"),
            ("forearm.R", "hand.R"), ("pelvis", "thigh.L"), ("thigh.L", "shin.L"), ("shin.L", "foot.L"),
            ("pelvis", "thigh.R"), ("thigh.R", "shin.R"), ("shin.R", "foot.R"))


def sim_curves(seed: int, n: int):
    """[(t - contact (F,) s, speed (F,) m/s)] of the catching hand of the caught throws, takes recorded
    at realism.MEASURE_FPS."""
    from sim_core.config import CatchConfig
    from sim_core.episode import simulate
    from sim_core.realism import MEASURE_FPS, speeds
    from sim_core.throws import TIERS, episode_seed, suite_throw
    curves = []
    for i in range(n):
        st = suite_throw(seed, i, TIERS)
        r = simulate(st.throw, CatchConfig(fps=MEASURE_FPS), seed=episode_seed(seed, i))
        if r.outcome != "caught":
            continue
        hand = r.body_pos[:, list(r.body_names).index(f"hand.{r.diagnostics['catch_hand']}")]
        curves.append((r.times - r.catch_time, speeds(r.times, hand)))
    return curves


def mocap_curves():
    """[(t - contact (F,) s, speed (F,) m/s)] of the person's hand nearer the ball at contact, per clip."""
    cli = importlib.import_module(PKG + ".addon.mocap.cli")
    fit_mod = importlib.import_module(PKG + ".sim_core.mocap_fit")
    realism = importlib.import_module(PKG + ".sim_core.realism")
    curves = []
    for clip in CLIPS:
        _, _, pos, _ = cli.load_mocap(DATA / f"skillmimic_catch_{clip}.bvh")
        track = fit_mod.read_ball_csv(DATA / f"skillmimic_catch_{clip}_ball.csv")
        times = np.arange(len(pos)) / 60.0
        c = realism.contact_frame(times, track.contact_time)
        names = list(cli.metrics.BODY_NAMES)
        ball = track.pos[track.contact_index]
        side = realism.nearer_hand(pos[c, names.index("hand.L")], pos[c, names.index("hand.R")], ball)
        hand = pos[:, names.index(f"hand.{side}")]
        curves.append((times - track.contact_time, realism.speeds(times, hand)))
    return curves


def hand_speed_chart(sim, people, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from sim_core.realism import human_ranges
    ranges = human_ranges()
    lead, at = ranges["peak_hand_speed_lead"], ranges["hand_speed_at_contact"]
    fig, ax = plt.subplots(figsize=(8, 4.2), dpi=110)
    ax.axvspan(-lead.high, -lead.low, color="#f3d9a4", alpha=0.6, label="people's peak hand speed (Button et al. 2000)")
    ax.plot([0, 0], [at.low, at.high], color="#c47a00", lw=6, alpha=0.8, label="people's hand speed at contact")
    for k, (t, v) in enumerate(sim):
        ax.plot(t, v, color="#6b7f99", lw=0.8, alpha=0.45, label="simulated catches" if k == 0 else None)
    for k, (t, v) in enumerate(people):
        ax.plot(t, v, color="#d1495b", lw=1.6, alpha=0.9, label="people (SkillMimic clips)" if k == 0 else None)
    ax.set_xlim(-BEFORE, 0.3)
    ax.set_ylim(0, 5)
    ax.set_xlabel("time from contact (s)")
    ax.set_ylabel("catching hand speed (m/s)")
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def gaze_strip(path: Path, seed: int, index: int) -> dict:
    """Side view (forward, -Y, to the right; Z up) of standard-suite throw ``index`` of ``seed`` at five
    moments from the release to contact; the line of sight runs on to the ball out of the picture."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from sim_core.config import CatchConfig
    from sim_core.episode import simulate
    from sim_core.gaze import EYES
    from sim_core.realism import episode_measures
    from sim_core.rotations import rotate
    from sim_core.throws import TIERS, episode_seed, suite_throw
    st = suite_throw(seed, index, TIERS)
    r = simulate(st.throw, CatchConfig(fps=120.0), seed=episode_seed(seed, index))
    if r.catch_time is None:
        raise SystemExit(f"suite throw {index} of seed {seed} is not caught ({r.outcome}); pick another --strip")
    names = list(r.body_names)
    moments = np.linspace(0.0, r.catch_time, 5)
    fig, axes = plt.subplots(1, 5, figsize=(12, 3.6), dpi=110, sharey=True)
    h = names.index("head")
    for ax, t in zip(axes, moments):
        f = int(np.argmin(np.abs(r.times - t)))
        p = r.body_pos[f]
        side = lambda q: (-q[..., 1], q[..., 2])          # noqa: E731  forward (-Y) to the right, Z up
        for a, b in SEGMENTS:
            x, z = side(np.array([p[names.index(a)], p[names.index(b)]]))
            ax.plot(x, z, color="#444", lw=2)
        eyes = p[h] + rotate(r.body_quat[f:f + 1, h], EYES)[0]
        fwd = rotate(r.body_quat[f:f + 1, h], (0.0, -1.0, 0.0))[0]
        ex, ez = side(np.array([eyes, eyes + 0.9 * fwd]))
        ax.plot(ex, ez, color="#2a9d8f", lw=2)
        bx, bz = side(r.ball_pos[f])
        ax.add_patch(plt.Circle((bx, bz), 0.12, color="#e76f51"))
        ax.plot([-eyes[1], bx], [eyes[2], bz], color="#e76f51", lw=0.8, ls=":")
        ax.set_title(f"t = {r.times[f]:.2f} s", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(-0.6, 2.6)
        ax.set_ylim(0, 3.2)
        ax.axhline(0, color="#999", lw=1)
        ax.set_xticks([])
    axes[0].set_ylabel("height (m)")
    fig.suptitle(f"suite seed {seed}, throw {index} ({st.tier}): the head's forward axis (green) and the line "
                 "of sight to the ball (orange), seen from the side", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return {"tier": st.tier, "outcome": r.outcome, "gaze_error_deg": episode_measures(r)["gaze_error_deg"]}


def main(argv=None) -> int:
    a = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    a.add_argument("--seed", type=int, default=93011)
    a.add_argument("--n", type=int, default=45)
    a.add_argument("--strip", type=int, default=0, help="the suite throw of --seed shown in the gaze strip")
    args = a.parse_args(argv)
    bpy_bootstrap.start()
    sys.path.insert(0, str(ROOT))
    IMG.mkdir(exist_ok=True)
    sim, people = sim_curves(args.seed, args.n), mocap_curves()
    hand_speed_chart(sim, people, IMG / "realism_hand_speed.png")
    print(f"hand speed chart: {len(sim)} simulated catches (seed {args.seed}, first {args.n} throws), "
          f"{len(people)} clips -> {IMG / 'realism_hand_speed.png'}")
    print("gaze strip:", gaze_strip(IMG / "realism_gaze_strip.png", args.seed, args.strip), "->",
          IMG / "realism_gaze_strip.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
