"""Loading the catcher and the ball into one MuJoCo model, and named index sets into it.

The MJCF file (``rigs/catcher/catcher.xml``) holds bodies, geoms and hinges; ``rigs/catcher/joints.toml``
holds each hinge's range and torque limit. The template is the bundled body; a ``bodyspec.BodySpec`` of
another size scales it segment by segment (``scale_body``). ``load_model`` joins them, adds one torque
actuator per hinge (a PD servo with implicit damping plus a feed-forward term, see ``controllers.py``), a
free ball and the grasp welds. Nothing here applies force to the character: actuators act only on its hinges.
"""

from __future__ import annotations

import copy
import functools
import math
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from .bodyspec import TEMPLATE, BodySpec

RIGS = Path(__file__).resolve().parent.parent / "rigs"
CATCHER_XML = RIGS / "catcher" / "catcher.xml"
JOINTS_TOML = RIGS / "catcher" / "joints.toml"

BODY_NAMES = (
    "pelvis", "torso", "head",
    "upper_arm.L", "forearm.L", "hand.L",
    "upper_arm.R", "forearm.R", "hand.R",
    "thigh.L", "shin.L", "foot.L",
    "thigh.R", "shin.R", "foot.R",
)
SIDES = ("L", "R")
# s, the grasp weld's time constant (MuJoCo solref), the same as the contacts'. The ball stops in the palm
# within about 2 cm. A stiffer weld (0.01 s) stops it harder (median peak 77 N on the suite's catches,
# against 44 N at 0.02 s with the palm at rest); a softer one (0.03 s) lets it rebound for longer than the
# 0.3 s a caught ball has to come to rest.
GRASP_TIMECONST = 0.02


@dataclass(frozen=True)
class BallSpec:
    """The thrown ball: a solid sphere. Defaults are a tennis ball.

    mass: kg, in (0, 5]. radius: m, in [0.01, 0.3].
    """

    mass: float = 0.057
    radius: float = 0.033

    def __post_init__(self):
        if not (np.isfinite(self.mass) and 0.0 < self.mass <= 5.0):
            raise ValueError(f"ball mass {self.mass!r} kg is outside (0, 5] kg")
        if not (np.isfinite(self.radius) and 0.01 <= self.radius <= 0.3):
            raise ValueError(f"ball radius {self.radius!r} m is outside [0.01, 0.3] m")


@functools.lru_cache(maxsize=1)
def joint_table() -> dict[str, dict]:
    """The joints.toml table: hinge name -> {"range": [min_deg, max_deg], "torque": N m}."""
    with open(JOINTS_TOML, "rb") as f:
        return tomllib.load(f)["dof"]


def model_xml(ball: BallSpec = BallSpec(), body: BodySpec = BodySpec.bundled()) -> str:
    """The complete MJCF text: character (the template scaled for ``body``), hinge limits, actuators
    (torque limits scaled by m l, ``bodyspec`` rule), ball and grasp welds."""
    root = ET.parse(CATCHER_XML).getroot()
    scale_body(root, body)
    table = joint_table()
    hinges = list(root.find("worldbody").iter("joint"))
    names = {j.get("name") for j in hinges}
    if names != set(table):
        raise ValueError(f"{JOINTS_TOML} and {CATCHER_XML} disagree on hinges: "
                         f"{sorted(names ^ set(table))}")
    actuators = ET.SubElement(root, "actuator")
    torque_scale = body.mass_scale * body.scale          # N m: M L^2 T^-2
    for joint in hinges:
        name = joint.get("name")
        lo, hi = table[name]["range"]
        torque = float(table[name]["torque"]) * torque_scale
        joint.set("range", f"{np.radians(lo):.6f} {np.radians(hi):.6f}")
        ET.SubElement(actuators, "general", name=name, joint=name, gainprm="100", biastype="affine",
                      biasprm="0 -100 -10", forcerange=f"{-torque} {torque}")

    world = root.find("worldbody")
    ball_body = ET.SubElement(world, "body", name="ball", pos="0 -5 1.5")
    ET.SubElement(ball_body, "freejoint", name="ball")
    ET.SubElement(ball_body, "geom", name="ball", type="sphere", size=f"{ball.radius}", mass=f"{ball.mass}",
                  contype="1", conaffinity="3", condim="4", friction="1 0.01 0.001",
                  rgba="0.85 0.9 0.2 1")
    equality = ET.SubElement(root, "equality")
    for side in SIDES:
        ET.SubElement(equality, "weld", name=f"grasp.{side}", body1=f"hand.{side}", body2="ball",
                      active="false", solref=f"{GRASP_TIMECONST} 1")
    return ET.tostring(root, encoding="unicode")


