"""What the command-line commands share: usage errors, progress and the command's JSON line, argument
types and option groups, and the default throw."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

from ..sim_core.config import STRATEGIES, CatchConfig
from ..sim_core.model import BallSpec
from ..sim_core.throws import ThrowSpec
from . import render, scene_setup
from .batch_jobs import RenderOptions

DEFAULT_FLIGHT = 1.0



class UsageError(ValueError):
    """Bad arguments or input: exit code 2 with a one-line message."""


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


EMITTED: list = []


def emit(obj: dict) -> None:
    """Set the command's JSON object; ``main`` prints it as one line, last on stdout."""
    EMITTED.append(obj)


# ---- argument types -------------------------------------------------------------------------------

def int_at_least(low: int):
    """An argparse type: a whole number of at least ``low``."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"{v} must be at least {low}")
        return v
    return parse


positive_int, nonneg_int = int_at_least(1), int_at_least(0)


def fps_arg(text: str) -> int:
    v = positive_int(text)
    if v > 240:
        raise argparse.ArgumentTypeError(f"{v} frames/s is above 240")
    return v


def finite(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def resolution(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be WIDTHxHEIGHT, for example 640x360") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"{text!r}: width and height must be 16-8192 px")
    return w, h


def index_range(text: str) -> range:
    try:
        a, b = (int(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be FIRST:END (END excluded), for example 0:100") from None
    if not 0 <= a < b:
        raise argparse.ArgumentTypeError(f"{text!r}: need 0 <= FIRST < END")
    return range(a, b)


def engine(text: str) -> str:
    key = text.upper()
    if key not in render.ENGINES:
        raise argparse.ArgumentTypeError(f"{text!r} must be one of {', '.join(render.ENGINES)}")
    return key


def check_name(name: str) -> str:
    if not name or any(c in name for c in '/\\:*?"<>|') or name.startswith("."):
        raise argparse.ArgumentTypeError(f"{name!r} is not a usable file name")
    return name


# ---- shared options -------------------------------------------------------------------------------

def add_throw(p) -> None:
    g = p.add_argument_group("throw (default: the add-on's default aim, beside the right shoulder)")
    g.add_argument("--release", nargs=3, type=finite, metavar=("X", "Y", "Z"), help="release point, m")
    g.add_argument("--arrival", nargs=3, type=finite, metavar=("X", "Y", "Z"),
                   help="where the ball is after --flight-time, m")
    g.add_argument("--flight-time", type=finite, help="s from release to arrival")
    g.add_argument("--velocity", nargs=3, type=finite, metavar=("VX", "VY", "VZ"),
                   help="release velocity, m/s (instead of --arrival/--flight-time)")
    g.add_argument("--suite-seed", type=nonneg_int, help="throw --index of the standard suite with this seed")
    g.add_argument("--index", type=nonneg_int, help="with --suite-seed: the throw's index (default 0)")
    g.add_argument("--mass", type=finite, default=BallSpec.mass, help="ball mass, kg")
    g.add_argument("--radius", type=finite, default=BallSpec.radius, help="ball radius, m")


def add_sim(p, *, seed_help="simulation seed") -> None:
    p.add_argument("--strategy", type=str.lower, default="auto", choices=STRATEGIES, help="hand(s) that catch")
    p.add_argument("--seed", type=nonneg_int, default=0, help=seed_help)
    p.add_argument("--fps", type=fps_arg, default=30, help="frames/s of the take")
    p.add_argument("--schedule", type=str.lower, default=CatchConfig.schedule, choices=("fixed", "policy"),
                   help="phase timing: fixed thresholds or the learned timing policy")
    p.add_argument("--policy", default="", metavar="PATH",
                   help="policy .npz for --schedule policy (default: the bundled one)")


def add_render(p, *, default_res="640x360") -> None:
    g = p.add_argument_group("rendering")
    g.add_argument("--render", action="store_true", help="render each take (PNG frames, or --video)")
    g.add_argument("--engine", type=engine, default="WORKBENCH", help="WORKBENCH (default), EEVEE or CYCLES")
    g.add_argument("--resolution", type=resolution, default=resolution(default_res), help="WIDTHxHEIGHT px")
    g.add_argument("--frame-step", type=positive_int, default=1, help="render every n-th frame")
    g.add_argument("--video", action="store_true", help="an MPEG-4 video per take instead of PNG frames")
    g.add_argument("--samples", type=positive_int, default=16, help="EEVEE/Cycles samples")


def render_opts(a) -> RenderOptions | None:
    if not a.render:
        if a.video:
            raise UsageError("--video needs --render")
        return None
    return RenderOptions(engine=a.engine, resolution=a.resolution, frame_step=a.frame_step, video=a.video,
                               samples=a.samples)


def default_throw(ball: BallSpec = BallSpec(), flight_time: float = DEFAULT_FLIGHT):
    """The add-on's default throw (thrower and target placed by add_catcher): (ThrowSpec, arrival)."""
    arrival = scene_setup.TARGET_OFFSET
    return ThrowSpec.aimed(scene_setup.THROWER_OFFSET, arrival, flight_time, ball), tuple(arrival)


def with_schedule(jobs: list, a) -> list:
    """``jobs`` with the --schedule/--policy of ``a``; a bad policy file is a usage error (exit 2)."""
    if a.policy and a.schedule != "policy":
        raise UsageError("--policy needs --schedule policy")
    policy = str(Path(a.policy).resolve()) if a.policy else ""
    if a.schedule == "policy":
        try:
            from ..sim_core.policy import load_policy
        except ImportError:
            raise UsageError("--schedule policy: this version of sim_core has no timing policy") from None
        load_policy(policy)                     # ValueError naming the file if it is missing or bad
    return [dataclasses.replace(j, schedule=a.schedule, policy=policy) for j in jobs]

