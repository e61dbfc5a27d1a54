"""The catcher's body as data: height, mass and segment lengths (``BodySpec``), and the rule that scales
everything the body's size sets (the model, the gains, the throws).

A ``BodySpec`` names the body's height (vertex to sole) and mass, and optionally the lengths of its
segments; a length left out (None) comes from Winter's anthropometric fractions of height as the bundled
rig rounds them (``winter``: the bundled catcher's length over 1.75 m). ``sim_core.model.model_xml`` writes
the MJCF of a spec by scaling the template rigs/catcher/catcher.xml segment by segment; with
``BodySpec.bundled()`` every factor is exactly 1.0 and the template is unchanged.

The scaling rule (docs/method.md, "Bodies of other sizes") is dynamic similarity: with the length ratio
l = height / 1.75 m and the mass ratio m = mass / 70 kg, time scales by sqrt(l), so a quantity of
dimension M^a L^b T^c scales by m^a l^(b + c/2) (``dimension_factor``). Torque limits scale by m l
(N m), joint PD gains by m l (N m/rad) and m l^1.5 (N m s/rad), virtual-force gains by m/l (N/m) and
m/sqrt(l) (N s/m), speeds by sqrt(l), body-internal times by sqrt(l), lengths by l. The dimension of every
key of gains.toml is in rigs/catcher/gains_units.toml; ``scaled_gains`` applies it.
"""

from __future__ import annotations

import functools
import json
import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

RIGS = Path(__file__).resolve().parent.parent / "rigs"
GAINS_UNITS_TOML = RIGS / "catcher" / "gains_units.toml"

BUNDLED_HEIGHT = 1.75      # m, the bundled catcher (rigs/catcher/catcher.xml)
BUNDLED_MASS = 70.0        # kg
BMI = 22.0                 # kg/m^2, the mass of a body given by its height alone: M = BMI H^2
HEIGHT_RANGE = (1.2, 2.3)  # m
MASS_RANGE = (30.0, 200.0)  # kg
# The bundled catcher's segment lengths (m), as rigs/catcher/catcher.xml builds them from Winter's table:
# upper_arm shoulder to elbow, forearm elbow to wrist, hand wrist to the hand's end, thigh hip to knee,
# shin knee to ankle, foot the sole's length, shoulder_width and hip_width joint to joint, trunk the hip
# joints' midpoint to the shoulder line, neck the shoulder line to the head's joint.
TEMPLATE = {"upper_arm": 0.3255, "forearm": 0.2555, "hand": 0.18, "thigh": 0.43, "shin": 0.43, "foot": 0.26,
            "shoulder_width": 0.38, "hip_width": 0.18, "trunk": 0.50, "neck": 0.07}
SEGMENTS = tuple(TEMPLATE)
# A given length must lie within these multiples of its Winter value for the body's height.
PLAUSIBLE = {name: (0.6, 1.6) for name in SEGMENTS} | {"neck": (0.2, 3.5), "hip_width": (0.5, 1.8),
                                                       "shoulder_width": (0.6, 1.6)}
SOURCES = ("default", "rig", "user", "winter")
# The character's mass by segment as fractions of the whole (Winter 2009, Table 4.1; catcher.xml's geoms).
MASS_FRACTION = {"pelvis": 0.142, "torso": 0.355, "head": 0.081, "upper_arm": 0.028, "forearm": 0.016,
                 "hand": 0.006, "thigh": 0.100, "shin": 0.0465, "foot": 0.0145}
ANKLE_HEIGHT = 0.07        # m, the bundled ankle above the sole (scales with height)
HEAD_TOP = 0.25            # m, the bundled head's joint to the vertex: 1.75 - 0.93 - 0.50 - 0.07


def winter(name: str, height: float) -> float:
    """The Winter length m of segment ``name`` for a body ``height`` m tall (the bundled one's, scaled)."""
    return TEMPLATE[name] * (height / BUNDLED_HEIGHT)


