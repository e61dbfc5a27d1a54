"""The terminal reward of a catch (thesis 5.3.3) and the tests it rests on: did the hands arrive at their
interception targets before the ball passed the interception point?"""

from __future__ import annotations

ARRIVED = 0.05             # m, palms this close to their interception targets have arrived
FAILED_REWARD = -20000.0   # the reward when the ball passed before the hands arrived


class Arrival:
    """When the hands arrived, ``arrived`` (t s, d_ball m, d_com m: the ball's distance from the
    interception point and the COM's from the interception COM then), and when the ball was first seen
    past the interception point, ``passed_at`` s (None while not)."""

    def __init__(self):
        self.arrived = None
        self.passed_at = None

    def observe(self, t: float, t_ball: float, d_hand: float, d_ball: float, d_com: float,
                interception_time: float) -> None:
        """One tick before the catching phase: at ``t`` s the ball is ``t_ball`` s from its planned
        interception at ``interception_time`` s and ``d_ball`` m from the point; the palms are ``d_hand``
        m (mean) from their targets, the COM ``d_com`` m from its own."""
        if self.arrived is None and d_hand < ARRIVED and t_ball > 0:
            self.arrived = (t, d_ball, d_com)
        if self.passed_at is None and self.ball_passed(t, d_ball, interception_time):
            self.passed_at = t

    def at_contact(self, t: float, d_ball: float, d_com: float, interception_time: float) -> None:
        """A catching palm that meets the ball at the interception point has arrived, wherever its target
        was: the ball touched it before reaching the point, or within ARRIVED of it (the same tolerance as
        the palms' own arrival test). Without this a caught ball whose palm settled a few cm from its
        target would score as if the ball had passed the hands. ``t``, ``d_ball``, ``d_com``: the state at
        the start of the meet, or at contact without one (the meet draws the palm back along the path,
        past the point)."""
        if self.arrived is None and self.passed_at is None and not self.ball_passed(t, d_ball, interception_time):
            self.arrived = (t, d_ball, d_com)

    @staticmethod
    def ball_passed(t: float, d_ball: float, interception_time: float) -> bool:
        """Whether the ball has passed the interception point at time ``t`` s, ``d_ball`` m from it: its
        planned time ``interception_time`` s is over and it is more than ARRIVED away."""
        return t >= interception_time and d_ball >= ARRIVED

    def known(self) -> bool:
        """Whether the reward is known: the hands arrived or the ball passed."""
        return self.arrived is not None or self.passed_at is not None

    def reward(self) -> float:
        """-20000 if the ball passed the interception point before the hands arrived; 1000 - 200 d_com^2 -
        800 d_ball^2 (m) when the hands arrived first."""
        if self.arrived is None:
            return FAILED_REWARD
        _, d_ball, d_com = self.arrived
        return 1000.0 - 200.0 * d_com**2 - 800.0 * d_ball**2
