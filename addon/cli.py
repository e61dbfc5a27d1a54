"""The command line of Catch Motion: ``main(argv) -> int``, the one entry for every command.

In a real Blender: ``blender -b -c catch_motion <command> ...`` (registered in ``register()`` with
``bpy.utils.register_cli_command``). With the bpy module: ``make blender ARGS="<command> ..."`` (which runs
``tools/blender_cli.py``). Commands:

    demo      the default throw on the bundled rig: <out>/demo.blend and <out>/demo.png (a strip of frames)
    generate  one catch from throw parameters or a suite throw: a .blend and the take's JSON
    batch     many takes from the standard suite or a JSON list of throws; --render, --jobs, --resume
    sweep     a catchability map (PNG) over a grid of arrival points for one flight time
    eval      python -m sim_core eval (the standard suite's rates)
    train     the timing policy's training (python -m sim_core train)
    compare   a take against reference mocap (addon/mocap/cli.py)
    bench     time of one generate in Blender, and batch takes per minute with --jobs 1 and 2

Conventions: one JSON object on one line is the last line of stdout; progress goes to stderr. Exit code 0
when everything succeeded, 1 when some takes failed (the others are still written), 2 for usage errors,
which get a one-line message (no traceback), 130 when interrupted (Ctrl-C), 143 when stopped by SIGTERM;
an interrupted command removes its temporary folders and stops its worker processes. A take whose
outcome is "missed" or "declined" is a valid take; a failure is a simulation or baking error.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import sys

from ..sim_core.result import jsonable
from ..sim_core.throws import TIERS
from .cli_bench import cmd_bench
from .cli_common import (EMITTED, UsageError, add_render, add_sim, add_throw, check_name, engine, finite,
                         index_range, log, nonneg_int, positive_int, resolution)
from .commands import cmd_batch, cmd_compare, cmd_eval, cmd_generate, cmd_sweep, cmd_train
from .demo import cmd_demo

CLI_ID = "catch_motion"


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors raise UsageError (exit 2 with one line) instead of exiting."""

    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")


class Terminated(KeyboardInterrupt):
    """SIGTERM while a command runs: raised like Ctrl-C's KeyboardInterrupt, so cleanup runs."""


def _terminate(signum, frame):
    raise Terminated()


@contextlib.contextmanager
def _signals_interrupt():
    """While a command runs, SIGINT and SIGTERM (what render-farm managers send to stop a task) raise, so
    every ``finally`` runs: temporary folders are removed and worker processes stopped."""
    try:
        old = {signal.SIGINT: signal.signal(signal.SIGINT, signal.default_int_handler),
               signal.SIGTERM: signal.signal(signal.SIGTERM, _terminate)}
    except ValueError:                       # not the main thread: signals stay as they are
        yield
        return
    try:
        yield
    finally:
        for signum, handler in old.items():
            signal.signal(signum, handler)


