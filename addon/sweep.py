"""The catchability map: simulate a grid of arrival points (sideways x height) in the catcher's frontal
plane for one flight time and release point, and draw each cell coloured by outcome and strategy.

The picture is rendered by Blender (Workbench, flat lighting, "Standard" view transform so the colours are
exact) from a scene of coloured quads, text objects and a stick figure of the catcher, seen from the
thrower: the catcher faces the viewer, so its left (+X) is on the right of the picture.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import bpy
import numpy as np

from ..sim_core.config import CatchConfig
from ..sim_core.model import load_model, skeleton
from ..sim_core.throws import ThrowSpec
from .batch_jobs import TakeJob
from .batch_scenes import fresh_file
from .cli_common import log
from .scene_setup import material
from .workers import simulate_all

# (key, label, colour) in legend order; the key is "<outcome>" or "caught_<strategy>".
CATEGORIES = (
    ("caught_right", "caught, right hand", (0.16, 0.62, 0.24)),
    ("caught_left", "caught, left hand", (0.13, 0.45, 0.80)),
    ("caught_both", "caught, both hands", (0.47, 0.26, 0.66)),
    ("missed", "missed", (0.98, 0.60, 0.10)),
    ("fell", "fell", (0.86, 0.12, 0.12)),
    ("declined", "declined (out of reach)", (0.78, 0.78, 0.78)),
    ("failed", "simulation error", (0.15, 0.15, 0.15)),
)
COLOURS = {k: c for k, _, c in CATEGORIES}
LETTER = {"left": "L", "right": "R", "both": "B"}


def category(outcome: str, strategy: str) -> str:
    if outcome == "caught":
        return f"caught_{strategy}"
    return outcome if outcome in COLOURS else "failed"


def axis(spec: str, name: str) -> np.ndarray:
    """"A:B:N" -> N evenly spaced values from A to B (m); ValueError naming the option if malformed."""
    try:
        a, b, n = spec.split(":")
        a, b, n = float(a), float(b), int(n)
    except ValueError:
        raise ValueError(f"{name} {spec!r} must be MIN:MAX:COUNT, for example -2:2:17") from None
    if not (np.isfinite(a) and np.isfinite(b) and a < b and 2 <= n <= 200):
        raise ValueError(f"{name} {spec!r}: need MIN < MAX and a COUNT of 2-200")
    return np.linspace(a, b, n)


@dataclass
class SweepResult:
    xs: np.ndarray            # (nx,) m sideways offsets (catcher frame X)
    zs: np.ndarray            # (nz,) m heights
    cells: list               # nz x nx dicts: x, z, outcome, strategy, reason, catch_time
    flight_time: float
    release: tuple

    def counts(self) -> dict:
        out = {}
        for row in self.cells:
            for c in row:
                k = category(c["outcome"], c["strategy"])
                out[k] = out.get(k, 0) + 1
        return out


def run_sweep(xs, zs, *, flight_time: float, release=(0.0, -6.0, 1.6), strategy: str = "auto", fps: int = 30,
              seed: int = 0, jobs: int = 1, depth: float = 0.0, schedule: str = CatchConfig.schedule,
              policy: str = "") -> SweepResult:
    """Simulate one throw per grid cell: from ``release`` to (x, depth, z) in ``flight_time`` s."""
    tjobs = []
    for iz, z in enumerate(zs):
        for ix, x in enumerate(xs):
            throw = ThrowSpec.aimed(release, (float(x), float(depth), float(z)), float(flight_time))
            tjobs.append(TakeJob(name=f"z{iz:03d}_x{ix:03d}", throw=throw, seed=seed, strategy=strategy,
                                 info={"x": float(x), "z": float(z)}, schedule=schedule, policy=policy))
    cells = {}
    with tempfile.TemporaryDirectory(prefix="catch_sweep_") as tmp:
        npz = {j.name: Path(tmp) / f"{j.name}.npz" for j in tjobs}
        for k, (job, result, error) in enumerate(simulate_all(tjobs, npz, fps=fps, workers=jobs), 1):
            if error is None:
                cell = {"outcome": result.outcome, "strategy": result.strategy, "reason": result.reason,
                        "catch_time": result.catch_time}
            else:
                cell = {"outcome": "failed", "strategy": "", "reason": error, "catch_time": None}
            cells[job.name] = {**job.info, **cell}
            if k % 10 == 0 or k == len(tjobs):
                log(f"sweep: {k}/{len(tjobs)} cells")
    grid = [[cells[f"z{iz:03d}_x{ix:03d}"] for ix in range(len(xs))] for iz in range(len(zs))]
    return SweepResult(np.asarray(xs), np.asarray(zs), grid, float(flight_time), tuple(release))


# ---- the picture ----------------------------------------------------------------------------------

def _linear(c: float) -> float:
    """sRGB component -> linear (material colours are linear; the picture is sRGB)."""
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def _mat(name, colour):
    """The material ``name`` with sRGB ``colour`` (3,)."""
    return material(name, (*(_linear(c) for c in colour), 1.0))


def _quad(scene, name, x0, z0, x1, z1, colour, y=0.0):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([(x0, y, z0), (x1, y, z0), (x1, y, z1), (x0, y, z1)], [], [(0, 1, 2, 3)])
    mesh.materials.append(_mat(f"Sweep {colour}", colour))
    obj = bpy.data.objects.new(name, mesh)
    scene.collection.objects.link(obj)
    return obj


def _text(scene, body, x, z, size, *, align="LEFT", colour=(0.08, 0.08, 0.1), y=-0.02, valign="CENTER"):
    curve = bpy.data.curves.new("Sweep Text", 'FONT')
    curve.body = body
    curve.size = size
    curve.align_x = align
    curve.align_y = valign
    curve.materials.append(_mat(f"Sweep Text {colour}", colour))
    obj = bpy.data.objects.new("Sweep Text", curve)
    obj.location = (x, y, z)
    obj.rotation_euler = (np.pi / 2, 0.0, 0.0)     # text in the XZ plane, readable from -Y
    scene.collection.objects.link(obj)
    return obj


def _stick_figure(scene, z_min: float, y=-0.03):
    """The catcher's bones at rest as dark lines (x, z) in front of the cells, cut at ``z_min``."""
    curve = bpy.data.curves.new("Sweep Catcher", 'CURVE')
    curve.dimensions = '3D'
    curve.bevel_depth = 0.018
    for b in skeleton(load_model()):
        h, t = np.asarray(b["head"], float), np.asarray(b["tail"], float)
        if min(h[2], t[2]) < z_min:
            if max(h[2], t[2]) <= z_min:
                continue
            lo, hi = (h, t) if h[2] < t[2] else (t, h)
            lo = lo + (hi - lo) * (z_min - lo[2]) / (hi[2] - lo[2])
            h, t = lo, hi
        spline = curve.splines.new('POLY')
        spline.points.add(1)
        spline.points.foreach_set("co", [h[0], y, h[2], 1.0, t[0], y, t[2], 1.0])
    curve.materials.append(_mat("Sweep Catcher", (0.2, 0.2, 0.22)))
    obj = bpy.data.objects.new("Sweep Catcher", curve)
    scene.collection.objects.link(obj)
    return obj


