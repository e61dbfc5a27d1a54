"""Command-line arguments shared by ``python -m sim_core`` and the add-on's command line.

One set of argparse types, throw and config arguments, checks and messages for both:

- ``ArgumentParser``: argparse with its errors raised as ``UsageError`` in the user's words
  ("--seed -1 must be a whole number 0 or more") instead of a usage text and ``SystemExit``.
- argparse types: ``whole_number(low)``, ``finite_number``, ``positive_number(high, unit)``,
  ``frame_rate``, ``file_name``; a vector is ``nargs=3, type=finite_number``.
- ``add_throw_args(parser)`` + ``throw_from_args(args) -> ThrowSpec`` (conflicting arguments refused),
  ``read_throw_args(args) -> ThrowArgs`` for callers that also need the aim or the suite throw.
- ``add_config_args(parser)`` + ``config_from_args(args) -> CatchConfig`` (strategy, fps, f-max,
  schedule, policy, seed and the body's options).
- ``add_body_args(parser)`` + ``body_from_args(args) -> BodySpec``: --height, --mass (the catcher's
  body mass; the ball's is --ball-mass) and --body FILE.toml.
- ``throw_item(item, k)`` / ``throw_items(items)``: the entries of a JSON throws file, each error naming
  the throw ("throw 3 ('left'): seed 'abc' is not a whole number").
- ``check_output_file(path)``: refuse a file that cannot be written, before any work.
- ``json_line(obj)``: the one JSON line a command prints (non-finite numbers as null).

Every check raises ``UsageError`` (a ``ValueError``) whose message says what was wrong and how to fix it.
"""

from __future__ import annotations

import argparse
import json
import math
import numbers
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .bodyspec import HEIGHT_RANGE, MASS_RANGE, BodySpec
from .config import SCHEDULES, STRATEGIES, CatchConfig, is_number, shown
from .model import BallSpec
from .policy import load_policy
from .throws import TIERS, ThrowSpec, suite_throw

MAX_FPS = 240


class UsageError(ValueError):
    """Bad arguments or input: the command stops before any work, exit code 2, a one-line message."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse whose errors raise ``UsageError`` with the option named first, for example
    "--seed -1 must be a whole number 0 or more" or "--strategy: invalid choice: 'feet' (...)"."""

    def error(self, message):
        raise UsageError(plain_argparse_message(message))


_ARGPARSE_WORDS = ("invalid", "expected", "ignored", "not", "one", "the", "unrecognized", "ambiguous")


def plain_argparse_message(message: str) -> str:
    """argparse's "argument --seed: -1 must be ..." as "--seed -1 must be ..." (its own phrases, such as
    "invalid choice", keep a colon after the option)."""
    m = re.match(r"argument ([^:]+): (.*)", message, re.S)
    if not m:
        return message
    name, rest = m.group(1).split("/")[-1], m.group(2)
    joiner = ": " if rest.split(" ", 1)[0] in _ARGPARSE_WORDS else " "
    return f"{name}{joiner}{rest}"


# ---- values ---------------------------------------------------------------------------------------

def whole(value, low: int = 0, high: int | None = None) -> int:
    """``value`` (an int, an integral float or, from a command line, text) as an int in [low, high];
    otherwise ValueError without the value's name, for example "must be a whole number 0 or more"."""
    span = f"{low} or more" if high is None else f"from {low} to {high}"
    number = value
    if isinstance(value, str):
        try:
            number = int(value)
        except ValueError:
            number = _float_or_none(value)
    if isinstance(number, float) and number.is_integer():
        number = int(number)
    if not (is_number(number) and isinstance(number, numbers.Integral)):
        raise ValueError(f"is not a whole number ({span})")
    if number < low or (high is not None and number > high):
        raise ValueError(f"must be a whole number {span}")
    return int(number)


def finite(value) -> float:
    """``value`` (a number, or text from a command line) as a finite float; ValueError otherwise."""
    number = _float_or_none(value) if isinstance(value, str) else value
    if not is_number(number):
        raise ValueError("is not a number")
    if not math.isfinite(number):
        raise ValueError("must be a finite number")
    return float(number)


def _float_or_none(text: str) -> float | None:
    """``text`` as a float, or None if it is not a number."""
    try:
        return float(text)
    except ValueError:
        return None


