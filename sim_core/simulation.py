"""The one simulation loop of the catcher: model and data, the settled standing state, stepping, output
frames, the honesty measures, the fall rule and divergence.

A ``Simulation`` holds the MuJoCo model and data of the catcher and the ball, its ``WholeBody`` controllers
and what every episode measures. ``run(episode, fps)`` steps MuJoCo at its timestep (2 ms) and runs the
controllers every ``CONTROL_EVERY`` steps (125 Hz); the PD part of every hinge servo runs inside MuJoCo at
every step. Between controller ticks MuJoCo steps on its own, in one call, or one step at a time while the
episode watches contacts. The episode (a catch, ``episode.Episode``; a walk or stand, ``walking.Walk``;
the settle of ``standing_state``) decides through these calls:

    control(t)      one controller tick at ``t`` s: choose a Command and pass it to ``Simulation.tick``
    after_step()    after each physics step taken singly (contacts, the grasp)
    watching()      after each tick: whether to step singly up to the next one
    finished(step)  at each step boundary: whether the episode is over
    steps           the most physics steps it lasts (NEVER: no limit but its own ``finished``)
    phase           the name (one of result.PHASES) recorded with each output frame

Every episode is held to the same checks: the largest external force on the character (must be 0; a test
push is left out and reported by the walk), the largest share of a hinge's torque limit used, the one fall
rule (``fall_reason``) and divergence: a MuJoCo bad-state warning or a non-finite state ends the run at
once, with the data put back to the last state checked sound.
"""

from __future__ import annotations

import contextlib
import functools
import json
import math

import mujoco
import numpy as np

from .bodyspec import BodySpec, scaled_gains
from .model import BallSpec, Layout, as_rows, load_model
from .result import PHASES
from .skills import Command, WholeBody, load_gains

CONTROL_EVERY = 4          # physics steps per controller tick
SETTLE_SECONDS = 1.5       # standing settle before an episode (cached per ball and gains)
FALL_PELVIS_HEIGHT = 0.6   # m, a pelvis lower than this has fallen (the bundled body; times l for others)
FALL_CHECK_TICKS = 2       # the fall rule is checked every this many controller ticks (16 ms)
NEVER = 1 << 62            # a step count never reached: no frames, or no step limit
BAD_STATE = {              # MuJoCo warnings that mean the simulated state is no longer physical
    mujoco.mjtWarning.mjWARN_BADQACC: "MuJoCo found a non-finite acceleration",
    mujoco.mjtWarning.mjWARN_BADQVEL: "MuJoCo found a non-finite velocity",
    mujoco.mjtWarning.mjWARN_BADQPOS: "MuJoCo found a non-finite position",
    mujoco.mjtWarning.mjWARN_BADCTRL: "MuJoCo found a non-finite control",
}


def _quiet(message: str) -> None:
    """MuJoCo's warning handler while a Simulation runs: its default prints the warning and appends it to
    MUJOCO_LOG.TXT in the working folder; a run reports bad states itself (``Simulation.diverged``)."""


@contextlib.contextmanager
def quiet_mujoco():
    """Within the block MuJoCo's warnings go to ``_quiet``; the handler before it is restored after."""
    previous = mujoco.get_mju_user_warning()
    if previous is _quiet:
        yield
        return
    mujoco.set_mju_user_warning(_quiet)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


def park_ball(data: mujoco.MjData, layout: Layout) -> None:
    """Put the ball out of the way, at rest on the floor far behind the catcher."""
    a, d = layout.ball_qpos, layout.ball_dof
    data.qpos[a:a + 7] = [0.0, 50.0, 0.2, 1.0, 0.0, 0.0, 0.0]
    data.qvel[d:d + 6] = 0.0


def standing_state(ball: BallSpec, gains: dict | None = None, ready: bool = False,
                   body: BodySpec = BodySpec.bundled()) -> tuple[np.ndarray, np.ndarray, float]:
    """qpos, qvel and COM height m of the catcher of ``body`` after settling in the standing pose (ball
    parked); ``ready``: in the ready stance of a catch (``WholeBody``). ``gains``: already scaled for
    ``body`` (bodyspec.scaled_gains; None: the gains file's, scaled here)."""
    if gains is None:
        gains = scaled_gains(load_gains(), body)
    return _standing_state(ball, json.dumps(gains, sort_keys=True), ready, body)


@functools.lru_cache(maxsize=8)
def _standing_state(ball: BallSpec, gains_json: str, ready: bool, body: BodySpec
                    ) -> tuple[np.ndarray, np.ndarray, float]:
    sim = Simulation(ball, json.loads(gains_json), ready, settled=False, body=body)
    model, data, layout, body = sim.model, sim.data, sim.layout, sim.body
    data.qpos[layout.qpos] = body.q_stand
    data.qpos[2] = body.facts.standing_pelvis_height(body.gains["stand"]["knee_bend_deg"])
    park_ball(data, layout)
    mujoco.mj_forward(model, data)
    sim.run(Settle(sim, int(SETTLE_SECONDS / model.opt.timestep)))
    park_ball(data, layout)
    return data.qpos.copy(), data.qvel.copy(), float(data.subtree_com[layout.pelvis][2])


