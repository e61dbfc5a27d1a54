"""What the controllers are asked to do at one tick: ``Command`` and the hands' ``HandTarget``."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class HandTarget:
    """Where one palm should be: pos (3,) m, vel (3,) m/s, and the virtual spring kp N/m, kd N s/m;
    normal (3,) unit vector the palm should face (None: any); max_force N, the most its virtual force may
    be (None: gains.toml [reach] max_hand_force)."""

    pos: np.ndarray
    vel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    kp: float = 300.0
    kd: float = 30.0
    normal: np.ndarray | None = None
    max_force: float | None = None


@dataclass
class Command:
    """What the skills should achieve this tick.

    com: (3,) m target COM (None: over the middle of the feet at standing height). hands: side ->
    HandTarget for the hands that reach; others rest.
    walk_to: (2,) m where the COM should end up (None: stay); the character steps there and stands.
    heading: rad, the facing to end with (0 faces -Y; None keeps the present one).
    step_to: (side, (2,) m): one step of that foot to that point, then stand (a lunge to reach farther);
    taken once per WholeBody. com_gains: (kp N/m, kd N s/m) of the standing COM force (None: the [stand]
    gains), the catching phases' own. hurry: walk with the hurried gait (gains.toml [hurry] over [walk]),
    as a catcher does on its way to the ball. speed: m/s, the walk goes no faster than this (None: the
    gait's top speed), so that a catcher with time to spare does not come early and run past.
    look_at: (point (3,) m, velocity (3,) m/s) the head turns toward (gaze.Gaze; None: it faces ahead).
    """

    com: np.ndarray | None = None
    hands: dict = field(default_factory=dict)
    walk_to: np.ndarray | None = None
    heading: float | None = None
    step_to: tuple | None = None
    com_gains: tuple | None = None
    hurry: bool = False
    speed: float | None = None
    look_at: tuple | None = None
