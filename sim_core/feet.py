"""The catcher's feet: the box around both soles and the way they face, whether a foot is down, and how
far a stance foot slips."""

from __future__ import annotations

import math

import mujoco

from .model import SIDES, Layout

SOLE_HALF_LENGTH = 0.09   # m, how far the centre of pressure may move from the ankle along the foot,
SOLE_HALF_WIDTH = 0.035   # m, and across it, for the bundled body's feet (Feet.sole_reach scales them)
BUNDLED_SOLE_HALF = (0.045, 0.13)   # m, the bundled foot box's half width and half length


class Feet:
    """Foot geometry of one model. Within a controller tick (``begin_tick`` .. ``end_tick``) the soles'
    box and frame are computed once."""

    def __init__(self, model: mujoco.MjModel, layout: Layout):
        self.layout = layout
        self.geoms = [int(layout.foot_geom[s]) for s in SIDES]
        self.sole_half = [tuple(float(v) for v in model.geom_size[g, :2]) for g in self.geoms]  # m
        # m, along and across the foot: SOLE_HALF_LENGTH and SOLE_HALF_WIDTH in proportion to this
        # model's foot box (the same for the bundled body)
        (wide, long), (w0, l0) = self.sole_half[0], BUNDLED_SOLE_HALF
        self.sole_reach = (SOLE_HALF_LENGTH * (long / l0), SOLE_HALF_WIDTH * (wide / w0))
        self._box = None                   # the feet's box of this tick (box)
        self._frame = None                 # the feet's heading and box in their frame, this tick (frame)

    def begin_tick(self, data: mujoco.MjData) -> None:
        """Compute this tick's box once."""
        self._box = self.box(data)

    def end_tick(self) -> None:
        """Forget this tick's box and frame."""
        self._box = self._frame = None

    def over(self, data: mujoco.MjData, point, margin: float) -> bool:
        """Whether ``point`` (2,) m lies within the box around both soles' corners in the frame the feet
        face, grown by ``margin`` m. After a turn the world-aligned box of ``inside`` is much larger
        than the feet, and a walk would lean toward a target it cannot reach instead of stepping."""
        _, c, s, u0, v0, u1, v1 = self.frame(data)
        px, py = float(point[0]), float(point[1])
        u, v = c * px + s * py, -s * px + c * py
        return u0 - margin <= u <= u1 + margin and v0 - margin <= v <= v1 + margin

    def frame(self, data: mujoco.MjData) -> tuple[float, ...]:
        """(yaw, cos, sin, u_min, v_min, u_max, v_max): the mean heading rad of the two feet (0 faces -Y),
        its cosine and sine, and the box m around both soles' corners in the frame turned by it (within a
        tick, computed once)."""
        if self._frame is not None:
            return self._frame
        sin = cos = 0.0
        for side in SIDES:
            _, r1, _, _, r4, _, _, _, _ = data.xmat[self.layout.foot[side]].tolist()
            a = math.atan2(-r1, r4)
            sin, cos = sin + math.sin(a), cos + math.cos(a)
        a = math.atan2(sin, cos)
        c, s = math.cos(a), math.sin(a)
        u0 = v0 = math.inf
        u1 = v1 = -math.inf
        for g, (hx, hy) in zip(self.geoms, self.sole_half):
            r0, r1, _, r3, r4, _, _, _, _ = data.geom_xmat[g].tolist()
            gx, gy, _ = data.geom_xpos[g].tolist()
            for sx in (-hx, hx):
                for sy in (-hy, hy):
                    x, y = gx + r0 * sx + r1 * sy, gy + r3 * sx + r4 * sy
                    u, v = c * x + s * y, -s * x + c * y
                    u0, u1 = (u if u < u0 else u0), (u if u > u1 else u1)
                    v0, v1 = (v if v < v0 else v0), (v if v > v1 else v1)
        frame = (a, c, s, u0, v0, u1, v1)
        if self._box is not None:          # inside a tick
            self._frame = frame
        return frame

    def yaw(self, data: mujoco.MjData) -> float:
        """Mean heading rad of the two feet (0 faces -Y)."""
        return self.frame(data)[0]

    def box(self, data: mujoco.MjData) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) m: the horizontal box around both soles' corners."""
        xmat, xpos = data.geom_xmat, data.geom_xpos
        x0 = y0 = math.inf
        x1 = y1 = -math.inf
        for g, (hx, hy) in zip(self.geoms, self.sole_half):
            r0, r1, _, r3, r4, _, _, _, _ = xmat[g].tolist()
            cx, cy, _ = xpos[g].tolist()
            dx = abs(r0 * hx) + abs(r1 * hy)               # a box's corners reach this far from its centre
            dy = abs(r3 * hx) + abs(r4 * hy)
            x0, x1 = (cx - dx if cx - dx < x0 else x0), (cx + dx if cx + dx > x1 else x1)
            y0, y1 = (cy - dy if cy - dy < y0 else y0), (cy + dy if cy + dy > y1 else y1)
        return x0, y0, x1, y1

    def inside(self, data: mujoco.MjData, point, margin: float) -> bool:
        """Whether ``point`` (2,) m lies within the box around both soles' corners grown by ``margin`` m
        (within a tick, the box computed once)."""
        x0, y0, x1, y1 = self._box if self._box is not None else self.box(data)
        x, y = float(point[0]), float(point[1])
        return x0 - margin <= x <= x1 + margin and y0 - margin <= y <= y1 + margin

    def down(self, data: mujoco.MjData, side: str) -> bool:
        """Whether the foot of ``side`` touches the floor."""
        if data.ncon == 0:
            return False
        g, f = self.layout.foot_geom[side], self.layout.floor_geom
        return any((a == g and b == f) or (a == f and b == g) for a, b in data.contact.geom[:data.ncon].tolist())

    def track_slip(self, data: mujoco.MjData, stepper, planted: dict, slips: list) -> None:
        """During single stance of ``stepper`` (locomotion.Stepper), how far the stance foot's sole moves
        from where it first touched the floor: appends one entry (m) to ``slips`` per step and keeps its
        largest value; ``planted`` is the caller's scratch dict, empty at the start."""
        state = stepper.state
        if state not in SIDES or not self.down(data, state):
            if state not in SIDES:
                planted.clear()
            return
        foot = data.geom_xpos[self.layout.foot_geom[state]][:2].copy()
        key = (state, stepper.steps)
        if key not in planted:
            planted.clear()
            planted[key] = foot
            slips.append(0.0)
        moved = foot - planted[key]
        slips[-1] = max(slips[-1], math.sqrt(moved @ moved))         # = np.linalg.norm(moved)
