"""A small BVH reader, separate from Blender data (like io_anim_bvh's ``read_bvh``), and forward kinematics.

It checks a file *before* anything touches the scene (truncated motion, no frames, missing joints) and gives
joint world positions as plain arrays for the metrics. No bpy here.

Conventions match Blender's importer: a joint's rotation channels listed as ``Zrotation Yrotation
Xrotation`` give the local rotation Rz @ Ry @ Rx (degrees); the root's position channels give its position
directly (its OFFSET is ignored then); positions are scaled by ``scale`` and then turned by the axis
conversion (default: BVH forward -Z, up Y -> Blender Z up: (x, y, z) -> (x, -z, y)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .metrics import MIN_CATCH_FRAMES

# Y-up BVH (forward -Z, up Y) to Blender's Z-up frame, the importer's default axes.
YUP_TO_ZUP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
UNIT_PRESETS = {"CMU": 0.056444, "METRES": 1.0, "CENTIMETRES": 0.01, "INCHES": 0.0254}
_AXES = {"X": 0, "Y": 1, "Z": 2}


class BvhError(ValueError):
    """A BVH file that cannot be used; the message names the file and what is wrong or missing."""


@dataclass(frozen=True)
class BvhJoint:
    """One joint: name, parent index (-1 for the root), offset (3,) in file units from the parent,
    channels (names such as "Xposition", "Zrotation") and the column of its first channel."""

    name: str
    parent: int
    offset: tuple
    channels: tuple
    column: int


@dataclass(frozen=True)
class BvhClip:
    """A parsed BVH: joints in file order, frame_time s, motion (F, C) raw channel values, path."""

    joints: tuple
    frame_time: float
    motion: np.ndarray
    path: str = ""

    @property
    def names(self) -> tuple:
        return tuple(j.name for j in self.joints)

    @property
    def n_frames(self) -> int:
        return int(self.motion.shape[0])

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def times(self) -> np.ndarray:
        """(F,) s, clip time of each frame (frame 0 at 0 s)."""
        return np.arange(self.n_frames) * self.frame_time

    def require(self, names) -> None:
        """Raise BvhError naming every joint of ``names`` that this clip lacks, or if it has fewer frames
        than a catch needs (MIN_CATCH_FRAMES)."""
        missing = [n for n in names if n not in self.names]
        if missing:
            raise BvhError(f"{Path(self.path).name} lacks the mapped joint(s) {', '.join(missing)}; "
                           f"choose a bone map that matches it (its joints include "
                           f"{', '.join(self.names[:8])}, ...) or edit the map")
        if self.n_frames < MIN_CATCH_FRAMES:
            raise BvhError(f"{Path(self.path).name} has {self.n_frames} frame{'s' if self.n_frames != 1 else ''}; "
                           f"a catch needs at least {MIN_CATCH_FRAMES} frames: use a clip of the whole throw "
                           "and catch")

    def positions(self, names=None, *, scale: float = 1.0, axes: np.ndarray = YUP_TO_ZUP) -> np.ndarray:
        """World positions of joints: (F, J, 3) in scaled units (metres with the right ``scale``), turned
        by ``axes`` (3x3). ``names``: the joints wanted, in order (default all, file order)."""
        world_rot, world_pos = self._forward_kinematics()
        idx = list(range(len(self.joints))) if names is None else [self.names.index(n) for n in names]
        return scale * world_pos[:, idx] @ np.asarray(axes, dtype=float).T

    def _forward_kinematics(self):
        F = self.n_frames
        rot = [None] * len(self.joints)
        pos = np.zeros((F, len(self.joints), 3))
        for i, j in enumerate(self.joints):
            local_r = np.broadcast_to(np.eye(3), (F, 3, 3))
            local_p = np.broadcast_to(np.asarray(j.offset, dtype=float), (F, 3)).copy()
            for k, ch in enumerate(j.channels):
                v = self.motion[:, j.column + k]
                axis = _AXES[ch[0].upper()]
                if ch[1:].lower() == "position":
                    if k == 0 or "position" not in j.channels[k - 1].lower():
                        local_p = np.zeros((F, 3))  # position channels replace the offset
                    local_p[:, axis] = v
                else:
                    local_r = local_r @ _axis_rotation(axis, np.radians(v))
            if j.parent < 0:
                rot[i], pos[:, i] = local_r, local_p
            else:
                rot[i] = rot[j.parent] @ local_r
                pos[:, i] = pos[:, j.parent] + np.einsum("fij,fj->fi", rot[j.parent], local_p)
        return rot, pos


def _axis_rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    """(F, 3, 3) rotations by ``angle`` (F,) rad about coordinate axis 0, 1 or 2."""
    c, s = np.cos(angle), np.sin(angle)
    m = np.zeros(angle.shape + (3, 3))
    a, b = [(1, 2), (2, 0), (0, 1)][axis]
    m[:, axis, axis] = 1.0
    m[:, a, a], m[:, a, b], m[:, b, a], m[:, b, b] = c, -s, s, c
    return m


def parse_bvh(path) -> BvhClip:
    """Read and check a BVH file. Raises BvhError naming the file and the problem: not a BVH, broken
    hierarchy, no MOTION section, no frames, truncated motion (fewer frames or values than declared),
    values that are not numbers."""
    path = Path(path)
    name = path.name
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as e:
        raise BvhError(f"cannot read BVH {path}: {e.strerror or e}") from e
    lines = [ln.split() for ln in text.splitlines()]
    lines = [(n, ln) for n, ln in enumerate(lines, start=1) if ln]
    if not lines or lines[0][1][0].upper() != "HIERARCHY":
        raise BvhError(f"{name} is not a BVH file: it must start with HIERARCHY")
    joints, column, motion_line = _read_hierarchy(name, lines)
    frame_time, motion = _read_motion(name, lines, motion_line, column)
    built = tuple(BvhJoint(j["name"], j["parent"], j["offset"], j["channels"], j["column"]) for j in joints)
    return BvhClip(built, frame_time, motion, str(path))


def _read_hierarchy(name: str, lines: list) -> tuple:
    """(joints as dicts, number of channels, index in ``lines`` of the MOTION line) of the HIERARCHY.
    ``lines``: [(line number, words)] of the file's non-empty lines."""
    joints, stack, column, pending_end, i = [], [], 0, False, 1
    while i < len(lines):
        n, ln = lines[i]
        key = ln[0].upper()
        if key in ("ROOT", "JOINT"):
            if len(ln) < 2:
                raise BvhError(f"{name} line {n}: {key} without a name")
            if key == "ROOT" and joints:
                raise BvhError(f"{name} line {n}: more than one ROOT is not supported")
            parent = stack[-1] if stack else -1
            joints.append({"name": "_".join(ln[1:]), "parent": -1 if parent is None else parent,
                           "offset": (0.0, 0.0, 0.0), "channels": (), "column": column})
            pending_end = False
        elif key == "END":
            pending_end = True
        elif key == "{":
            stack.append(None if pending_end else len(joints) - 1)
        elif key == "}":
            if not stack:
                raise BvhError(f"{name} line {n}: unbalanced '}}' in the hierarchy")
            stack.pop()
            pending_end = False
        elif key == "OFFSET" and not pending_end:
            try:
                joints[-1]["offset"] = tuple(float(v) for v in ln[1:4])
            except (ValueError, IndexError):
                raise BvhError(f"{name} line {n}: OFFSET needs 3 numbers") from None
        elif key == "CHANNELS":
            joints[-1]["channels"], joints[-1]["column"] = _channels(name, n, ln), column
            column += len(joints[-1]["channels"])
        elif key == "MOTION":
            break
        i += 1
    else:
        raise BvhError(f"{name} has no MOTION section: the file is truncated after the hierarchy")
    if stack:
        raise BvhError(f"{name}: the hierarchy is not closed ({len(stack)} '{{' without '}}')")
    if not joints:
        raise BvhError(f"{name} has no joints in its HIERARCHY")
    return joints, column, i