class Settle:
    """The episode of ``standing_state``: stand with the default Command for ``steps`` physics steps."""

    phase = "ready"

    def __init__(self, sim: "Simulation", steps: int):
        self.sim, self.steps = sim, steps

    def control(self, t: float) -> None:
        self.sim.tick(Command())

    def after_step(self) -> None:
        pass

    def watching(self) -> bool:
        return False

    def finished(self, step: int) -> bool:
        return False


class Simulation:
    """The catcher and the ball in MuJoCo, their controllers and the checks every episode is held to.

    ``body``: the catcher's bodyspec.BodySpec (``gains`` already scaled for it).
    ``settled``: start from the cached settled standing state (``standing_state``) with the ball parked;
    otherwise from the model's rest pose. After ``run``: frames [(t s, body positions (15, 3) m, body
    quaternions (15, 4), ball position (3,) m, phase index)], max_external N (the largest external force
    on the character), max_torque_fraction, slips (m, one per step taken), fell_at s and fall_reason,
    diverged_at s and diverged_reason (None and "" while they did not happen).
    """

    def __init__(self, ball: BallSpec, gains: dict, ready: bool, settled: bool = True,
                 body: BodySpec = BodySpec.bundled()):
        self.model = load_model(ball, body)
        self.data = mujoco.MjData(self.model)
        self.layout = L = Layout(self.model)
        self.body = WholeBody(self.model, L, gains, ready, body)
        if settled:
            qpos, qvel, com_height = standing_state(ball, gains, ready, body)
            self.data.qpos[:], self.data.qvel[:] = qpos, qvel
            self.body.standing_com_height = com_height
        self.fall_height = FALL_PELVIS_HEIGHT * body.scale      # m
        self.push = None                  # (force (3,) N, start s, duration s) at the torso, or None
        self.torso = L.model_body("torso")
        self.inverse_limit = 1.0 / self.model.actuator_forcerange[:, 1]      # actuators are the hinges
        self.falls_on = np.zeros(self.model.ngeom, bool)   # geoms that mean a fall when on the floor
        self.falls_on[L.char_geoms] = True
        self.falls_on[[L.foot_geom["L"], L.foot_geom["R"]]] = False
        self.frames, self.planted, self.slips = [], {}, []   # planted: track_slip's scratch
        self.max_external, self.max_torque_fraction = 0.0, 0.0
        self.fell_at, self.fall_reason = None, ""
        self.diverged_at, self.diverged_reason = None, ""
        self.ticks = 0
        self._sound = (self.data.qpos.copy(), self.data.qvel.copy(), self.data.time)
        self._counts = self.data.warning.number                      # (mjNWARNING,) live view
        self._bad = as_rows(np.array(list(BAD_STATE), int))           # the BAD_STATE rows of it
        d = self.data                                                 # live views read at every tick
        self._xfrc, self._qfrc, self._actuator_force = d.xfrc_applied, d.qfrc_applied, d.actuator_force
        self._state = (d.qpos, d.qvel, d.qacc)

    def run(self, episode, fps: float | None = None) -> None:
        """Step until ``episode.finished``, recording an output frame at the step nearest each multiple of
        1 / ``fps`` s (None: no frames). MuJoCo's own warnings are kept quiet meanwhile (``quiet_mujoco``).
        """
        m = self.model
        frame_step = (lambda f: NEVER) if fps is None else (                   # noqa: E731
            lambda f: int(round(f / fps / m.opt.timestep)))
        with quiet_mujoco():
            step = self.step_until_finished(episode, frame_step)
            if self.diverged_at is None:
                self.diverged(step, final=True)

    def step_until_finished(self, episode, frame_step) -> int:
        """The loop of ``run``: ``frame_step(f)`` is the physics step of output frame ``f``. Returns the
        steps taken."""
        m, d = self.model, self.data
        next_frame, step, close = 0, 0, False
        next_record = frame_step(0)
        while not self.diverged(step):
            if step == next_record:
                self.record(PHASES.index(episode.phase))
                next_frame += 1
                next_record = frame_step(next_frame)
            if step >= episode.steps or episode.finished(step):
                break
            if self.push is not None:
                self.apply_push()
            if step % CONTROL_EVERY == 0:
                mujoco.mj_step1(m, d)
                episode.control(d.time)
                mujoco.mj_step2(m, d)
                step += 1
                episode.after_step()
                close = episode.watching() or self.push is not None   # once a tick
                continue
            chunk = 1 if close else min(CONTROL_EVERY - step % CONTROL_EVERY, next_record - step,
                                        episode.steps - step)
            mujoco.mj_step(m, d, chunk)
            step += chunk
            if chunk == 1:
                episode.after_step()
        return step

    def tick(self, command: Command) -> None:
        """One controller tick: the controls of ``command``, stance slip, the honesty measures and, every
        FALL_CHECK_TICKS ticks until it falls, the fall rule."""
        d = self.data
        self.body.step(d, command)
        self.body.track_slip(d, self.planted, self.slips)
        self.measure()
        self.ticks += 1
        if self.fell_at is None and self.ticks % FALL_CHECK_TICKS == 0:
            reason = self.fall_check()
            if reason:
                self.fell_at, self.fall_reason = d.time, reason

    def fall_check(self) -> str:
        """The fall rule: why the character has fallen ("" if it has not): the pelvis lower than
        ``fall_height`` (FALL_PELVIS_HEIGHT times the body's length ratio), or a body other than the feet on
        the floor."""
        d, L = self.data, self.layout
        if d.xpos[L.pelvis][2] < self.fall_height:
            return f"the pelvis dropped below {self.fall_height:.3g} m"
        floor = L.floor_geom
        for a, b in d.contact.geom[:d.ncon].tolist():
            other = b if a == floor else a if b == floor else -1
            if other >= 0 and self.falls_on[other]:
                return f"the {self.model.geom(other).name} touched the ground"
        return ""

    def measure(self) -> None:
        """Honesty bookkeeping: external forces on the character (must stay 0; the test push left out)
        and the largest share of a torque limit used."""
        xfrc_applied, qfrc_applied = self._xfrc, self._qfrc
        if self.push is not None or np.count_nonzero(xfrc_applied) or np.count_nonzero(qfrc_applied):
            xfrc = xfrc_applied[self.layout.bodies]
            if self.push is not None:
                xfrc[list(self.layout.bodies).index(self.torso)] = 0.0
            external = max(float(np.abs(xfrc).max()), float(np.abs(qfrc_applied).max()))
            self.max_external = max(self.max_external, external)
        fraction = float(np.maximum.reduce(np.abs(self._actuator_force) * self.inverse_limit))
        self.max_torque_fraction = max(self.max_torque_fraction, fraction)

    def apply_push(self) -> None:
        """The test push at the torso while its time lasts, nothing after."""
        force, start, duration = self.push
        self.data.xfrc_applied[self.torso, :3] = force if start <= self.data.time < start + duration else 0.0

    def diverged(self, step: int, final: bool = False) -> bool:
        """Whether the simulation has diverged by ``step``: a BAD_STATE warning (MuJoCo checks the state
        at every step), or, at controller ticks and at the end (``final``), a non-finite or huge qpos, qvel
        or qacc. If so, notes when and why and puts the data back to the last state checked sound (the
        last tick's)."""
        d = self.data
        if any(self._counts[self._bad].tolist()):                    # plain ints: cheaper than ndarray.any
            what = next(words for warning, words in BAD_STATE.items() if self._counts[warning])
            return self.restore(step, what)
        if not (final or step % CONTROL_EVERY == 0):
            return False
        q, v, a = self._state
        if not math.isfinite(float(q @ q) + float(v @ v) + float(a @ a)):
            return self.restore(step, "the state became non-finite")
        qpos, qvel, _ = self._sound
        qpos[:], qvel[:] = q, v
        self._sound = (qpos, qvel, d.time)
        return False

    def restore(self, step: int, what: str) -> bool:
        """Note a divergence at ``step`` because of ``what`` and put the data back to the last sound state;
        returns True."""
        d = self.data
        t = step * self.model.opt.timestep
        self.diverged_at = t
        self.diverged_reason = f"the simulation diverged at t = {t:.3f} s ({what})"
        qpos, qvel, d.time = self._sound
        d.qpos[:], d.qvel[:] = qpos, qvel
        d.xfrc_applied[:] = 0.0
        mujoco.mj_forward(self.model, d)
        return True

    def record(self, phase: int) -> None:
        """Append one output frame (see the class docstring)."""
        d, L = self.data, self.layout
        self.frames.append((d.time, d.xpos[L.bodies].copy(), d.xquat[L.bodies].copy(),
                            d.qpos[L.ball_qpos:L.ball_qpos + 3].copy(), phase))

    def frame_arrays(self) -> tuple[np.ndarray, ...]:
        """The recorded frames as arrays: times (F,) s, body_pos (F, 15, 3) m, body_quat (F, 15, 4),
        ball_pos (F, 3) m, phase (F,) uint8."""
        times, pos, quat, ball, phase = (np.array(x) for x in zip(*self.frames))
        return times, pos, quat, ball, phase.astype(np.uint8)