def draw_map(sweep: SweepResult, out_png, *, width: int = 1400) -> str:
    """Render ``sweep`` as a PNG at ``out_png`` (in a fresh file; the open file is replaced)."""
    fresh_file()
    scene = bpy.context.scene
    xs, zs = sweep.xs, sweep.zs
    dx = float(xs[1] - xs[0]) if len(xs) > 1 else 0.25
    dz = float(zs[1] - zs[0]) if len(zs) > 1 else 0.25
    x0, x1 = float(xs[0] - dx / 2), float(xs[-1] + dx / 2)
    z0, z1 = float(zs[0] - dz / 2), float(zs[-1] + dz / 2)
    cell = min(dx, dz)
    gap = 0.06 * cell
    for iz, row in enumerate(sweep.cells):
        for ix, c in enumerate(row):
            x, z = float(xs[ix]), float(zs[iz])
            key = category(c["outcome"], c["strategy"])
            _quad(scene, "Sweep Cell", x - dx / 2 + gap, z - dz / 2 + gap, x + dx / 2 - gap, z + dz / 2 - gap,
                  COLOURS[key])
            if c["outcome"] in ("missed", "fell") and c["strategy"] in LETTER:
                _text(scene, LETTER[c["strategy"]], x, z, 0.45 * cell, align="CENTER", colour=(0.2, 0.1, 0.0))
    _quad(scene, "Sweep Floor", x0 - 0.3, -0.006, x1 + 0.3, 0.006, (0.3, 0.3, 0.3), y=-0.01) if z0 <= 0 <= z1 \
        else None
    _stick_figure(scene, z0)

    span_x, span_z = x1 - x0, z1 - z0
    fs = 0.045 * max(span_x, span_z * 1.6)            # font size for labels (m)
    for v in np.arange(np.ceil(x0 * 2) / 2, x1 + 1e-9, 0.5):
        _text(scene, f"{v:+.1f}" if v else "0", float(v), z0 - 0.6 * fs, 0.8 * fs, align="CENTER")
    for v in np.arange(np.ceil(z0 * 2) / 2, z1 + 1e-9, 0.5):
        _text(scene, f"{v:.1f}", x0 - 0.25 * fs, float(v), 0.8 * fs, align="RIGHT")
    _text(scene, "sideways offset of the arrival point, m   (+ = catcher's left; seen from the thrower)",
          (x0 + x1) / 2, z0 - 1.6 * fs, 0.85 * fs, align="CENTER")
    hz = _text(scene, "arrival height, m", x0 - 2.4 * fs, (z0 + z1) / 2, 0.85 * fs, align="CENTER")
    hz.rotation_euler = (np.pi / 2, -np.pi / 2, 0.0)
    rx, ry, rz = sweep.release
    _text(scene, f"Catchability map, flight time {sweep.flight_time:.2f} s", x0, z1 + 1.9 * fs, 1.1 * fs)
    _text(scene, f"released at ({rx:.1f}, {ry:.1f}, {rz:.1f}) m; one simulated throw per cell, arriving in "
                 f"the catcher's frontal plane; lines: the catcher at rest",
          x0, z1 + 0.75 * fs, 0.65 * fs)

    lx = x1 + 0.8 * fs                                 # legend to the right
    counts = sweep.counts()
    ly = z1 - 0.5 * fs
    for key, label, colour in CATEGORIES:
        if key == "failed" and not counts.get(key):
            continue
        _quad(scene, "Sweep Legend", lx, ly - 0.4 * fs, lx + 0.8 * fs, ly + 0.4 * fs, colour)
        _text(scene, f"{label} ({counts.get(key, 0)})", lx + 1.1 * fs, ly, 0.75 * fs)
        ly -= 1.25 * fs
    _text(scene, "L/R/B on a cell: the hand(s)", lx, ly - 0.2 * fs, 0.6 * fs)
    _text(scene, "planned for a miss or fall", lx, ly - 1.0 * fs, 0.6 * fs)

    left, right = x0 - 3.2 * fs, lx + 13.5 * fs
    bottom, top = z0 - 2.4 * fs, z1 + 3.0 * fs
    aspect = (right - left) / (top - bottom)
    cam = bpy.data.objects.new("Sweep Camera", bpy.data.cameras.new("Sweep Camera"))
    scene.collection.objects.link(cam)
    cam.data.type = 'ORTHO'
    cam.data.ortho_scale = max(right - left, top - bottom)
    cam.location = ((left + right) / 2, -10.0, (bottom + top) / 2)
    cam.rotation_euler = (np.pi / 2, 0.0, 0.0)
    scene.camera = cam
    r = scene.render
    r.engine = "BLENDER_WORKBENCH"
    r.resolution_x, r.resolution_y = int(width), int(round(width / aspect))
    r.resolution_percentage = 100
    scene.display.shading.light = 'FLAT'
    scene.display.shading.color_type = 'MATERIAL'
    scene.display.render_aa = '8'
    scene.view_settings.view_transform = 'Standard'
    world = scene.world or bpy.data.worlds.new("Sweep World")
    scene.world = world
    world.color = (1.0, 1.0, 1.0)
    if hasattr(r.image_settings, "media_type"):
        r.image_settings.media_type = 'IMAGE'
    r.image_settings.file_format = 'PNG'
    r.image_settings.color_mode = 'RGB'
    r.filepath = str(out_png)
    bpy.ops.render.render(write_still=True)
    return str(out_png)
