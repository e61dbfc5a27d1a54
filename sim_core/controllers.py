"""Low-level controllers of thesis section 3: PD servos and Jacobian-transpose virtual forces.

Every output is a vector of joint torques on the character's 31 hinges (N m, shape (31,), in the order
of ``Layout.hinges``). Nothing here touches the root's six degrees of freedom or applies an external force:
a "virtual force" is only a way to compute hinge torques (tau = J^T F, thesis Eq. 3.2).

The PD part (thesis Eq. 3.1) runs inside MuJoCo's actuators at every physics step, with its damping
integrated implicitly; the feed-forward torques computed here are added to it through the actuator
control: force = kp (ctrl - q) - kd qdot with ctrl = q_des + tau_ff / kp, clamped to the torque limit.

For a hinge j with world axis w_j through the point a_j, moving the subtree of its body:
  - virtual force F at a point p carried by the subtree (a hand):      tau_j = w_j . ((p - a_j) x F)
  - anti-gravity of that subtree (mass m_s, centre c_s):               tau_j = -w_j . ((c_s - a_j) x m_s g)
  - virtual force F on the whole-body COM c with the foot as the base: the rest of the body turns about
    the hinge the other way, so tau_j = -(M/M) w_j . ((c - a_j) x F) + (m_s/M) w_j . ((c_s - a_j) x F).
"""

from __future__ import annotations

import mujoco
import numpy as np

from .model import Layout

