"""What the add-on's commands share: progress and the command's JSON line, the argument types and option
groups of the add-on (throw and catch options come from ``sim_core.cli_args``, the same as
``python -m sim_core``), and the default throw."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from ..sim_core.cli_args import Aim, UsageError, add_config_args, add_throw_args, config_from_args, whole_number
from ..sim_core.model import BallSpec
from ..sim_core.throws import ThrowSpec
from . import render, scene_setup
from .batch_jobs import RenderOptions

DEFAULT_FLIGHT = 1.0   # s: the add-on's default throw, from the Thrower to the Target empty
DEFAULT_AIM = Aim(tuple(scene_setup.THROWER_OFFSET), tuple(scene_setup.TARGET_OFFSET), DEFAULT_FLIGHT)
positive_int, nonneg_int = whole_number(1), whole_number(0)


def log(msg: str) -> None:
    """A progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)


EMITTED: list = []


def emit(obj: dict) -> None:
    """Set the command's JSON object; ``main`` prints it as one line, last on stdout."""
    EMITTED.append(obj)


# ---- argument types -------------------------------------------------------------------------------

def resolution(text: str) -> tuple[int, int]:
    """argparse type: WIDTHxHEIGHT in pixels, each 16-8192."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be WIDTHxHEIGHT, for example 640x360") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"{text!r}: width and height must be 16-8192 px")
    return w, h


def index_range(text: str) -> range:
    """argparse type: FIRST:END, the suite indices FIRST..END-1."""
    try:
        a, b = (int(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be FIRST:END (END excluded), for example 0:100") from None
    if not 0 <= a < b:
        raise argparse.ArgumentTypeError(f"{text!r}: need 0 <= FIRST < END")
    return range(a, b)


def engine(text: str) -> str:
    """argparse type: a render engine of ``render.ENGINES`` (any case)."""
    key = text.upper()
    if key not in render.ENGINES:
        raise argparse.ArgumentTypeError(f"{text!r} must be one of {', '.join(render.ENGINES)}")
    return key


# ---- shared options -------------------------------------------------------------------------------

def add_throw(p) -> None:
    """The throw options of ``sim_core.cli_args``, an aim's missing parts from the default throw."""
    add_throw_args(p, default_aim=DEFAULT_AIM)


def add_sim(p, *, seed_help="simulation seed") -> None:
    """--strategy, --seed, --fps, --schedule and --policy (``sim_core.cli_args``). No body options: these
    commands bake onto the bundled catcher rig, whose bones are the bundled body's (another body is
    simulated with ``python -m sim_core ... --height/--body``, or measured from the animator's rig)."""
    add_config_args(p, f_max=False, body=False, seed_help=seed_help)


def add_render(p, *, default_res="640x360") -> None:
    """The rendering options of ``generate`` and ``batch``."""
    g = p.add_argument_group("rendering")
    g.add_argument("--render", action="store_true", help="render each take (PNG frames, or --video)")
    g.add_argument("--engine", type=engine, default="WORKBENCH", help="WORKBENCH (default), EEVEE or CYCLES")
    g.add_argument("--resolution", type=resolution, default=resolution(default_res), help="WIDTHxHEIGHT px")
    g.add_argument("--frame-step", type=positive_int, default=1, help="render every n-th frame")
    g.add_argument("--video", action="store_true", help="an MPEG-4 video per take instead of PNG frames")
    g.add_argument("--samples", type=positive_int, default=16, help="EEVEE/Cycles samples")


def render_opts(a) -> RenderOptions | None:
    """The RenderOptions of the rendering options (None without --render)."""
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
    config_from_args(a)                     # UsageError naming the file if it is missing or bad
    policy = str(Path(a.policy).resolve()) if a.policy else ""
    return [dataclasses.replace(j, schedule=a.schedule, policy=policy) for j in jobs]