@dataclass(frozen=True)
class BodySpec:
    """The catcher's body. height: m, vertex to sole, 1.2-2.3. mass: kg, 30-200. Segment lengths in m
    (None: Winter's fraction of height, ``winter``): upper_arm, forearm, hand, thigh, shin, foot,
    shoulder_width, hip_width, trunk, neck (see TEMPLATE). source: field -> where its value came from
    ("default", "rig", "user", "winter"); not part of equality or the hash.

    The model's masses are Winter's fractions of ``mass`` (MASS_FRACTION); MuJoCo derives each segment's
    centre and inertia from its geom's shape and mass.
    """

    height: float = BUNDLED_HEIGHT
    mass: float = BUNDLED_MASS
    upper_arm: float | None = None
    forearm: float | None = None
    hand: float | None = None
    thigh: float | None = None
    shin: float | None = None
    foot: float | None = None
    shoulder_width: float | None = None
    hip_width: float | None = None
    trunk: float | None = None
    neck: float | None = None
    source: dict = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self):
        check_range("height", self.height, *HEIGHT_RANGE, "m")
        check_range("mass", self.mass, *MASS_RANGE, "kg")
        for name in SEGMENTS:
            value = getattr(self, name)
            if value is not None:
                lo, hi = (f * winter(name, float(self.height)) for f in PLAUSIBLE[name])
                check_range(name, value, round(lo, 3), round(hi, 3), "m",
                            f" for a body {float(self.height):g} m tall")
                object.__setattr__(self, name, float(value))
        object.__setattr__(self, "height", float(self.height))
        object.__setattr__(self, "mass", float(self.mass))
        bad = {k: v for k, v in self.source.items() if k not in FIELDS or v not in SOURCES}
        if bad:
            raise ValueError(f"body source {bad} must map fields ({', '.join(FIELDS)}) to one of "
                             f"{', '.join(SOURCES)}")
        head = self.head_top()
        if not 0.5 * HEAD_TOP * self.scale <= head <= 2.0 * HEAD_TOP * self.scale:
            raise ValueError(
                f"the body's legs, trunk and neck ({self.height - head:.3f} m from sole to the head's joint) "
                f"leave {head:.3f} m for the head of a body {self.height:g} m tall; it needs "
                f"{0.5 * HEAD_TOP * self.scale:.3f}-{2.0 * HEAD_TOP * self.scale:.3f} m: check height, "
                "thigh, shin, trunk and neck")

    # ---- constructors ---------------------------------------------------------------------------------

    @classmethod
    def bundled(cls) -> "BodySpec":
        """The bundled catcher: 1.75 m, 70 kg, Winter's proportions."""
        return _BUNDLED

    @classmethod
    def from_height(cls, height: float, mass: float | None = None) -> "BodySpec":
        """A body of Winter's proportions ``height`` m tall; ``mass`` kg (None: BMI 22, M = 22 H^2)."""
        check_range("height", height, *HEIGHT_RANGE, "m")
        given = mass is not None
        mass = BMI * float(height) ** 2 if mass is None else mass
        return cls(height=height, mass=mass, source={"height": "user", "mass": "user" if given else "default"})

    @classmethod
    def from_toml(cls, path) -> "BodySpec":
        """The body of a TOML file: a flat [body] table of the fields (height and mass required, lengths
        optional, metres and kilograms) and an optional [source] table (field -> where it came from)."""
        path = Path(path)
        try:
            with open(path, "rb") as f:
                data = tomllib.load(f)
        except OSError as e:
            raise ValueError(f"cannot read the body file {path}: {e.strerror}") from None
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"the body file {path} is not valid TOML: {e}") from None
        try:
            return cls.from_dict(data.get("body"), data.get("source", {}), where=str(path))
        except ValueError as e:
            message = str(e)
            raise ValueError(message if message.startswith(str(path)) else f"{path}: {message}") from None

    @classmethod
    def from_dict(cls, body, source=None, where: str = "body") -> "BodySpec":
        """The body of {field: value} (``summary()``'s flat fields or a TOML [body] table) and
        ``source`` {field: origin}; ValueError naming ``where`` and the entry if it is not one."""
        if not isinstance(body, dict):
            raise ValueError(f"{where} needs a [body] table with height (m) and mass (kg)")
        unknown = sorted(set(body) - set(FIELDS))
        if unknown:
            raise ValueError(f"{where}: unknown body field(s) {', '.join(unknown)}; known: {', '.join(FIELDS)}")
        missing = [k for k in ("height", "mass") if k not in body]
        if missing:
            raise ValueError(f"{where}: the body needs {' and '.join(missing)}")
        for k, v in body.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"{where}: body {k} = {v!r} must be a number")
        source = dict(source or {})
        for k in body:
            source.setdefault(k, "user")
        return cls(**body, source=source)

    @classmethod
    def from_summary(cls, summary) -> "BodySpec":
        """The spec of ``summary()``'s dict (lengths whose source is "winter" left to Winter again); a flat
        {field: value, "source": {...}} dict is read as well."""
        if not isinstance(summary, dict):
            raise ValueError(f"body {summary!r} must be a dict like BodySpec.summary()'s")
        source = dict(summary.get("source", {}))
        flat = {k: v for k, v in summary.items() if k not in ("segments", "source")}
        flat.update(summary.get("segments", {}))
        flat = {k: v for k, v in flat.items() if v is not None and source.get(k) != "winter"}
        source = {k: v for k, v in source.items() if k in flat}
        return cls.from_dict(flat, source)

    def to_toml(self, path) -> None:
        """Write the spec as from_toml reads it (lengths left None are not written)."""
        lines = ["[body]"]
        for name in FIELDS:
            value = getattr(self, name)
            if value is not None:
                lines.append(f"{name} = {value!r}")
        lines += ["", "[source]"]
        lines += [f'{k} = "{v}"' for k, v in sorted(self.source.items())]
        Path(path).write_text("\n".join(lines) + "\n")

    def with_fields(self, source: str = "user", **values) -> "BodySpec":
        """This spec with ``values`` replaced (None values ignored), their source set to ``source``."""
        values = {k: v for k, v in values.items() if v is not None}
        return replace(self, **values, source={**self.source, **{k: source for k in values}})

    # ---- derived --------------------------------------------------------------------------------------

    @property
    def scale(self) -> float:
        """l, the length ratio height / 1.75 m (exactly 1.0 for the bundled body)."""
        return self.height / BUNDLED_HEIGHT

    @property
    def mass_scale(self) -> float:
        """m, the mass ratio mass / 70 kg (exactly 1.0 for the bundled body)."""
        return self.mass / BUNDLED_MASS

    def length(self, name: str) -> float:
        """Segment ``name``'s length m, given or Winter's."""
        value = getattr(self, name)
        return winter(name, self.height) if value is None else value

    def resolved(self) -> "BodySpec":
        """The spec with every length filled (Winter's where None; their source "winter")."""
        missing = {name: self.length(name) for name in SEGMENTS if getattr(self, name) is None}
        return replace(self, **missing, source={**self.source, **{k: "winter" for k in missing}})

    def hip_height(self) -> float:
        """m, the hip joints above the sole: thigh + shin + the ankle's height."""
        return self.length("thigh") + self.length("shin") + ANKLE_HEIGHT * self.scale

    def head_top(self) -> float:
        """m, from the head's joint to the vertex: what height leaves above legs, trunk and neck."""
        return self.height - self.hip_height() - self.length("trunk") - self.length("neck")

    def summary(self) -> dict:
        """JSON-able {"height", "mass", "segments": {name: m}, "source": {field: origin}} (every length
        resolved; a length not given has source "winter")."""
        r = self.resolved()
        return {"height": r.height, "mass": r.mass, "segments": {n: getattr(r, n) for n in SEGMENTS},
                "source": {n: r.source.get(n, "default") for n in FIELDS}}

    def key(self) -> str:
        """A stable text key of the spec's values (for caches and fingerprints)."""
        return json.dumps({n: getattr(self, n) for n in FIELDS}, sort_keys=True)