def _argtype(check, name: str):
    """An argparse type calling ``check(text)``; its ValueError becomes "<text> <message>"."""
    def parse(text: str):
        try:
            return check(text)
        except ValueError as e:
            raise argparse.ArgumentTypeError(f"{text} {e}") from None
    parse.__name__ = name
    return parse


def whole_number(low: int = 0, high: int | None = None):
    """argparse type: a whole number in [low, high] ("--seed -1 must be a whole number 0 or more")."""
    return _argtype(lambda text: whole(text, low, high), "whole number")


finite_number = _argtype(finite, "number")
"""argparse type: a finite number ("--release nan must be a finite number")."""


def positive_number(high: float | None = None, unit: str = ""):
    """argparse type: a finite number above 0 and at most ``high`` (in ``unit``, for the message)."""
    def check(text: str) -> float:
        v = finite(text)
        if not v > 0:
            raise ValueError(f"must be above 0{' ' + unit if unit else ''}")
        if high is not None and v > high:
            raise ValueError(f"must be at most {high:g}{' ' + unit if unit else ''}")
        return v
    return _argtype(check, "positive number")


def _frame_rate(text: str) -> int:
    """The frame rate of ``text``; ValueError naming it otherwise."""
    try:
        return whole(text, 1, MAX_FPS)
    except ValueError:
        raise ValueError(f"is not a frame rate: give a whole number of frames/s from 1 to {MAX_FPS}") from None


frame_rate = _argtype(_frame_rate, "frame rate")
"""argparse type: the output frame rate, frames/s, a whole number 1-240."""


UNSAFE_NAME = '/\\:*?"<>|'
NOT_A_FILE_NAME = f"is not a usable file name (not empty, not starting with '.', none of {UNSAFE_NAME})"


def is_file_name(name) -> bool:
    """Whether ``name`` (a take or file name) can be used as a file name on every system."""
    return isinstance(name, str) and bool(name) and not name.startswith(".") and not any(c in name for c in UNSAFE_NAME)


def _file_name(text: str) -> str:
    """``text`` if it is a usable file name; ValueError otherwise."""
    if not is_file_name(text):
        raise ValueError(NOT_A_FILE_NAME)
    return text


file_name = _argtype(_file_name, "file name")
"""argparse type: a take or file name ("--name a/b is not a usable file name (...)")."""


# ---- output ---------------------------------------------------------------------------------------