def segment_factors(body: BodySpec) -> dict[str, float]:
    """How much each part of the template grows for ``body`` (all exactly 1.0 for the bundled one):
    each segment of TEMPLATE by its length ratio; "hip" the hip joints' height, "head" the head joint to
    the vertex, "head_joint" the shoulder line to the head's joint plus the torso above its origin;
    "mass" m; "length" l; "girth_<segment>" sqrt(m / length ratio) for limbs (their volume follows
    their mass), "girth" sqrt(m / l) for the trunk's depth."""
    bundled = BodySpec.bundled()
    f = {name: body.length(name) / TEMPLATE[name] for name in TEMPLATE}
    f["hip"] = body.hip_height() / bundled.hip_height()
    f["head"] = body.head_top() / bundled.head_top()
    f["head_joint"] = (_SHOULDER_Z * f["trunk"] + TEMPLATE["neck"] * f["neck"]) / (_SHOULDER_Z + TEMPLATE["neck"])
    f["mass"], f["length"] = body.mass_scale, body.scale
    f["girth"] = math.sqrt(body.mass_scale / body.scale)
    for name in ("upper_arm", "forearm", "hand", "thigh", "shin"):
        f[f"girth_{name}"] = math.sqrt(body.mass_scale / f[name])
    return f


_SHOULDER_Z = 0.38        # m, the template's shoulder line above the torso's origin (0.12 above the hips)
# Which factor of ``segment_factors`` scales each axis (x, y, z) of a body's pos, a geom's size and pos and
# a site's pos, by the name of the body that holds them; a capsule's fromto scales by the size's z factor
# and its radius by the size's x factor. None: left as it is.
_SCALES = {
    "pelvis": {"pos": (None, None, "hip"), "size": ("hip_width", "girth", "trunk"), "gpos": (None, None, "trunk")},
    "torso": {"pos": (None, None, "trunk"), "size": ("shoulder_width", "girth", "trunk"),
              "gpos": (None, None, "trunk")},
    "head": {"pos": (None, None, "head_joint"), "size": ("head",) * 3, "gpos": ("head",) * 3},
    "upper_arm": {"pos": ("shoulder_width", None, "trunk"), "size": ("girth_upper_arm", None, "upper_arm")},
    "forearm": {"pos": (None, None, "upper_arm"), "size": ("girth_forearm", None, "forearm")},
    "hand": {"pos": (None, None, "forearm"), "size": ("girth_hand", "girth_hand", "hand"),
             "gpos": (None, None, "hand"), "site": (None, None, "hand")},
    "thigh": {"pos": ("hip_width", None, None), "size": ("girth_thigh", None, "thigh")},
    "shin": {"pos": (None, None, "thigh"), "size": ("girth_shin", None, "shin")},
    "foot": {"pos": (None, None, "shin"), "size": ("length", "foot", "length"),
             "gpos": (None, "foot", "length")},
}


def scale_body(root: ET.Element, body: BodySpec) -> None:
    """Scale the template catcher in ``root`` (parsed catcher.xml) in place for ``body``: positions and
    geom sizes along each segment by its length ratio, widths by the girth rule of ``segment_factors``,
    geom masses by m, the joints' armature by m l^2 and passive damping by m l^1.5. MuJoCo derives
    inertia from the shapes and masses. Nothing changes for the bundled body (every factor 1.0)."""
    f = segment_factors(body)
    if all(v == 1.0 for v in f.values()):
        return
    joint_default = root.find("default").find("joint")
    m, ln = f["mass"], f["length"]
    joint_default.set("armature", _num(float(joint_default.get("armature")) * m * ln * ln))
    joint_default.set("damping", _num(float(joint_default.get("damping")) * m * ln ** 1.5))
    for element in root.find("worldbody").iter("body"):
        rule = _SCALES[element.get("name").split(".")[0]]
        _scale_attr(element, "pos", rule["pos"], f)
        for geom in element.findall("geom"):
            geom.set("mass", _num(float(geom.get("mass")) * m))
            if geom.get("fromto") is not None:
                along = f[rule["size"][2]]
                geom.set("fromto", " ".join(_num(float(v) * along) for v in geom.get("fromto").split()))
                geom.set("size", _num(float(geom.get("size")) * f[rule["size"][0]]))
            else:
                _scale_attr(geom, "size", rule["size"], f)
                _scale_attr(geom, "pos", rule.get("gpos", (None,) * 3), f)
        for site in element.findall("site"):
            _scale_attr(site, "pos", rule["site"], f)