FIELDS = ("height", "mass") + SEGMENTS


def check_range(name: str, value, lo: float, hi: float, unit: str, context: str = "") -> None:
    """ValueError naming ``name``, its value and [lo, hi] ``unit`` unless ``value`` is a number within."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"body {name} {value!r} must be a number of {unit}")
    if not lo <= value <= hi:
        raise ValueError(f"body {name} {value:g} {unit} is outside {lo:g}-{hi:g} {unit}{context}")


_BUNDLED = BodySpec(source={"height": "default", "mass": "default"})


# ---- the scaling rule -------------------------------------------------------------------------------

def dimension_factor(spec: BodySpec, exponents) -> float:
    """The factor m^a l^(b + c/2) of a quantity of dimension M^a L^b T^c (``exponents`` (a, b, c)) for
    ``spec``'s body (dynamic similarity: time scales by sqrt(l)). Exactly 1.0 for the bundled body."""
    a, b, c = exponents
    if a == b == c == 0:
        return 1.0
    return spec.mass_scale ** a * spec.scale ** (b + 0.5 * c)


@functools.lru_cache(maxsize=1)
def gains_units() -> dict:
    """rigs/catcher/gains_units.toml: section -> key -> [a, b, c] exponents of M, L, T ([hurry] has
    [walk]'s)."""
    with open(GAINS_UNITS_TOML, "rb") as f:
        units = tomllib.load(f)
    return {**units, "hurry": units["walk"]}


def scaled_gains(gains: dict, spec: BodySpec) -> dict:
    """The gains table ``gains`` (rigs/catcher/gains.toml, written for the bundled body) scaled for
    ``spec`` by the rule of the module docstring, key by key with the dimensions of gains_units.toml
    (``gains`` itself for the bundled body). KeyError naming the key if a key has no dimension."""
    if spec.scale == 1.0 and spec.mass_scale == 1.0:
        return gains
    return _scale_table(gains, gains_units(), spec, "")


def _scale_table(table: dict, units: dict, spec: BodySpec, where: str) -> dict:
    """One (sub)table of ``scaled_gains``; ``where`` its dotted name for messages."""
    out = {}
    for key, value in table.items():
        unit = units.get(key, units.get("*"))
        if unit is None:
            raise KeyError(f"gains key {where}{key} has no dimension in {GAINS_UNITS_TOML}; add it there")
        if isinstance(value, dict):
            out[key] = _scale_table(value, unit, spec, f"{where}{key}.")
        elif isinstance(value, list):
            out[key] = [v * dimension_factor(spec, u) for v, u in zip(value, unit)]
        else:
            out[key] = value * dimension_factor(spec, unit)
    return out