def json_safe(obj):
    """``obj`` with numpy arrays and scalars as lists and plain numbers, tuples as lists, and every
    non-finite float (NaN, infinities) as None."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def json_line(obj) -> str:
    """``obj`` as one line of strict JSON (never NaN or Infinity: see ``json_safe``)."""
    return json.dumps(json_safe(obj), allow_nan=False)


# ---- output files ---------------------------------------------------------------------------------

def probe_writable(folder) -> None:
    """Write and remove a small file in ``folder`` (which must exist): OSError if that cannot be done."""
    with tempfile.NamedTemporaryFile(dir=folder, prefix=".catch_motion_write_test_"):
        pass


def check_output_file(path, option: str = "--out") -> Path:
    """``path`` as a Path once it is certain a file can be written there (its folder exists and takes new
    files; it is not a folder itself). Nothing is left behind. UsageError naming ``option`` otherwise."""
    path = Path(path)
    folder = path.parent
    if path.is_dir():
        raise UsageError(f"{option} {path} is a folder; give a file name in it, for example {path / 'out.npz'}")
    if not folder.exists():
        raise UsageError(f"{option} {path}: the folder {folder} does not exist; create it or choose another")
    if not folder.is_dir():
        raise UsageError(f"{option} {path}: {folder} is a file, not a folder")
    if path.exists() and not os.access(path, os.W_OK):
        raise UsageError(f"{option} {path} exists and cannot be overwritten; choose another file")
    try:
        probe_writable(folder)
    except OSError as e:
        raise UsageError(f"{option} {path}: cannot write in {folder} ({e.strerror or e}); "
                         "choose another folder") from None
    return path


# ---- throws ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Aim:
    """An aimed throw: ``release`` (3,) m, ``arrival`` (3,) m reached ``flight_time`` s after release."""

    release: tuple
    arrival: tuple
    flight_time: float


@dataclass(frozen=True)
class ThrowArgs:
    """What the throw arguments describe. ``aim``: the aim (None for a release velocity or a suite throw).
    ``suite_seed``, ``index``, ``tier``: the suite throw (None otherwise)."""

    throw: ThrowSpec
    aim: Aim | None = None
    suite_seed: int | None = None
    index: int | None = None
    tier: str | None = None


def add_throw_args(p: argparse.ArgumentParser, *, default_aim: Aim | None = None) -> None:
    """Add the throw options: --release with --arrival and --flight-time, or --release with --velocity,
    or --suite-seed [--index] [--tier]; and the ball's --ball-mass and --radius. ``default_aim`` only
    changes the help."""
    title = "throw (an aim, a release velocity, or a suite throw" + \
        ("; default: the add-on's default aim)" if default_aim else ")")
    g = p.add_argument_group(title)
    g.add_argument("--release", nargs=3, type=finite_number, metavar=("X", "Y", "Z"), help="release point, m")
    g.add_argument("--arrival", nargs=3, type=finite_number, metavar=("X", "Y", "Z"),
                   help="where the ball is after --flight-time, m")
    g.add_argument("--flight-time", type=finite_number, help="s from release to arrival")
    g.add_argument("--velocity", nargs=3, type=finite_number, metavar=("VX", "VY", "VZ"),
                   help="release velocity, m/s (instead of --arrival/--flight-time)")
    g.add_argument("--suite-seed", type=whole_number(), help="throw --index of the standard suite with this seed")
    g.add_argument("--index", type=whole_number(), help="with --suite-seed: the throw's index (default 0)")
    g.add_argument("--tier", type=str.lower, choices=TIERS, help="with --suite-seed: only this tier")
    g.add_argument("--ball-mass", type=finite_number, default=BallSpec.mass, help="ball mass, kg")
    g.add_argument("--radius", type=finite_number, default=BallSpec.radius, help="ball radius, m")


def _check_throw_conflicts(a: argparse.Namespace) -> None:
    """UsageError for throw options that contradict each other."""
    aimed = a.release is not None or a.arrival is not None or a.velocity is not None or a.flight_time is not None
    if a.suite_seed is not None and aimed:
        raise UsageError("give either --suite-seed/--index or --release/--arrival/--flight-time, not both")
    if a.suite_seed is None and a.index is not None:
        raise UsageError("--index needs --suite-seed")
    if a.suite_seed is None and a.tier is not None:
        raise UsageError("--tier needs --suite-seed")
    if a.velocity is not None and a.release is None:
        raise UsageError("--velocity needs --release")
    if a.velocity is not None and (a.arrival is not None or a.flight_time is not None):
        raise UsageError("give --velocity or --arrival/--flight-time, not both")


def read_throw_args(a: argparse.Namespace, *, default_aim: Aim | None = None) -> ThrowArgs:
    """The throw the options of ``add_throw_args`` describe. Without ``default_aim`` an aim needs all of
    --release, --arrival and --flight-time; with it, missing parts come from it. UsageError for conflicting
    or missing options and for a throw that cannot be simulated."""
    _check_throw_conflicts(a)
    aim = None if a.suite_seed is not None or a.velocity is not None else _aim_from_args(a, default_aim)
    try:
        ball = BallSpec(a.ball_mass, a.radius)
        if a.suite_seed is not None:
            index = a.index or 0
            body = body_from_args(a)
            suite = suite_throw(a.suite_seed, index, (a.tier,) if a.tier else TIERS, ball, body)
            return ThrowArgs(suite.throw, suite_seed=a.suite_seed, index=index, tier=suite.tier)
        if aim is None:
            return ThrowArgs(ThrowSpec(tuple(a.release), tuple(a.velocity), ball))
        return ThrowArgs(ThrowSpec.aimed(aim.release, aim.arrival, aim.flight_time, ball), aim=aim)
    except ValueError as e:
        raise UsageError(str(e)) from None


def _aim_from_args(a: argparse.Namespace, default: Aim | None) -> Aim:
    """The aim of --release/--arrival/--flight-time, parts missing taken from ``default``."""
    if default is None:
        if a.release is None:
            raise UsageError("give --release with --arrival and --flight-time, or --velocity, or --suite-seed")
        if a.arrival is None or a.flight_time is None:
            raise UsageError("--release needs --arrival and --flight-time (or --velocity)")
        default = Aim(a.release, a.arrival, a.flight_time)
    pick = lambda given, fallback: fallback if given is None else given    # noqa: E731
    return Aim(tuple(pick(a.release, default.release)), tuple(pick(a.arrival, default.arrival)),
               float(pick(a.flight_time, default.flight_time)))


def throw_from_args(a: argparse.Namespace, *, default_aim: Aim | None = None) -> ThrowSpec:
    """The ThrowSpec of the options of ``add_throw_args`` (see ``read_throw_args``)."""
    return read_throw_args(a, default_aim=default_aim).throw


# ---- catch options --------------------------------------------------------------------------------

def add_config_args(p: argparse.ArgumentParser, *, fps: bool = True, f_max: bool = True, body: bool = True,
                    seed_help: str = "simulation seed") -> None:
    """Add --strategy, --seed, --schedule, --policy and (unless switched off) --fps, --f-max and the body
    options (``add_body_args``)."""
    p.add_argument("--strategy", type=str.lower, default="auto", choices=STRATEGIES, help="hand(s) that catch")
    p.add_argument("--seed", type=whole_number(), default=0, help=seed_help)
    if fps:
        p.add_argument("--fps", type=frame_rate, default=30, help=f"output frame rate, frames/s, 1-{MAX_FPS}")
    if f_max:
        p.add_argument("--f-max", type=finite_number, default=CatchConfig.f_max,
                       help="max hand force, N, of the give (above 0, at most 1000)")
    p.add_argument("--schedule", type=str.lower, default=CatchConfig.schedule, choices=SCHEDULES,
                   help="phase timing: the learned policy or the fixed thresholds of gains.toml")
    p.add_argument("--policy", default="", metavar="PATH",
                   help="policy .npz for --schedule policy (default: the bundled rigs/policies/default.npz)")
    if body:
        add_body_args(p)


# ---- the catcher's body ---------------------------------------------------------------------------

LIGHTEST_BODY = 20.0    # kg: a --mass below this is taken for a ball's mass given the old way
BODY_OPTIONS = ("--height", "--mass", "--body")


def add_body_args(p: argparse.ArgumentParser) -> None:
    """Add the body options: --height H m, --mass M kg (the catcher's) and --body FILE.toml (into
    ``body_height``, ``body_mass``, ``body_file``). A parser that already has an option of these names
    (the add-on's sweep has a --height axis) gets none of them, and its body is the bundled one."""
    if any(option in p._option_string_actions for option in BODY_OPTIONS):
        return
    g = p.add_argument_group("the catcher's body (default: the bundled 1.75 m, 70 kg body)")
    g.add_argument("--height", dest="body_height", type=finite_number, metavar="H",
                   help=f"body height, m ({HEIGHT_RANGE[0]:g}-{HEIGHT_RANGE[1]:g}); its mass is 22 H^2 kg "
                        "unless --mass is given")
    g.add_argument("--mass", dest="body_mass", type=finite_number, metavar="M",
                   help=f"body mass, kg ({MASS_RANGE[0]:g}-{MASS_RANGE[1]:g}); the ball's is --ball-mass")
    g.add_argument("--body", dest="body_file", metavar="FILE.toml",
                   help="body measurements (rigs/bodies/README.md); --height and --mass override its own")


def body_from_args(a: argparse.Namespace) -> BodySpec:
    """The BodySpec of --body, --height and --mass (the bundled body without any). UsageError naming the
    option otherwise; a --mass below LIGHTEST_BODY kg says to use --ball-mass. Options a parser does not
    have count as not given."""
    height, mass, path = (getattr(a, name, None) for name in ("body_height", "body_mass", "body_file"))
    if mass is not None and mass < LIGHTEST_BODY:
        raise UsageError(f"--mass {mass:g} is the catcher's body mass in kg ({MASS_RANGE[0]:g}-"
                         f"{MASS_RANGE[1]:g}); for the ball's mass use --ball-mass {mass:g}")
    try:
        if path:
            return BodySpec.from_toml(path).with_fields(height=height, mass=mass)
        if height is not None:
            return BodySpec.from_height(height, mass)
        if mass is not None:
            return BodySpec.bundled().with_fields(mass=mass)
    except ValueError as e:
        raise UsageError(_option_named(str(e))) from None
    return BodySpec.bundled()


def _option_named(message: str) -> str:
    """A BodySpec message "body height 3 m is outside ..." with the option named: "--height 3 m ..."."""
    return re.sub(r"^body (height|mass) ", r"--\1 ", message)


def config_from_args(a: argparse.Namespace) -> CatchConfig:
    """The CatchConfig of the options of ``add_config_args``. The policy file is read now, so a missing or
    bad one is refused before any work. UsageError with the option's name otherwise."""
    if a.policy and a.schedule != "policy":
        raise UsageError("--policy needs --schedule policy")
    kw = {"fps": float(a.fps)} if hasattr(a, "fps") else {}
    if hasattr(a, "f_max"):
        kw["f_max"] = a.f_max
    try:
        kw["body"] = body_from_args(a)
        config = CatchConfig(strategy=a.strategy, schedule=a.schedule, policy=a.policy, **kw)
        if config.schedule == "policy":
            load_policy(config.policy)
    except ValueError as e:
        raise UsageError(str(e)) from None
    return config


# ---- throws files ---------------------------------------------------------------------------------

THROW_KEYS = ("release", "arrival", "flight_time", "velocity", "ball", "name", "seed", "strategy")


@dataclass(frozen=True)
class ThrowItem:
    """One entry of a throws file: its take ``name``, ``throw``, simulation ``seed`` and ``strategy``, and
    the aim's ``arrival`` (3,) m and ``flight_time`` s when it is an aim (None for a release velocity)."""

    name: str
    throw: ThrowSpec
    seed: int
    strategy: str
    arrival: tuple | None = None
    flight_time: float | None = None


def throw_item(item, k: int, *, seed: int = 0, strategy: str = "auto") -> ThrowItem:
    """Entry ``k`` (0-based) of a throws file: a mapping with release + arrival + flight_time or release +
    velocity, optional ball {"mass", "radius"}, name (default t0000k), seed (default ``seed`` + k) and
    strategy (default ``strategy``). UsageError naming the throw: "throw 3 ('left'): seed -5 must be ..."."""
    if not isinstance(item, dict):
        raise UsageError(f"throw {k}: {shown(item)} is not a JSON object such as "
                         '{"release": [x, y, z], "velocity": [vx, vy, vz]}')
    name = item.get("name", f"t{k:05d}")
    where = f"throw {k} ({shown(name)})" if "name" in item else f"throw {k}"
    try:
        return _read_item(item, name, k, seed, strategy)
    except ValueError as e:
        raise UsageError(f"{where}: {e}") from None


def _read_item(item: dict, name, k: int, seed: int, strategy: str) -> ThrowItem:
    """The ThrowItem of ``item``; ValueError with the bad key and value."""
    unknown = sorted(set(item) - set(THROW_KEYS))
    if unknown:
        raise ValueError(f"unknown key {shown(unknown[0])}; the keys are {', '.join(THROW_KEYS)}")
    if not is_file_name(name):
        raise ValueError(f"name {shown(name)} {NOT_A_FILE_NAME}")
    value = item.get("seed", seed + k)
    try:
        take_seed = whole(value)
    except ValueError as e:
        raise ValueError(f"seed {shown(value)} {e}") from None
    strat = item.get("strategy", strategy)
    if not isinstance(strat, str) or strat.lower() not in STRATEGIES:
        raise ValueError(f"strategy {shown(strat)} must be one of {', '.join(STRATEGIES)}")
    throw = ThrowSpec.from_dict(item)
    aimed = "velocity" not in item
    return ThrowItem(name, throw, take_seed, strat.lower(), tuple(map(float, item["arrival"])) if aimed else None,
                     float(item["flight_time"]) if aimed else None)


def throw_items(items, *, seed: int = 0, strategy: str = "auto") -> list[ThrowItem]:
    """Every entry of a throws file (a non-empty JSON list; names unique). UsageError naming the throw."""
    if not isinstance(items, list) or not items:
        raise UsageError("a throws file must hold a non-empty JSON list of throws, "
                         'for example [{"release": [0, -6, 1.6], "arrival": [0.3, 0, 1.3], "flight_time": 1}]')
    out, names = [], set()
    for k, item in enumerate(items):
        entry = throw_item(item, k, seed=seed, strategy=strategy)
        if entry.name in names:
            raise UsageError(f"throw {k} ({shown(entry.name)}): the name is used by an earlier throw")
        names.add(entry.name)
        out.append(entry)
    return out