def _scale_attr(element: ET.Element, attr: str, axes: tuple, f: dict) -> None:
    """Multiply the numbers of ``element``'s ``attr`` by the factors named in ``axes`` (None: keep)."""
    text = element.get(attr)
    if text is None:
        return
    values = [float(v) for v in text.split()]
    element.set(attr, " ".join(_num(v * f[a]) if a else _num(v) for v, a in zip(values, axes)))


def _num(value: float) -> str:
    """A number as MJCF text, exactly (the shortest text that reads back as the same double)."""
    return repr(float(value))


def load_model(ball: BallSpec = BallSpec(), body: BodySpec = BodySpec.bundled()) -> mujoco.MjModel:
    """A fresh MjModel of the catcher of ``body`` and the ball (a new object each call; callers may change
    gains): a copy of the one compiled once per ball and body (copying is about five times faster than
    compiling)."""
    return copy.copy(_compiled_model(ball, body))


@functools.lru_cache(maxsize=8)
def _compiled_model(ball: BallSpec, body: BodySpec = BodySpec.bundled()) -> mujoco.MjModel:
    """The compiled model of ``ball`` and ``body``: never handed out, only copied."""
    return mujoco.MjModel.from_xml_string(model_xml(ball, body))


class Layout:
    """Named index arrays into a model of the catcher, computed once per model.

    Attributes (numpy int arrays unless said): ``hinges`` tuple of the 31 hinge names in model order;
    ``jnt`` joint ids, ``dof`` dof addresses, ``qpos`` qpos addresses, ``act`` actuator ids of those
    hinges (all shape (31,)); ``jnt_body`` the body each hinge moves (31,); ``bodies`` ids of
    BODY_NAMES (15,); ``torque_limit`` N m (31,); ``mass`` kg of the whole character.
    Groups map a name to positions in the 31-hinge order: ``leg[side]``, ``arm[side]``, ``hip[side]``,
    ``knee[side]``, ``ankle[side]``, ``waist``, ``neck``.
    ``jnt_rows``, ``qpos_rows``, ``dof_rows``, ``act_rows``: the same index sets as slices when they are
    contiguous (they are in the bundled model), so that the per-tick reads are views, not gathers.
    """

    def __init__(self, model: mujoco.MjModel):
        table = joint_table()
        names = [model.joint(i).name for i in range(model.njnt)]
        self.hinges = tuple(n for n in names if n in table)
        self.jnt = np.array([model.joint(n).id for n in self.hinges])
        self.dof = model.jnt_dofadr[self.jnt].copy()
        self.qpos = model.jnt_qposadr[self.jnt].copy()
        self.act = np.array([model.actuator(n).id for n in self.hinges])
        self.jnt_body = model.jnt_bodyid[self.jnt].copy()
        self.bodies = np.array([model.body(n).id for n in BODY_NAMES])
        self.torque_limit = model.actuator_forcerange[self.act, 1].copy()
        self.jnt_rows, self.qpos_rows = as_rows(self.jnt), as_rows(self.qpos)
        self.dof_rows, self.act_rows = as_rows(self.dof), as_rows(self.act)
        self._body_ids = {model.body(i).name: i for i in range(model.nbody)}
        self.pelvis = model.body("pelvis").id
        self.ball = model.body("ball").id
        self.ball_qpos = model.joint("ball").qposadr[0]
        self.ball_dof = model.joint("ball").dofadr[0]
        self.mass = float(model.body_subtreemass[self.pelvis])
        self.hand = {s: model.body(f"hand.{s}").id for s in SIDES}
        self.foot = {s: model.body(f"foot.{s}").id for s in SIDES}
        self.palm = {s: model.site(f"palm.{s}").id for s in SIDES}
        self.grasp = {s: model.equality(f"grasp.{s}").id for s in SIDES}
        self.floor_geom = model.geom("floor").id
        self.ball_geom = model.geom("ball").id
        self.hand_geom = {s: model.geom(f"hand.{s}").id for s in SIDES}
        self.foot_geom = {s: model.geom(f"foot.{s}").id for s in SIDES}
        char = set(int(b) for b in self.bodies)
        self.char_geoms = np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] in char])

        def group(prefix: str) -> np.ndarray:
            return np.array([i for i, n in enumerate(self.hinges) if n.startswith(prefix)])

        self.hip = {s: group(f"hip.{s}") for s in SIDES}
        self.knee = {s: group(f"knee.{s}") for s in SIDES}
        self.ankle = {s: group(f"ankle.{s}") for s in SIDES}
        self.leg = {s: np.concatenate([self.hip[s], self.knee[s], self.ankle[s]]) for s in SIDES}
        self.arm = {s: np.concatenate([group(f"shoulder.{s}"), group(f"elbow.{s}"), group(f"wrist.{s}")])
                    for s in SIDES}
        self.waist = group("waist")
        self.neck = group("neck")

    def model_body(self, name: str) -> int:
        """Body id by name."""
        return self._body_ids[name]

    def index(self, hinge: str) -> int:
        """Position of a hinge name in the 31-hinge order."""
        return self.hinges.index(hinge)