_I1, _I2 = [1, 2, 0], [2, 0, 1]


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product a_i x b_i of (n, 3) arrays (b may be (3,)); cheaper than np.cross here."""
    b = np.asarray(b)
    if b.ndim == 1:
        return a[:, _I1] * b[_I2] - a[:, _I2] * b[_I1]
    return a[:, _I1] * b[:, _I2] - a[:, _I2] * b[:, _I1]


def hinge_mask(layout: Layout, hinges) -> np.ndarray:
    """(31,) 1.0 on ``hinges`` (positions in the 31-hinge order), 0.0 elsewhere."""
    m = np.zeros(len(layout.hinges))
    m[hinges] = 1.0
    return m


class Kinematics:
    """The per-tick quantities the controllers need, read once from ``data`` after kinematics are current.

    axis (31, 3) world hinge axes; anchor (31, 3) m hinge points; sub_mass (31,) kg of the subtree each
    hinge moves; com (3,) m and com_vel (3,) m/s of the character; q, qd (31,) hinge angles rad, rates
    rad/s. Lever matrices, so that a torque is one product with a force F (3,) N:
    lever_com (31, 3) = w_j x (c - a_j) and lever_sub (31, 3) = w_j x (c_s - a_j), giving
    w_j . ((c - a_j) x F) = lever_com[j] . F.
    """

    def __init__(self, model: mujoco.MjModel, layout: Layout):
        self.model, self.layout = model, layout
        self.sub_mass = model.body_subtreemass[layout.jnt_body].copy()
        self.sub_share = self.sub_mass / layout.mass
        self.gravity = model.opt.gravity.copy()          # (3,) m/s^2
        # Flat indices that gather, from an (n, 3) array of MuJoCo's, rows of the hinges as the columns
        # of a (6, 31) array [x y z x y z]: its row windows 1:4 and 2:5 are the components rotated by one
        # and by two, so a cross product is two products and a difference of contiguous rows.
        self.jnt6 = rows6(layout.jnt)
        # the whole-body COM (the pelvis's subtree COM) for every hinge, then each hinge's subtree COM
        self.com_sub6 = np.stack([rows6(np.full(len(layout.jnt), layout.pelvis)), rows6(layout.jnt_body)])
        self._data = None                                # the MjData whose arrays ``_views`` holds
        self._axis6, self._anchor6 = np.empty((6, len(layout.jnt))), np.empty((6, len(layout.jnt)))
        self._axis_1, self._axis_2 = self._axis6[1:4], self._axis6[2:5]   # its windows, views kept
        self._point6 = np.empty((6, 1))                  # one point as [x y z x y z] (``levers``)

    def _bind(self, data: mujoco.MjData) -> None:
        """Keep views of the arrays of ``data`` that ``update`` reads (MjData's arrays do not move)."""
        self._data = data
        self._views = (data.xaxis, data.xanchor, data.xaxis.ravel(), data.xanchor.ravel(),
                       data.subtree_com, data.subtree_com.ravel(), data.subtree_linvel, data.qpos, data.qvel)

    def update(self, data: mujoco.MjData) -> "Kinematics":
        """Read this tick's quantities (see the class docstring) from ``data``; returns self."""
        L = self.layout
        if data is not self._data:
            self._bind(data)
        xaxis, xanchor, xaxis_flat, xanchor_flat, subtree_com, com_flat, subtree_linvel, qpos, qvel = self._views
        self.axis = xaxis[L.jnt_rows].copy()
        self.anchor = xanchor[L.jnt_rows].copy()
        xaxis_flat.take(self.jnt6, out=self._axis6)
        xanchor_flat.take(self.jnt6, out=self._anchor6)
        mujoco.mj_subtreeVel(self.model, data)
        self.com = subtree_com[L.pelvis].copy()
        self.com_vel = subtree_linvel[L.pelvis].copy()
        self.lever_com, self.lever_sub = self.levers6(com_flat.take(self.com_sub6))
        self.q = qpos[L.qpos_rows].copy()
        self.qd = qvel[L.dof_rows].copy()
        return self

    def levers(self, point: np.ndarray) -> np.ndarray:
        """Lever rows (31, 3) w_j x (p - a_j) for a point ``point`` (3,) m, so that
        w_j . ((p - a_j) x F) = levers[j] . F."""
        point6 = self._point6
        point6[:3, 0] = point
        point6[3:, 0] = point
        return self.levers6(point6)

    def levers6(self, points6: np.ndarray) -> np.ndarray:
        """Lever rows (31, 3) w_j x (p_j - a_j) for points p_j given as ``points6`` (6, 31) m, rows
        [x y z x y z] (see ``rows6``), or (6, 1) for one point; (k, 6, 31) gives k of them. The same
        numbers as ``cross_rows``, and the same (column-major) layout, so that matrix products with them
        round the same way."""
        rel = points6 - self._anchor6
        if rel.ndim == 3:
            lever = self._axis_1 * rel[:, 2:5] - self._axis_2 * rel[:, 1:4]
            return tuple(m.T for m in lever)
        return (self._axis_1 * rel[2:5] - self._axis_2 * rel[1:4]).T

    def lever_z(self, points_xy: np.ndarray) -> np.ndarray:
        """The z column (31,) of ``levers6`` for points p_j given by their x and y rows ``points_xy``
        (2, 31) m: w_j . ((p_j - a_j) x z), the torque per newton of a vertical force at p_j."""
        rx, ry = points_xy - self._anchor6[:2]
        return self._axis6[0] * ry - self._axis6[1] * rx


def rows6(ids: np.ndarray) -> np.ndarray:
    """Flat indices (6, k) into a C-ordered (n, 3) array that gather its rows ``ids`` (k,) as columns
    [x y z x y z] (``a.ravel().take(rows6(ids))``)."""
    return np.asarray(ids)[None, :] * 3 + np.array([0, 1, 2, 0, 1, 2])[:, None]


def anti_gravity(kin: Kinematics) -> np.ndarray:
    """Torques that cancel gravity on every segment, each hinge holding the subtree it carries (thesis 3.2.3):
    tau_j = -w_j . ((c_s - a_j) x m_s g)."""
    return -kin.sub_mass * (kin.lever_sub @ kin.gravity)


def com_force(kin: Kinematics, force: np.ndarray, hinges: np.ndarray) -> np.ndarray:
    """Torques on ``hinges`` (a stance leg chain) realising virtual force ``force`` (3,) N on the COM,
    with the stance foot as the fixed base of the chain (thesis 3.2.4, Eq. 3.6)."""
    tau = np.zeros(len(kin.axis))
    tau[hinges] = kin.sub_share[hinges] * (kin.lever_sub[hinges] @ force) - kin.lever_com[hinges] @ force
    return tau


def point_force(kin: Kinematics, point: np.ndarray, force: np.ndarray, hinges: np.ndarray) -> np.ndarray:
    """Torques on ``hinges`` realising virtual force ``force`` (3,) N at ``point`` (3,) m carried by the
    chain's end (a hand: thesis 3.2.5, Eq. 3.7)."""
    tau = np.zeros(len(kin.axis))
    tau[hinges] = cross_rows(kin.axis[hinges], point - kin.anchor[hinges]) @ force
    return tau


def world_torque(kin: Kinematics, torque: np.ndarray, hinges: np.ndarray) -> np.ndarray:
    """Hinge torques on ``hinges`` (one joint's 1-3 hinges) whose combined torque on the child is close to
    the world torque vector ``torque`` (3,) N m (J^T of the angular velocity: tau_j = w_j . T)."""
    tau = np.zeros(len(kin.axis))
    tau[hinges] = kin.axis[hinges] @ torque
    return tau


def orientation_error(q_target: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) rad, world frame, that turns orientation ``q`` into ``q_target`` (wxyz)."""
    q_inv = np.empty(4)
    mujoco.mju_negQuat(q_inv, q)
    dq = np.empty(4)
    mujoco.mju_mulQuat(dq, q_target, q_inv)
    if dq[0] < 0:
        np.negative(dq, out=dq)
    err = np.empty(3)
    mujoco.mju_quat2Vel(err, dq, 1.0)
    return err


class Servo:
    """Writes PD targets, gains and feed-forward torques into the character's actuators.

    kp (31,) N m/rad and kd (31,) N m s/rad; ``command(q_des, tau_ff)`` sets each actuator so that its
    force is kp (q_des - q) - kd qdot + tau_ff, clamped to the hinge's torque limit by MuJoCo.
    """

    def __init__(self, model: mujoco.MjModel, layout: Layout):
        self.model, self.layout = model, layout
        self.kp = np.ones(len(layout.hinges))
        self.kd = np.ones(len(layout.hinges))

    def set_gains(self, kp: np.ndarray, kd: np.ndarray) -> None:
        """Install per-hinge gains (31,) into the model's actuators (kp > 0 required)."""
        act = self.layout.act
        self.kp, self.kd = np.asarray(kp, float).copy(), np.asarray(kd, float).copy()
        self.model.actuator_gainprm[act, 0] = self.kp
        self.model.actuator_biasprm[act, 1] = -self.kp
        self.model.actuator_biasprm[act, 2] = -self.kd

    def command(self, data: mujoco.MjData, q_des: np.ndarray, tau_ff: np.ndarray) -> None:
        data.ctrl[self.layout.act] = q_des + tau_ff / self.kp