@contextlib.contextmanager
def _stdout_to_stderr():
    """Send everything written to file descriptor 1 (Blender's own render and save messages included) to
    stderr while a command runs, so stdout holds only the final JSON line."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:
        yield
        return
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)



# ---- the parser -----------------------------------------------------------------------------------

def parser() -> argparse.ArgumentParser:
    p = _Parser(prog="catch_motion", description="Catch Motion on the command line "
                "(blender -b -c catch_motion <command> ...)")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="command")

    d = sub.add_parser("demo", help="the default throw: demo.blend and a strip picture demo.png")
    d.add_argument("--out", default="out", help="output folder")
    d.add_argument("--frames", type=positive_int, default=5, help="pictures in the strip (4-6 reads best)")
    d.add_argument("--engine", type=engine, default="WORKBENCH")
    d.add_argument("--resolution", type=resolution, default=resolution("360x480"), help="one picture, px")
    add_sim(d)
    d.set_defaults(run=cmd_demo)

    g = sub.add_parser("generate", help="one catch: a .blend and the take's JSON")
    add_throw(g)
    add_sim(g, seed_help="simulation seed (with --suite-seed, default: the suite's own)")
    g.add_argument("--out", default="out", help="output folder")
    g.add_argument("--name", type=check_name, default=None, help="take name (default: 'take' or the suite name)")
    g.add_argument("--overwrite", action="store_true", help="replace a take of the same name in --out")
    add_render(g)
    g.set_defaults(run=cmd_generate)

    b = sub.add_parser("batch", help="many takes from the standard suite or a JSON list of throws")
    src = b.add_argument_group("throws (one of)")
    src.add_argument("--count", type=positive_int, help="throws 0..N-1 of the suite with --seed")
    src.add_argument("--seeds", type=index_range, metavar="FIRST:END",
                     help="throws FIRST..END-1 of the suite with --seed (shard a batch with disjoint ranges)")
    src.add_argument("--throws", metavar="FILE.json", help="a JSON list of throws (see docs/batch.md)")
    b.add_argument("--tier", action="append", choices=TIERS, help="suite tiers to cycle through (repeatable)")
    add_sim(b, seed_help="suite seed (the takes' own simulation seeds derive from it and their index)")
    b.add_argument("--out", required=True, help="output folder")
    b.add_argument("--single-file", action="store_true", help="all takes in one .blend, a scene per take")
    b.add_argument("--blend-name", type=check_name, default="batch", help="name of the --single-file .blend")
    b.add_argument("--resume", action="store_true", help="skip takes that are already finished")
    b.add_argument("--jobs", type=positive_int, default=1, help="simulation worker processes")
    b.add_argument("--summary", type=check_name, default="summary.json", help="summary file name")
    b.add_argument("--list", action="store_true",
                   help="only list the takes (name, tier, seed, finished or not); simulate nothing")
    add_render(b)
    b.set_defaults(run=cmd_batch)

    s = sub.add_parser("sweep", help="catchability map over arrival points (PNG + JSON)")
    s.add_argument("--flight-time", type=finite, default=1.0, help="s")
    s.add_argument("--release", nargs=3, type=finite, default=[0.0, -6.0, 1.6], metavar=("X", "Y", "Z"))
    s.add_argument("--sideways", default="-2:2:17", help="MIN:MAX:COUNT arrival X, m")
    s.add_argument("--height", default="0.3:2.3:11", help="MIN:MAX:COUNT arrival height, m")
    s.add_argument("--depth", type=finite, default=0.0, help="arrival Y, m (0 = the frontal plane)")
    s.add_argument("--jobs", type=positive_int, default=1)
    s.add_argument("--out", default="out", help="output folder")
    s.add_argument("--name", type=check_name, default="sweep", help="file names <name>.png/.json")
    s.add_argument("--width", type=positive_int, default=1400, help="picture width, px")
    add_sim(s)
    s.set_defaults(run=cmd_sweep)

    be = sub.add_parser("bench", help="time of one generate; batch takes per minute")
    be.add_argument("--json", action="store_true", help="(always) print one JSON line")
    be.add_argument("--repeat", type=positive_int, default=3)
    be.add_argument("--batch-count", type=nonneg_int, default=24, help="takes per bench-batch run (0: skip)")
    be.set_defaults(run=cmd_bench)

    for name, fn, text in (("eval", cmd_eval, "python -m sim_core eval ... (the standard suite's rates)"),
                           ("train", cmd_train, "train the timing policy (python -m sim_core train ...)"),
                           ("compare", cmd_compare, "compare a take with reference mocap")):
        q = sub.add_parser(name, help=text, add_help=False)
        q.set_defaults(passthrough=fn)
    for q in (d, g, b, s):
        q.add_argument("--json", action="store_true", help="(always) print one JSON line")
    return p


PASSTHROUGH = {"eval": cmd_eval, "train": cmd_train, "compare": cmd_compare}


def main(argv=None) -> int:
    """Run one command (``argv`` without the program name). Returns the exit code (0, 1, 2, 130 or 143)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in PASSTHROUGH:
        return PASSTHROUGH[argv[0]](argv[1:])
    EMITTED.clear()
    try:
        try:
            args = parser().parse_args(argv)
        except SystemExit as e:                      # --help
            return e.code if isinstance(e.code, int) else 0
        if not getattr(args, "command", None):
            raise UsageError("catch_motion: give a command: demo, generate, batch, sweep, eval, train, compare "
                             "or bench (--help lists them)")
        with _stdout_to_stderr(), _signals_interrupt():
            code = int(args.run(args))
    except (UsageError, ValueError) as e:
        msg = " ".join(str(e).split())
        log(f"error: {msg}")
        EMITTED.append({"error": msg})
        code = 2
    except KeyboardInterrupt as e:
        code, msg = (143, "stopped by SIGTERM") if isinstance(e, Terminated) else (130, "interrupted")
        log(msg)
        EMITTED.append({"error": msg})
    except Exception as e:  # noqa: BLE001 - a bug, not a user error: keep the traceback for the report
        import traceback
        traceback.print_exc()
        msg = f"internal error: {type(e).__name__}: {' '.join(str(e).split())}"
        log(f"error: {msg}")
        EMITTED.append({"error": msg})
        code = 1
    if EMITTED:
        print(json.dumps(EMITTED[-1], default=jsonable), flush=True)
    return code


def execute(argv) -> int:
    """``bpy.utils.register_cli_command`` callback: ``blender -b -c catch_motion <command> ...``."""
    return main(list(argv))

