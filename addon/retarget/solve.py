"""Retargeting math: the simulated catcher's motion -> poses of another rig's mapped bones. No bpy here.

Everything is in the *catcher frame* of the target rig (metres, Z up, the rig facing -Y with its left side
+X, the floor at z = 0; see ``apply.catcher_frame``), where the simulation also ran. Arrays are numpy;
rotations are 3x3 matrices, quaternions (w, x, y, z). Body order is ``BODY_NAMES``.

Per frame t and simulated body b (world orientation Q_b(t), rest orientation Q0_b), with the target bone's
rest matrix T_b (rotation part, catcher frame, the bone's own roll included):

    A_b          rest alignment: the shortest rotation taking the catcher's rest segment direction onto
                 the target's (arms down vs. a T or A pose); identity for pelvis, torso and head
    M_b(t)     = Q_b(t) @ Q0_b^-1 @ A_b^-1 @ T_b           (target bone's world rotation)

so at the catcher's rest pose the target bone lies along the catcher's segment with its own roll, and
every world rotation of the body is passed on to the bone (``M_t = M_s @ R_s^-1 @ R_t`` of the notes, with
the rest pose of the source brought to the target's posture first). The root (pelvis) translation is
scaled by the leg-length ratio s = target leg / catcher leg: p_root(t) = s p_pelvis(t) + Q_pelvis(t)
Q0_pelvis^-1 (P_root - s P0_pelvis). The other joints follow from the rotations and the target's own bone
offsets. Two contact fixes follow, as two-bone analytic IK on the rig's proportions (knee and elbow bend
in the plane of the rotated chain; foot and hand keep their world rotation):

- feet: each ankle goes to P_ankle + s (p_ankle(t) - P0_ankle), so a planted catcher foot stays planted;
- catching hand(s): from the start of the reaching phase to the catch the wrist blends from its rotated
  position to the catcher's wrist shifted towards the ball by one minus the hand-length ratio
  (``RetargetOptions.hand_ratio``), so the ball sits in the rig's hand where it sat in the catcher's.
  When the catch was simulated with another body than the rig's own and the rig's arm is too short for
  that goal, the torso leans towards it about the waist first (at most 30 degrees,
  ``RetargetOptions.reach_assist``): that lean is kinematic, so a body built from the rig (``measure``)
  is retargeted without it. A missed ball is not chased.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...sim_core.model import BODY_NAMES, PARENT
from ...sim_core.rotations import quat_to_matrix

INDEX = {name: i for i, name in enumerate(BODY_NAMES)}
CHILD = {"pelvis": "torso", "torso": "head", "upper_arm.L": "forearm.L", "forearm.L": "hand.L",
         "upper_arm.R": "forearm.R", "forearm.R": "hand.R", "thigh.L": "shin.L", "shin.L": "foot.L",
         "thigh.R": "shin.R", "shin.R": "foot.R"}
LIMBS = tuple(n for n in BODY_NAMES if n not in ("pelvis", "torso", "head"))
LEGS = {"L": ("thigh.L", "shin.L", "foot.L"), "R": ("thigh.R", "shin.R", "foot.R")}
ARMS = {"L": ("upper_arm.L", "forearm.L", "hand.L"), "R": ("upper_arm.R", "forearm.R", "hand.R")}
FORWARD = np.array([0.0, -1.0, 0.0])   # the catcher faces -Y


@dataclass(frozen=True)
class RetargetOptions:
    """How the motion is carried over.

    root_scale: factor on the root translation (None: the leg-length ratio target / catcher).
    align_rest: bring the catcher's rest posture to the rig's (arms down vs. T/A pose) per limb.
    pin_feet: leg IK so the rig's ankles follow the catcher's (scaled), keeping planted feet planted.
    hand_to_ball: arm IK on the catching hand(s) so the ball ends in the rig's palm.
    reach_assist: lean the torso where the rig's arm is too short for the hand's goal (``reach_assist``);
    only for a catch simulated with another body than the rig's (a body built from the rig has its reach,
    so no lean is added).
    hand_ratio: the rig's hand length over the simulated hand's, which moves the wrist goal towards the
    ball by (1 - hand_ratio) of the wrist-to-ball offset (None: from the bones, the hand bone's own length
    over the catcher's hand bone; a body built from the rig passes its measured hand over the body's, 1
    when the body took the rig's hand).
    """

    root_scale: float | None = None
    align_rest: bool = True
    pin_feet: bool = True
    hand_to_ball: bool = True
    reach_assist: bool = True
    hand_ratio: float | None = None


@dataclass(frozen=True)
class RigRest:
    """Rest pose of the target's mapped bones in the catcher frame, rows in BODY_NAMES order.

    matrices: (15, 4, 4) bone rest matrices (orthonormal rotation, head position in m): the rotations
    and rolls the retargeting starts from.
    tails: (15, 3) m bone tails at rest.
    pose: optional (15, 4, 4) matrices of the mapped bones with their own channels at rest but the
    unmapped bones as they are posed now (spine segments, hip joints, a moved root control...). Joint
    offsets are taken from it, because unmapped bones keep their pose in the take. Default: ``matrices``.
    """

    matrices: np.ndarray
    tails: np.ndarray
    pose: np.ndarray | None = None

    @property
    def heads(self) -> np.ndarray:
        """(15, 3) joint positions the retargeting starts from (the reference pose)."""
        return (self.matrices if self.pose is None else self.pose)[:, :3, 3]

    @property
    def rest_heads(self) -> np.ndarray:
        return self.matrices[:, :3, 3]

    @property
    def rotations(self) -> np.ndarray:
        return self.matrices[:, :3, :3]

    @property
    def pose_rotations(self) -> np.ndarray:
        return (self.matrices if self.pose is None else self.pose)[:, :3, :3]


@dataclass
class Retargeted:
    """Poses of the mapped bones: rotations (F, 15, 3, 3) and heads (F, 15, 3) m, catcher frame."""

    rotations: np.ndarray
    heads: np.ndarray
    scale: float
    hand_weight: np.ndarray   # (F,) blend of the hand-to-ball IK (0: rotations only, 1: at the ball)
    ik_sides: tuple           # hands moved to the ball ("L", "R")
    proportions: dict = None  # rig / catcher length ratios (see ``proportions``)
    max_lean: float = 0.0     # rad, largest torso lean added by ``reach_assist``


# ---- small vector helpers ---------------------------------------------------------------------------

def _unit(v, eps: float = 1e-12) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), eps)


def arc(a, b) -> np.ndarray:
    """(..., 3, 3): the shortest rotation taking direction ``a`` (..., 3) onto ``b`` (..., 3)."""
    a, b = np.broadcast_arrays(_unit(np.asarray(a, float)), _unit(np.asarray(b, float)))
    v = np.cross(a, b)
    c = np.sum(a * b, axis=-1)
    k = np.zeros(a.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    eye = np.broadcast_to(np.eye(3), k.shape)
    opposite = c < -1.0 + 1e-9
    r = eye + k + (k @ k) / np.maximum(1.0 + c, 1e-9)[..., None, None]
    if np.any(opposite):   # 180 degrees about any axis normal to a
        ax = np.cross(a[opposite], [1.0, 0.0, 0.0])
        bad = np.linalg.norm(ax, axis=-1) < 1e-6
        ax[bad] = np.cross(a[opposite][bad], [0.0, 1.0, 0.0])
        ax = _unit(ax)
        r[opposite] = 2.0 * ax[..., :, None] * ax[..., None, :] - np.eye(3)
    return r


def two_bone_ik(p1, p2, p3, goal, pole_hint):
    """Analytic two-bone IK, per frame.

    p1, p2, p3: (F, 3) root, middle and end joint (hip, knee, ankle); goal: (F, 3) wanted end position;
    pole_hint: (F, 3) direction the middle joint bends towards when the chain is straight.
    Returns (r1, r2): (F, 3, 3) world rotations to apply to the upper bone (about p1) and then to the
    lower bone (about the new middle joint). A goal out of reach is approached along the line to it.
    """
    l1 = np.linalg.norm(p2 - p1, axis=-1)
    l2 = np.linalg.norm(p3 - p2, axis=-1)
    d = goal - p1
    dist = np.clip(np.linalg.norm(d, axis=-1), np.abs(l1 - l2) + 1e-6, (l1 + l2) * (1.0 - 1e-6))
    u = _unit(d)
    bend = p2 - p1
    bend = bend - np.sum(bend * u, -1, keepdims=True) * u
    hint = pole_hint - np.sum(pole_hint * u, -1, keepdims=True) * u
    v = _unit(bend + 1e-3 * l1[:, None] * _unit(hint))
    cos_a = np.clip((l1 ** 2 + dist ** 2 - l2 ** 2) / (2.0 * l1 * dist), -1.0, 1.0)
    knee = p1 + l1[:, None] * (cos_a[:, None] * u + np.sqrt(1.0 - cos_a ** 2)[:, None] * v)
    end = p1 + dist[:, None] * u
    r1 = arc(p2 - p1, knee - p1)
    p3_moved = p1 + np.einsum("fij,fj->fi", r1, p3 - p1)
    r2 = arc(p3_moved - knee, end - knee)
    return r1, r2


def smoothstep(x) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


# ---- the catcher's rest pose --------------------------------------------------------------------------

def segment_directions(heads, tails) -> np.ndarray:
    """(15, 3) unit direction of each body's segment: towards the next body along the chain, else the
    bone's own tail (hands, feet, head)."""
    heads, tails = np.asarray(heads, float), np.asarray(tails, float)
    d = np.empty((len(BODY_NAMES), 3))
    for name, i in INDEX.items():
        d[i] = (heads[INDEX[CHILD[name]]] if name in CHILD else tails[i]) - heads[i]
    return _unit(d)


def leg_length(heads) -> float:
    """Mean hip-knee-ankle length (m) of the two legs, from (15, 3) joint positions."""
    heads = np.asarray(heads, float)
    total = 0.0
    for thigh, shin, foot in LEGS.values():
        total += np.linalg.norm(heads[INDEX[shin]] - heads[INDEX[thigh]])
        total += np.linalg.norm(heads[INDEX[foot]] - heads[INDEX[shin]])
    return total / 2.0


def proportions(rig_heads, source_heads) -> dict:
    """Length ratios rig / catcher: leg (hip-knee-ankle), arm (shoulder-elbow-wrist), trunk (hips to
    the base of the neck). For the follow-up that scales the simulated character to the rig."""
    def arm(h):
        return np.mean([np.linalg.norm(h[INDEX[f]] - h[INDEX[u]]) + np.linalg.norm(h[INDEX[w]] - h[INDEX[f]])
                        for u, f, w in ARMS.values()])

    def trunk(h):
        hips = (h[INDEX["thigh.L"]] + h[INDEX["thigh.R"]]) / 2.0
        return np.linalg.norm(h[INDEX["head"]] - hips)

    rig_heads, source_heads = np.asarray(rig_heads, float), np.asarray(source_heads, float)
    return {"leg": round(leg_length(rig_heads) / leg_length(source_heads), 4),
            "arm": round(float(arm(rig_heads) / arm(source_heads)), 4),
            "trunk": round(float(trunk(rig_heads) / trunk(source_heads)), 4)}


def hand_length(heads, tails, side: str) -> float:
    i = INDEX[f"hand.{side}"]
    return float(np.linalg.norm(np.asarray(tails)[i] - np.asarray(heads)[i]))


# ---- retargeting ---------------------------------------------------------------------------------------

def rest_alignment(source_dirs, rig: RigRest, *, align: bool = True) -> np.ndarray:
    """(15, 3, 3) A_b: for limbs the shortest rotation from the catcher's rest segment to the rig's."""
    a = np.broadcast_to(np.eye(3), (len(BODY_NAMES), 3, 3)).copy()
    if align:
        target_dirs = segment_directions(rig.rest_heads, rig.tails)
        for name in LIMBS:
            i = INDEX[name]
            a[i] = arc(source_dirs[i], target_dirs[i])
    return a


def forward_kinematics(rotations, root, rig: RigRest) -> np.ndarray:
    """(F, 15, 3) joint positions from bone rotations (F, 15, 3, 3), the root head (F, 3) and the rig's
    rest offsets (unmapped bones in between stay at rest relative to their mapped ancestor)."""
    heads = np.empty(rotations.shape[:2] + (3,))
    heads[:, 0] = root
    rest_rot, rest_pos = rig.pose_rotations, rig.heads
    for name in BODY_NAMES[1:]:
        i, p = INDEX[name], INDEX[PARENT[name]]
        offset = rest_rot[p].T @ (rest_pos[i] - rest_pos[p])     # in the parent bone's frame
        heads[:, i] = heads[:, p] + rotations[:, p] @ offset
    return heads


def hand_blend(result, n_frames: int) -> np.ndarray:
    """(F,) 0 before the reaching phase, easing to 1 at the catch, 1 afterwards; zeros if not caught."""
    w = np.zeros(n_frames)
    if result.outcome != "caught" or result.catch_time is None:
        return w
    t = np.asarray(result.times, float)
    start = next((p["start"] for p in result.phases if p.get("phase") == "reaching"), result.catch_time - 0.5)
    start = min(float(start), float(result.catch_time) - 1.0 / float(result.fps))
    return smoothstep((t - start) / max(float(result.catch_time) - start, 1e-6))


def catching_sides(result) -> tuple:
    if result.outcome != "caught":
        return ()
    return {"left": ("L",), "right": ("R",), "both": ("L", "R")}.get(result.strategy, ())


def retarget(result, rig: RigRest, source_tails, options: RetargetOptions = RetargetOptions()) -> Retargeted:
    """Poses of the rig's mapped bones for every frame of ``result`` (an EpisodeResult).

    rig: the rig's rest pose in its catcher frame; source_tails: (15, 3) tails of the bundled rig's bones
    at rest (``sim_core.model.skeleton``), for the direction of hands, feet and head.
    """
    names = tuple(result.body_names)
    order = [names.index(n) for n in BODY_NAMES]
    q = quat_to_matrix(np.asarray(result.body_quat, float)[:, order])        # (F, 15, 3, 3)
    q0 = quat_to_matrix(np.asarray(result.rest_quat, float)[order])          # (15, 3, 3)
    pos = np.asarray(result.body_pos, float)[:, order]                       # (F, 15, 3)
    pos0 = np.asarray(result.rest_pos, float)[order]
    n = len(pos)

    align = rest_alignment(segment_directions(pos0, source_tails), rig, align=options.align_rest)
    offset = np.einsum("bji,bkj,bkl->bil", q0, align, rig.rotations)        # Q0^T A^T T
    rot = q @ offset[None]                                                   # (F, 15, 3, 3)

    scale = float(options.root_scale) if options.root_scale else leg_length(rig.heads) / leg_length(pos0)
    pel = INDEX["pelvis"]
    v0 = q0[pel].T @ (rig.heads[pel] - scale * pos0[pel])
    root = scale * pos[:, pel] + q[:, pel] @ v0
    heads = forward_kinematics(rot, root, rig)

    def apply_ik(chain, goal, hint):
        i1, i2, i3 = (INDEX[b] for b in chain)
        r1, r2 = two_bone_ik(heads[:, i1], heads[:, i2], heads[:, i3], goal, hint)
        rot[:, i1] = r1 @ rot[:, i1]
        rot[:, i2] = r2 @ r1 @ rot[:, i2]

    if options.pin_feet:
        for thigh, shin, foot in LEGS.values():
            i = INDEX[foot]
            goal = rig.heads[i] + scale * (pos[:, i] - pos0[i])
            apply_ik((thigh, shin, foot), goal, rot[:, pel] @ (rig.rotations[pel].T @ FORWARD))
        heads = forward_kinematics(rot, root, rig)

    weight = hand_blend(result, n)
    sides = catching_sides(result) if options.hand_to_ball else ()
    catch = result.catch_frame
    torso = INDEX["torso"]
    max_lean = 0.0
    if sides and catch is not None and np.any(weight > 0):
        catch = min(int(catch), n - 1)
        ball = np.asarray(result.ball_pos, float)
        goals = {}
        for side in sides:
            i = INDEX[f"hand.{side}"]
            contact = q[catch, i].T @ (ball[catch] - pos[catch, i])          # ball in the catcher's hand
            ratio = (options.hand_ratio if options.hand_ratio is not None else
                     hand_length(rig.rest_heads, rig.tails, side) / hand_length(pos0, source_tails, side))
            at_ball = pos[:, i] + (1.0 - ratio) * (q[:, i] @ contact)
            goals[side] = heads[:, i] + weight[:, None] * (at_ball - heads[:, i])
        lean = reach_assist(heads, goals, rig) if options.reach_assist else None
        if lean is not None:
            max_lean = float(np.max(np.arccos(np.clip((np.trace(lean, axis1=1, axis2=2) - 1.0) / 2.0, -1, 1))))
            rot[:, torso] = lean @ rot[:, torso]
            heads = forward_kinematics(rot, root, rig)
        for side, goal in goals.items():
            apply_ik(ARMS[side], goal, rot[:, torso] @ (rig.rotations[torso].T @ -FORWARD))
        heads = forward_kinematics(rot, root, rig)
    return Retargeted(rotations=rot, heads=heads, scale=scale, hand_weight=weight, ik_sides=tuple(sides),
                      proportions=proportions(rig.heads, pos0), max_lean=max_lean)


def axis_angle(axis, angle) -> np.ndarray:
    """(F, 3, 3) rotations by ``angle`` (F,) rad about unit ``axis`` (F, 3)."""
    k = np.zeros(axis.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -axis[..., 2], axis[..., 1], -axis[..., 0]
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = axis[..., 2], -axis[..., 1], axis[..., 0]
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


MAX_LEAN = np.radians(30.0)


def reach_assist(heads, goals: dict, rig: RigRest, *, max_lean: float = MAX_LEAN):
    """(F, 3, 3) world rotation of the torso about the waist that brings the shoulder of a catching arm
    just within reach of its wrist goal where the rig's arm is too short for it (the catcher's arm is
    longer than most rigs' relative to the body), at most ``max_lean``; None if no frame needs it.

    heads: (F, 15, 3) joints before the arm IK; goals: side -> (F, 3) wrist goals. With both hands the
    side that falls shorter decides.
    """
    waist = heads[:, INDEX["torso"]]
    best_angle, best_axis = None, None
    for side, goal in goals.items():
        upper, fore, hand = (INDEX[b] for b in ARMS[side])
        reach = 0.999 * (np.linalg.norm(rig.heads[fore] - rig.heads[upper])
                         + np.linalg.norm(rig.heads[hand] - rig.heads[fore]))
        a, g = heads[:, upper] - waist, goal - waist
        r, d = np.linalg.norm(a, axis=-1), np.linalg.norm(g, axis=-1)
        short = np.linalg.norm(goal - heads[:, upper], axis=-1) > reach
        cos_now = np.clip(np.sum(a * g, -1) / np.maximum(r * d, 1e-9), -1.0, 1.0)
        cos_need = np.clip((r ** 2 + d ** 2 - reach ** 2) / np.maximum(2.0 * r * d, 1e-9), -1.0, 1.0)
        angle = np.where(short, np.clip(np.arccos(cos_now) - np.arccos(cos_need), 0.0, max_lean), 0.0)
        axis = _unit(np.cross(a, g))
        if best_angle is None:
            best_angle, best_axis = angle, axis
        else:
            pick = angle > best_angle
            best_angle = np.where(pick, angle, best_angle)
            best_axis = np.where(pick[:, None], axis, best_axis)
    if best_angle is None or not np.any(best_angle > 0):
        return None
    return axis_angle(best_axis, best_angle)


# ---- key reduction -------------------------------------------------------------------------------------

def reduce_keys(values, tolerance: float) -> np.ndarray:
    """Indices of the keys to keep so that linear interpolation between them stays within ``tolerance``
    of every dropped key, in every column (Ramer-Douglas-Peucker on the frame index).

    values: (F,) or (F, k) sampled at consecutive frames. The first and last keys are always kept.
    """
    v = np.asarray(values, float)
    if v.ndim == 1:
        v = v[:, None]
    n = len(v)
    if n <= 2 or tolerance <= 0:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[[0, n - 1]] = True
    stack = [(0, n - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        t = (np.arange(a + 1, b) - a) / (b - a)
        line = v[a] + t[:, None] * (v[b] - v[a])
        err = np.max(np.abs(v[a + 1:b] - line), axis=1)
        k = int(np.argmax(err))
        if err[k] > tolerance:
            m = a + 1 + k
            keep[m] = True
            stack += [(a, m), (m, b)]
    return np.nonzero(keep)[0]
