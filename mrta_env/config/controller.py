"""The controller section: gains and thresholds of the subsumption motion controller."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .checks import check, non_negative, positive
from .limits import MIN_PERIOD, at_least

# fields that are fractions of the robot's top speed or top spin rate: they must lie in (0, 1]
_FRACTIONS = ("avoid_tie", "bump_reverse_speed", "bump_turn_rate", "bump_rear_clearance",
              "evade_speed", "evade_turn_rate", "parallel_cos")
HEAD_ON_FRAMES = ("shared", "own")  # controller.head_on_frame
TIE_RULES = ("both_sides", "difference")  # controller.avoid_tie_rule
STALE_AFTER_PERIODS = 4  # controller.predict_max_age=None: pose periods (plus the latency)


@dataclass(frozen=True)
class ControllerConfig:
    """Gains and thresholds of the subsumption controller (thesis 4.1); none comes from the
    thesis, which gives no numbers: they are our documented choices.

    Goal seeking: turn rate ``heading_gain * heading_error`` (1/s), forward speed reduced by
    ``cos(heading_error)`` and within ``slow_radius`` (m) of the goal in proportion to the
    distance.

    Obstacle avoidance (Braitenberg): reacts to IR readings below ``avoid_distance`` (m); the
    turn rate is ``avoid_gain`` times the left-right activation difference times the top spin
    rate, and a difference below ``avoid_tie`` (activation, 0..1) while both front sides fire
    counts as a wall straight ahead (turn right, at half the strongest activation).
    ``avoid_tie_rule="difference"`` is the rule of earlier versions, under which the
    difference alone decided: a faint reading on one side only was a "tie" too and turned the
    robot right even when the obstacle was on its right, so a robot beside a wall on its
    right locked onto the wall at the tie's edge and followed it for good, goal seeking
    never getting control back (measured: 40 s along the east wall, away from its goal,
    in one 20-robot episode). The forward speed falls with the
    strongest front activation, to 0 at contact; when only one front side fires (no tie) it
    stays at least ``avoid_creep`` (fraction of the top speed, 0..1) so that a robot whose
    side is pressed against a teammate, and so cannot turn in place, slides clear along it
    instead of standing still (0: the rule of earlier versions, under which two robots
    pressed side to front could block each other for good). With ``avoid_goal_speed``
    (default ``True``) that one-sided speed is at most goal seeking's (above the creep
    floor): a robot whose goal lies behind it turns away from what it sees without running
    on (a tie keeps its speed: pushing into a crowd of parked robots makes them give way);
    ``False``: the rule of earlier versions, under which a robot with a teammate at the edge
    of its front beam drove on beside it at nearly full speed, away from its goal. With
    ``avoid_goal_turn`` (default ``True``) a one-sided reaction turns at least as fast as
    goal seeking would when goal seeking turns the same way, away from what the beam sees
    (turning away from it is never toward it); ``False``: the rule of earlier versions,
    under which a robot beside a wall at the edge of its front beam (activation near 0, so
    a turn rate near 0) crept along the wall at the creep speed, its goal behind it on the
    other side, goal seeking never getting control back (measured: 88 s along the south
    wall in a 20-robot lookahead episode).

    Bumper reflex: after a front-bumper contact the robot reverses at ``bump_reverse_speed``
    (fraction of the top speed) for ``bump_backoff`` (s) while turning at ``bump_turn_rate``
    (fraction of the top spin rate); it only turns while a rear IR beam reads less than
    ``bump_rear_clearance`` times ``avoid_distance``. With ``bump_flip`` (default ``True``) a
    contact that lasts through a whole back-off turns the robot the other way, and back again
    after every further ``bump_backoff`` of contact (a corner against a wall blocks the turn
    away from the bumped side); ``False``: always away from the bumped side, the rule of
    earlier versions.

    Collision prediction: watches the closest teammate within ``predict_radius`` (m); a
    collision is likely when both reach the crossing of their straight-line paths within
    ``predict_horizon`` (s) and within ``predict_window`` (s) of each other, or when a teammate
    sits within ``safety_distance`` (m) of the path ahead; evasive action drives at
    ``evade_speed`` (fraction of the top speed) turning at ``evade_turn_rate`` (fraction of the
    top spin rate). Two robots side by side count as parallel when the cosine of their heading
    difference exceeds ``parallel_cos`` (0.5: within 60 degrees). Collision prediction runs
    every ``predict_period`` (s, at least 1 ms, and a whole number >= 1 of control periods
    in a whole config; teammates' poses arrive every ``radio.pose_period`` anyway) and its
    decision holds in between. ``head_on_frame``
    is the frame in which a robot with a teammate on its path decides which side to steer
    to: ``"shared"`` (default) for an oncoming teammate the difference of the two travel
    directions, which both see alike, so that both keep right; ``"own"`` its own heading,
    the rule of earlier versions (see :class:`mrta_env.sim.controller.CollisionPrediction`).
    A teammate whose last broadcast pose is older than ``predict_max_age`` (s) is left out of
    collision prediction: robots that retired or failed stop broadcasting, and one lifted
    off the floor (``retired_robots="remove"``) is not in the way; IR avoidance and the
    bumpers still see what is physically there. ``None`` (default): four pose periods plus
    the radio's latency (:data:`STALE_AFTER_PERIODS`; 2 s with the default radio), so that
    a slower broadcast or a later delivery does not hide live teammates; a number must
    exceed ``radio.pose_period + radio.latency`` (checked with the whole config). ``inf``
    restores the rule of earlier versions (every teammate ever heard is avoided, at its last
    pose, dead-reckoned).

    Parking: a free robot that a moving teammate pushes gives way, driving ``yield_distance``
    (m) away from that teammate; a robot backing off or giving way stops within
    ``parked_within`` (m) of its parking goal and gives up after ``park_timeout`` (s); parking
    goals keep ``park_wall_margin`` (m) beyond the robot's radius from the walls.
    """

    heading_gain: float = 2.5
    slow_radius: float = 0.6
    avoid_distance: float = 0.6
    avoid_gain: float = 1.0
    avoid_tie: float = 0.1
    avoid_creep: float = 0.2
    bump_backoff: float = 0.6
    bump_reverse_speed: float = 0.5
    bump_turn_rate: float = 0.5
    bump_rear_clearance: float = 0.5
    predict_radius: float = 3.0
    predict_horizon: float = 4.0
    predict_window: float = 1.5
    safety_distance: float = 0.7
    evade_speed: float = 0.3
    evade_turn_rate: float = 0.5
    parallel_cos: float = 0.5
    yield_distance: float = 0.8
    predict_period: float = 0.2
    parked_within: float = 0.1
    park_timeout: float = 10.0
    park_wall_margin: float = 0.05
    head_on_frame: str = "shared"
    avoid_tie_rule: str = "both_sides"
    bump_flip: bool = True
    avoid_goal_speed: bool = True
    avoid_goal_turn: bool = True
    predict_max_age: float | None = None

    def prediction_age_limit(self, pose_period: float, latency: float) -> float:
        """How old (s) a teammate's last broadcast may be for collision prediction to use it,
        with broadcasts every ``pose_period`` (s) delivered after ``latency`` (s)."""
        if self.predict_max_age is not None:
            return float(self.predict_max_age)
        return STALE_AFTER_PERIODS * pose_period + latency

    def __post_init__(self) -> None:
        check(self.avoid_tie_rule in TIE_RULES,
              f"controller.avoid_tie_rule must be one of {', '.join(TIE_RULES)}, got "
              f"{self.avoid_tie_rule!r}")
        for name in ("bump_flip", "avoid_goal_speed", "avoid_goal_turn"):
            check(isinstance(getattr(self, name), bool),
                  f"controller.{name} must be True or False, got {getattr(self, name)!r}")
        check(self.head_on_frame in HEAD_ON_FRAMES,
              f"controller.head_on_frame must be one of {', '.join(HEAD_ON_FRAMES)}, got "
              f"{self.head_on_frame!r}")
        age = self.predict_max_age
        check(age is None or (isinstance(age, (int, float)) and not isinstance(age, bool)
                              and age > 0),
              f"controller.predict_max_age must be None or a time in s > 0 (inf: no limit), "
              f"got {age!r}")
        non_negative("controller.avoid_creep", self.avoid_creep)
        check(self.avoid_creep <= 1.0, "controller.avoid_creep is a fraction of the top speed "
              f"and must lie in [0, 1], got {self.avoid_creep!r}")
        for f in dataclasses.fields(self):
            if f.name not in ("head_on_frame", "avoid_tie_rule", "bump_flip",
                              "avoid_goal_speed", "avoid_goal_turn", "predict_max_age",
                              "avoid_creep"):
                positive(f"controller.{f.name}", getattr(self, f.name))
        at_least("controller.predict_period", self.predict_period, MIN_PERIOD)
        for name in _FRACTIONS:
            check(getattr(self, name) <= 1.0,
                  f"controller.{name} is a fraction and must lie in (0, 1], got "
                  f"{getattr(self, name)!r}")