def as_rows(ids: np.ndarray) -> slice | np.ndarray:
    """``ids`` (n,) as a slice if they are consecutive (indexing with it is a cheap view), else unchanged."""
    ids = np.asarray(ids)
    if len(ids) and np.array_equal(ids, np.arange(ids[0], ids[0] + len(ids))):
        return slice(int(ids[0]), int(ids[0]) + len(ids))
    return ids


PARENT = {
    "pelvis": None, "torso": "pelvis", "head": "torso",
    "upper_arm.L": "torso", "forearm.L": "upper_arm.L", "hand.L": "forearm.L",
    "upper_arm.R": "torso", "forearm.R": "upper_arm.R", "hand.R": "forearm.R",
    "thigh.L": "pelvis", "shin.L": "thigh.L", "foot.L": "shin.L",
    "thigh.R": "pelvis", "shin.R": "thigh.R", "foot.R": "shin.R",
}
# Where each bone's tail lies relative to its head in the rest pose (m, catcher frame), for bodies whose
# tail is not the origin of a single child: the bundled body's, scaled by the size of the geom named in
# _TAIL_GEOM (its size along each axis over the bundled one's) for a body of another size.
_TAIL_OFFSET = {"head": (0.0, 0.0, 0.24), "hand.L": (0.0, 0.0, -0.18), "hand.R": (0.0, 0.0, -0.18),
                "foot.L": (0.0, -0.2, -0.05), "foot.R": (0.0, -0.2, -0.05)}
_TAIL_GEOM = {"head": ("head", (0, 0, 0), 0.1), "hand.L": ("hand.L", (2, 2, 2), 0.09),
              "hand.R": ("hand.R", (2, 2, 2), 0.09), "foot.L": ("foot.L", (1, 1, 2), (0.13, 0.13, 0.035)),
              "foot.R": ("foot.R", (1, 1, 2), (0.13, 0.13, 0.035))}
_TAIL_CHILD = {"pelvis": "torso", "torso": "head", "upper_arm.L": "forearm.L", "forearm.L": "hand.L",
               "upper_arm.R": "forearm.R", "forearm.R": "hand.R", "thigh.L": "shin.L", "shin.L": "foot.L",
               "thigh.R": "shin.R", "shin.R": "foot.R"}


def rest_frames(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """World position (15, 3) m and orientation (15, 4) wxyz of each body in BODY_NAMES at rest (qpos0)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    ids = [model.body(n).id for n in BODY_NAMES]
    return data.xpos[ids].copy(), data.xquat[ids].copy()


def _tail_offset(model: mujoco.MjModel, name: str) -> np.ndarray:
    """_TAIL_OFFSET of body ``name`` (3,) m, scaled for ``model``'s geom sizes (unchanged for the bundled
    body: every ratio exactly 1)."""
    geom, axes, bundled = _TAIL_GEOM[name]
    size = model.geom_size[model.geom(geom).id]
    bundled = np.broadcast_to(np.asarray(bundled, float), (3,))
    return np.array(_TAIL_OFFSET[name]) * np.array([size[a] / b for a, b in zip(axes, bundled)])


def skeleton(model: mujoco.MjModel) -> list[dict]:
    """Bones of the bundled rig: [{"name", "parent", "head": (3,), "tail": (3,)}] in BODY_NAMES order.

    Heads are the body origins (joint centres) at rest; tails point to the child joint or along the
    segment. Bone names equal body names.
    """
    pos, _ = rest_frames(model)
    at = dict(zip(BODY_NAMES, pos))
    bones = []
    for name in BODY_NAMES:
        tail = at[_TAIL_CHILD[name]] if name in _TAIL_CHILD else at[name] + _tail_offset(model, name)
        bones.append({"name": name, "parent": PARENT[name], "head": tuple(at[name]), "tail": tuple(tail)})
    return bones