def _channels(name: str, n: int, ln: list) -> tuple:
    """The channel names of the CHANNELS line ``ln`` (words) at line ``n``."""
    try:
        count = int(ln[1])
    except (ValueError, IndexError):
        raise BvhError(f"{name} line {n}: CHANNELS needs a count") from None
    chans = tuple(ln[2:2 + count])
    if len(chans) != count or any(c[0].upper() not in _AXES or
                                  c[1:].lower() not in ("position", "rotation") for c in chans):
        raise BvhError(f"{name} line {n}: bad CHANNELS {' '.join(ln[1:])}")
    return chans


def _read_motion(name: str, lines: list, i: int, column: int) -> tuple:
    """(frame_time s, motion (F, column)) of the MOTION section starting at ``lines[i]``."""
    n, ln = lines[i + 1] if i + 1 < len(lines) else (lines[i][0] + 1, [])
    if len(ln) != 2 or ln[0].lower() != "frames:":
        raise BvhError(f"{name} line {n}: expected 'Frames: <count>' after MOTION")
    try:
        n_declared = int(ln[1])
    except ValueError:
        raise BvhError(f"{name} line {n}: frame count {ln[1]!r} is not a whole number") from None
    n, ln = lines[i + 2] if i + 2 < len(lines) else (n + 1, [])
    if len(ln) != 3 or (ln[0].lower(), ln[1].lower()) != ("frame", "time:"):
        raise BvhError(f"{name} line {n}: expected 'Frame Time: <seconds>' after the frame count")
    try:
        frame_time = float(ln[2])
    except ValueError:
        frame_time = math.nan
    if not (math.isfinite(frame_time) and frame_time > 0):
        raise BvhError(f"{name} line {n}: frame time {ln[2]!r} must be a positive number of seconds")
    if n_declared <= 0:
        raise BvhError(f"{name} has no frames (Frames: {n_declared}); export the motion again with its frames")
    rows = lines[i + 3:]
    for k, (n, ln) in enumerate(rows):
        if len(ln) != column:
            raise BvhError(f"{name} is truncated or corrupt at line {n} (frame {k + 1} of {n_declared}): "
                           f"{len(ln)} values where the hierarchy has {column} channels")
    if len(rows) < n_declared:
        raise BvhError(f"{name} is truncated: the header declares {n_declared} frames but only {len(rows)} "
                       f"are complete ({n_declared - len(rows)} missing); use the complete file")
    try:
        motion = np.array([[float(v) for v in ln] for _, ln in rows[:n_declared]], dtype=float)
    except ValueError as e:
        raise BvhError(f"{name}: a motion value is not a number ({e})") from None
    if not np.all(np.isfinite(motion)):
        raise BvhError(f"{name}: the motion has non-finite values")
    return frame_time, motion.reshape(n_declared, column)
