"""The kinematic motion model: robots drive straight to their goals at constant speed.

``motion="kinematic"`` replaces the physics, the sensors and the subsumption controller by
the motion of the allocators' planning model (the motion of :mod:`baselines.optimal` too,
whose schedules are not bound by the env's claim rule: there several robots may drive to one
task at once and only the inspections take turns, so its optimum bounds what the env can
reach from below): a robot that holds a task turns in place toward it (only when
``kinematic.turn_in_place`` is set: at the top spin rate ``RobotConfig.max_angular_speed``),
then drives along the straight line to the task's
centroid at ``kinematic.speed`` (default: the top wheel speed, 0.5 m/s) and inspects it on
arrival, for the dwell time. There are no collisions, no obstacle avoidance (obstacles are
not in the way: robots pass through them) and no sensing: IR beams read their full range,
bumpers stay open, GPS noise applies as configured. A free robot stands still (with
``discovery.enabled``, while tasks may be hidden, it explores: a straight leg to its coverage
target, see :mod:`mrta_env.sim.discovery`; it discovers a task at the exact instant its leg
enters the task's detection disc); a retired one stands still and stays out of the way
(nothing collides).

Time is continuous: :meth:`KinematicWorld.advance` jumps from event to event (a robot reaches
its task or ends its dwell, a task arrives, a pose broadcast or radio delivery is due, the
step's end, ``max_time``) with every robot moved along its leg in one vectorised update, so
events happen at their exact times, not on the control-period grid of the physics model. The
tasks, decisions, events, rewards, observations and metrics are those of the physics model:
every allocator and the learner run unchanged. Energy: the power model of
:class:`~mrta_env.config.RobotConfig` at constant speed (no acceleration terms); distance:
the straight-line length driven.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import EnvConfig
from . import fmath
from .core import World
from .dynamics import electrical_power
from .geometry import obstacle_vertices, wrap_angle
from .guards import MAX_EVENTS_AT_ONE_INSTANT, STEP_WORK_LIMIT, StalledClockError
from .records import ASSIGNED, DECISION_EVENTS, FREE, IN_PLAY, INSPECTING, Status

__all__ = ["EPS", "KinematicWorld"]

EPS = 1e-9  # s: times this close count as equal
DISCOVERY_SLACK = 1e-6  # m: a leg at its computed entry time counts as inside the disc

FEW = 4  # robots up to which legs start and end one by one (cheaper than array indexing)


class KinematicWorld(World):
    """A whole MRTA simulation in the kinematic model (see the module docstring).

    Each robot's current **leg** is its straight drive from where it stood to its task's
    centroid, after an optional turn in place: ``leg_from``, ``leg_to``, ``leg_delta`` (m),
    ``leg_t0``, ``turn_end``, ``leg_t1``, ``leg_end`` (s), ``leg_rate`` (1/s), ``heading_to``
    (rad); a robot off a leg has ``leg_t1 = inf``. ``wait_until`` (s): a robot that reached
    its task at the instant another inspection of that task began (the ideal mode, a dwell
    time of 0) begins its own then, 2 ``EPS`` later (inf: not waiting)."""

    motion = "kinematic"

    def __init__(self, cfg: EnvConfig) -> None:
        super().__init__(cfg)
        kin = cfg.kinematic
        # m/s: one speed for the team, or each robot's (team.speeds; an (m,) array)
        self.v_top: float | np.ndarray = float(kin.speed if kin.speed is not None
                                               else cfg.robot.max_wheel_speed)
        if cfg.team.speeds is not None:
            self.v_top = np.array(cfg.team.speeds, dtype=float)
        self.turns = bool(kin.turn_in_place)
        self.spin = float(cfg.robot.max_angular_speed) if self.turns else math.inf
        self.k_ir = len(cfg.sensors.ir_angles)
        # electrical power (W) driving at top speed and turning in place at the top spin rate
        drive = electrical_power(cfg.robot, np.asarray(self.v_top), np.zeros(np.shape(
            self.v_top)), np.zeros(np.shape(self.v_top)))
        self.p_drive: float | np.ndarray = (float(drive) if np.ndim(self.v_top) == 0
                                            else np.asarray(drive, dtype=float))
        self.p_turn = float(electrical_power(cfg.robot, np.array(0.0), np.array(
            float(cfg.robot.max_angular_speed)), np.array(0.0)))

    # ----------------------------------------------------------------- set-up
    def _build(self) -> None:
        m = self.m
        poses = np.asarray(self.scenario.start_poses, dtype=float).reshape(m, 3)
        self.pos = poses[:, :2].copy()
        self.angle = poses[:, 2].copy()
        self.leg_from = self.pos.copy()  # each robot's current leg: start point (m)
        self.leg_to = self.pos.copy()  # end point (m)
        self.leg_t0 = np.zeros(m)  # s: leg start
        self.turn_end = np.zeros(m)  # s: turning in place until then
        self.leg_t1 = np.full(m, np.inf)  # s: arrival at the task (inf: not driving)
        self.leg_end = np.full(m, np.inf)  # s: leg_t1 - EPS, the last instant of rolling
        self.dwell_end = np.full(m, np.inf)  # s: end of the inspection under way
        # s: a robot at its task waits until then to begin (ideal mode: an inspection of
        # that task began at the instant it arrived; one per task per instant)
        self.wait_until = np.full(m, np.inf)
        self._waiting = False  # whether some robot waits so
        self.heading_to = self.angle.copy()  # rad: heading of the leg
        self.leg_delta = np.zeros((m, 2))  # m: leg_to - leg_from
        self.leg_rate = np.zeros(m)  # 1/s: the fraction of the leg driven per second
        self._zeros = np.zeros(m)
        self._no_layer = np.zeros(m, dtype=np.int64)
        self.speed = np.zeros(m)
        self.omega = np.zeros(m)
        self.ir_readings = np.full((m, self.k_ir), float(self.cfg.sensors.ir_range))
        self.bumpers = np.zeros((m, 2), dtype=bool)
        self.layer = np.zeros(m, dtype=np.int64)
        self.gps = np.zeros((m, 3))
        self._claimed: list[int] = []  # robots that claimed since the last _after_claims
        # (t s, positions, headings, speeds) at the time of the move under way, computed with
        # the pose broadcast before it (see _broadcast_until)
        self._at_next: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None

    def _start(self) -> None:
        self._sense()
        self._radio_due()
        self._arrive()
        self._discover(DISCOVERY_SLACK)
        self._begin_coordination()
        self._coordinate()
        self._retire_finished()
        self._explore()

    # ----------------------------------------------------------------- what renders
    def true_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """True positions (m, 2) m and headings (m,) rad."""
        return self.pos, self.angle

    def ir_beams(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """No beams in the kinematic model: empty (m, 0, 2) arrays."""
        empty = np.zeros((self.m, 0, 2))
        return empty, empty.copy(), np.zeros((self.m, 0), dtype=bool)

    def obstacle_outlines(self) -> tuple[tuple[tuple[float, float], ...], ...]:
        """Vertices (m) of every obstacle (drawn, but not in the robots' way)."""
        return tuple(tuple(obstacle_vertices(ob)) for ob in self.cfg.arena.obstacles)

    @property
    def layer_names(self) -> tuple[str, ...]:
        """``stop`` (standing) and ``drive`` (on a straight leg) for :attr:`layer`."""
        return ("stop", "drive")

    # ----------------------------------------------------------------- motion hooks
    def _on_claim(self, robot: int) -> None:
        if self.discovery is not None and self.leg_t1[robot] < np.inf:
            self._stop_leg(robot)  # an explorer: its exploring leg ends here
        self._claimed.append(robot)

    def _after_claims(self) -> None:
        """Start the leg of every robot that got a task since the last call (and still holds
        it, not yet on its way)."""
        if not self._claimed:
            return
        claimed, self._claimed = self._claimed, []
        status, t1 = self.status, self.leg_t1
        starting = sorted({r for r in claimed if status[r] == ASSIGNED and t1[r] == np.inf})
        if len(starting) > FEW:
            self._start_legs(np.array(starting, dtype=np.int64))
        else:
            for robot in starting:
                self._start_leg(robot)

    def _after_inspection(self, robot: int, task: int) -> None:
        self.dwell_end[robot] = np.inf

    def _on_retire(self, robot: int) -> None:
        if self.discovery is not None and self.leg_t1[robot] < np.inf:
            self._stop_leg(robot)  # an explorer retired on its way

    def _on_fail(self, robot: int) -> None:
        self._stop_leg(robot)
        self.wait_until[robot] = np.inf

    def _after_refusal(self, robot: int, task: int) -> None:
        self._stop_leg(robot)
        self.wait_until[robot] = np.inf  # (a task that expired while it waited there)

    def _refuse_at_arrival(self, arrived: np.ndarray) -> np.ndarray:
        """Distributed mode: refuse the arrivals the task rules forbid (in index order);
        returns the robots that may inspect."""
        allowed = []
        for robot in arrived.tolist():
            task = int(self.task[robot])
            self.pos[robot] = self.leg_to[robot]
            why = self._refusal(robot, task)
            if why:
                self._refuse(robot, task, why)
            else:
                allowed.append(robot)
                self.inspected_now.setdefault(task, robot)
        return np.array(allowed, dtype=np.int64)

    def _wait_at_arrival(self, arrived: np.ndarray) -> np.ndarray:
        """Ideal mode: an arrival at a task whose inspection began at this very instant (a
        dwell time of 0, a robot already standing at the task's centroid) waits there for
        the next instant, 2 ``EPS`` later, instead of inspecting in the same instant;
        returns the robots that may inspect now."""
        now = self.inspected_now
        if not now:
            return arrived
        keep = []
        for robot in arrived.tolist():
            if now.get(int(self.task[robot]), robot) != robot:
                self._end_legs(robot)
                self.wait_until[robot] = self.time + 2 * EPS
                self._waiting = True
            else:
                keep.append(robot)
        return np.array(keep, dtype=np.int64)

    # ----------------------------------------------------------------- legs
    def _start_legs(self, starting: np.ndarray) -> None:
        """Start the legs of the ``starting`` robots (indices) toward their tasks now."""
        goal = self.board.xy[self.task[starting]]
        delta = goal - self.pos[starting]
        dist = np.hypot(delta[:, 0], delta[:, 1])
        heading = np.where(dist > 0, fmath.arctan2(delta[:, 1], delta[:, 0]), self.angle[starting])
        # the time turning in place (s): none unless kinematic.turn_in_place
        turn = (np.abs(wrap_angle(heading - self.angle[starting])) / self.spin if self.turns
                else 0.0)
        # fraction of the leg per second (1/s); 0 marks a leg of length 0 (already there)
        rate = np.where(dist > 0, self._speed(starting) / np.maximum(dist, 1e-300), 0.0)
        self._store_leg(starting, goal, delta, dist, rate, heading, turn)

    def _start_leg(self, robot: int, goal: np.ndarray | None = None) -> None:
        """:meth:`_start_legs` for one robot, on numpy scalars (the same ufuncs, so the same
        bits; a few times cheaper than indexing with an array of one); ``goal`` (2,) m: an
        explorer's target instead of its task."""
        if goal is None:
            goal = self.board.xy[self.task[robot]]
        delta = goal - self.pos[robot]
        dist = np.hypot(delta[0], delta[1])
        heading = fmath.arctan2(delta[1], delta[0]) if dist > 0 else self.angle[robot]
        turn = (np.abs(wrap_angle(heading - self.angle[robot])) / self.spin if self.turns
                else 0.0)
        rate = self._speed(robot) / np.maximum(dist, 1e-300) if dist > 0 else 0.0
        self._store_leg(robot, goal, delta, dist, rate, heading, turn)

    def _store_leg(self, which: np.ndarray | int, goal: np.ndarray, delta: np.ndarray,
                   dist: np.ndarray | float, rate: np.ndarray | float,
                   heading: np.ndarray | float, turn: np.ndarray | float) -> None:
        """Write the leg state of ``which`` (indices or one robot): from here to ``goal`` (m;
        ``delta`` = goal - here, ``dist`` its length), ``rate`` (1/s), ``heading`` (rad),
        after ``turn`` s turning in place, starting now."""
        self.leg_from[which] = self.pos[which]
        self.leg_to[which] = goal
        self.leg_delta[which] = delta
        self.leg_rate[which] = rate
        self.leg_t0[which] = self.time
        self.turn_end[which] = self.time + turn
        arrival = self.time + turn + dist / self._speed(which)
        self.leg_t1[which] = arrival
        self.leg_end[which] = arrival - EPS
        self.heading_to[which] = heading

    def _speed(self, which: np.ndarray | int) -> float | np.ndarray:
        """The top speed (m/s) of ``which`` (indices or one robot): the team's one speed, or
        theirs (``team.speeds``)."""
        return self.v_top if np.ndim(self.v_top) == 0 else self.v_top[which]

    def _stop_leg(self, robot: int) -> None:
        """``robot`` stops where it is now."""
        self.leg_from[robot] = self.pos[robot]
        self.leg_to[robot] = self.pos[robot]
        self.leg_delta[robot] = 0.0
        self.leg_t1[robot] = np.inf
        self.leg_end[robot] = np.inf
        self.dwell_end[robot] = np.inf

    def _at(self, t: float | np.ndarray, driving: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Where the ``driving`` robots' legs put every robot at time ``t`` (s): positions
        (m, 2) m, headings (m,) rad, forward speeds (m,) m/s and which robots roll (past
        their turn). Robots off a leg have ``leg_from == leg_to`` at their position and a
        zero ``leg_delta``, as has a leg of length 0: whatever fraction of the leg the clock
        gives them, they stay where they are. ``t`` may be a (k, 1) column of times: then
        the results have a leading axis of k (but for the headings without turning in
        place, which are the same at every time: (m,))."""
        turn_end = self.turn_end
        rolling = driving & (t > turn_end)
        # the fraction of the leg driven: 0 while turning, 1 from the arrival on (without
        # turning in place every leg starts at its claim, at or before t: no clip at 0)
        frac = (t - turn_end) * self.leg_rate
        if self.turns:
            frac = np.maximum(frac, 0.0)
        frac = np.minimum(frac, 1.0)
        pos = self.leg_from + self.leg_delta * frac[..., None]
        angle = np.where(rolling if self.turns else driving, self.heading_to, self.angle)
        speed = self.v_top * (rolling & (t < self.leg_end))
        return pos, angle, speed, rolling

    def _end_legs(self, robots: int | np.ndarray) -> None:
        """The ``robots`` (an index or indices) reached the ends of their legs: they stand
        there, off any leg."""
        self.pos[robots] = self.leg_to[robots]
        self.leg_from[robots] = self.leg_to[robots]
        self.leg_delta[robots] = 0.0
        self.leg_t1[robots] = np.inf
        self.leg_end[robots] = np.inf

    # ----------------------------------------------------------------- stepping
    def advance(self, until: str = "event", duration: float | None = None) -> None:
        """Jump from event to event. ``until="event"``: until a decision is due (an arrival,
        inspection or completion after which some free robot has a claimable task, or
        ``redecide_after`` seconds while a free robot has a claimable task it was not given);
        ``"duration"``: for ``duration`` seconds. Always stops when the episode finishes or
        is truncated, and after :data:`~mrta_env.sim.guards.STEP_WORK_LIMIT` events; raises
        :class:`~mrta_env.sim.guards.StalledClockError` after
        :data:`~mrta_env.sim.guards.MAX_EVENTS_AT_ONE_INSTANT` events in a row at one
        instant."""
        if not self._ready:
            raise RuntimeError("call reset() before advance()")
        self._after_claims()  # claims made outside resolve_claims start their legs too
        self._explore()  # free robots given no task explore (discovery)
        if until == "duration":
            if duration is None:
                raise ValueError("advance(until='duration') needs a duration")
            span = duration
        elif until == "event":
            span = self.cfg.redecide_after
        else:
            raise ValueError(f"until must be 'event' or 'duration', got {until!r}")
        deadline = min(self.time + max(span, EPS), self.cfg.max_time)
        # distributed: messages sent this instant without latency are delivered now, and
        # the step returns before the clock moves when some robot has mail or a timer
        self._coordinate()
        if self.coordination_due():
            return
        # ideal mode: what robots may claim changes only with events, so the answer before
        # the first jump is asked only after it, where no event came (the same answer); the
        # distributed mode's beliefs also move with heartbeats, which log nothing
        can_claim = self.any_claimable() if self.coordination.distributed else None
        jumps = still = 0
        while not (self.finished or self.truncated):
            before = self.time
            kinds = self._jump(deadline)
            jumps += 1
            still = still + 1 if self.time == before else 0
            if still >= MAX_EVENTS_AT_ONE_INSTANT:
                raise StalledClockError(
                    f"{still} events in a row at t = {self.time!r} s without the clock "
                    f"moving (the episode is not over); due now: {self._due_now()}")
            if self.coordination_due() or jumps >= STEP_WORK_LIMIT:
                break
            if until == "duration":
                if self.time >= deadline - EPS:
                    break
                continue
            if kinds:
                can_claim = self.any_claimable()
                if can_claim and kinds & DECISION_EVENTS:
                    break
            elif can_claim is None:
                can_claim = self.any_claimable()
            if can_claim and self.time >= deadline - EPS:
                break
            if self.time >= deadline - EPS and until == "event" and not can_claim:
                deadline = min(self.time + self.cfg.redecide_after, self.cfg.max_time)

    def _next_time(self, deadline: float) -> float:
        """The time of the next event, at most ``deadline`` (s). Pose broadcasts are not
        events: they are sent, at their own times, when the clock passes them (in the
        distributed mode, where they are heartbeats, they are events too)."""
        t1, dwell = self.leg_t1, self.dwell_end
        t = min(deadline, float(t1[t1.argmin()]), float(dwell[dwell.argmin()]),
                self.arrivals.next_time, self.faults.next_time, self._battery_time())
        t = min(t, self.coordination.next_event(), self.next_expiry)
        if self.discovery is not None and self.discovery.n_hidden:
            t = min(t, self._next_discovery())
        if self._waiting:
            t = min(t, float(self.wait_until.min()))
        return max(t, self.time)

    def _next_discovery(self) -> float:
        """When the next leg enters the detection disc of a hidden task (s; inf: none)."""
        on = (self.leg_t1 < np.inf) & self.alive
        t1 = np.where(on, self.leg_t1, np.inf)
        velocity = self.leg_delta * self.leg_rate[:, None]
        # a leg rolls from leg_from at turn_end (its start, without turning in place)
        return self.discovery.first_contact(self.leg_from, velocity, self.turn_end, t1,
                                            self.time)

    def _explore(self) -> None:
        """Discovery: explorers that reached their coverage target stand there; every free
        robot in play drives to its target (:meth:`Discovery.targets`), or stops once
        nothing is left to explore for."""
        d = self.discovery
        if d is None:
            return
        free = np.flatnonzero(self.status == FREE)
        if not len(free):
            return
        now = self.time + EPS
        for robot in free[self.leg_t1[free] <= now].tolist():
            self._end_legs(robot)
        goals = self.explore_targets(free)
        for robot in free.tolist():
            goal = goals.get(robot)
            if goal is None:
                if self.leg_t1[robot] < np.inf:
                    self._stop_leg(robot)
            elif self.leg_t1[robot] == np.inf or not np.array_equal(self.leg_to[robot], goal):
                self._stop_leg(robot)
                self._start_leg(robot, goal)

    def _due_now(self) -> str:
        """What is due at this instant, for the message of a stalled clock: every clock of
        :meth:`_next_time` at or before now."""
        now, out = self.time + EPS, []
        for name, times in (("arrival at its task", self.leg_t1),
                            ("end of its dwell", self.dwell_end),
                            ("end of its wait", self.wait_until)):
            out += [f"robot {r} ({Status(self.status[r]).name}): {name}"
                    for r in np.flatnonzero(times <= now).tolist()]
        if self.arrivals.next_time <= now:
            out.append(f"a task arrival ({self.arrivals.next_time!r} s)")
        if self.faults.next_time <= now:
            due = np.flatnonzero(self.faults.fail_at <= now).tolist()
            out.append("a failure of " + ", ".join(
                f"robot {r} ({Status(self.status[r]).name})" for r in due))
        if self.next_expiry <= now:
            out.append(f"a task's deadline ({self.next_expiry!r} s)")
        if self._battery_time() <= now:
            out.append("a battery running empty")
        if self.coordination.next_event() <= now:
            out.append(f"the {self.coordination.name} coordination (a timer, an "
                       "announcement, a delivery or a pose broadcast)")
        return "; ".join(out) or "nothing"

    def _battery_time(self) -> float:
        """When the next battery runs empty at the current power draw (s; battery_stop)."""
        if not self.cfg.faults.battery_stop:
            return math.inf
        # the power each robot draws from now to its next change (a leg's turn ends or the
        # leg ends: those times bound the result, so the draw is constant up to it)
        now = self.time + EPS
        on_leg = self.leg_t1 > now
        turning = on_leg & (self.turn_end > now)
        power = np.where(turning, self.p_turn,
                         np.where(on_leg, self.p_drive, self.cfg.robot.base_power))
        left = self.faults.capacity_j - self.accounts.energy
        t = np.where(self.alive, self.time + np.maximum(left, 0.0) / power, np.inf)
        change = np.where(turning, self.turn_end, np.where(on_leg, self.leg_t1, np.inf))
        return float(np.minimum(t, change).min()) if len(t) else math.inf

    def _jump(self, deadline: float) -> set[str]:
        """Move to the next event and process it; returns the kinds of events produced."""
        t = self._next_time(deadline)
        self._pending_events.clear()
        driving = self.leg_t1 < np.inf  # the legs change only at events, after the move
        self._broadcast_until(t, driving)
        before = self.pos.copy() if self.discovery is not None else None
        self._move(t, driving=driving)
        self.time = t
        self._sense()
        self._check_faults()
        self._radio_due()
        self._coordinate()
        if self.arrivals.next_time <= t + EPS:
            self._arrive()
        if before is not None:
            self._survey(before, self.pos, DISCOVERY_SLACK)
        self._expire()
        self._inspect()
        if self._pending_events:
            self._retire_finished()
        if before is not None:
            self._explore()
        if self._watchers:
            self._moved()
        return {e.kind for e in self._pending_events}

    def _move(self, t: float, account: bool = True, driving: np.ndarray | None = None
              ) -> None:
        """Move every robot along its leg to time ``t`` (s) and (with ``account``) account
        for the interval since the clock's time (``driving``: ``leg_t1 < inf``, when the
        caller has it)."""
        t_prev = self.time
        t1, turn_end = self.leg_t1, self.turn_end
        if driving is None:
            driving = t1 < np.inf
        if np.count_nonzero(driving):
            ahead, self._at_next = self._at_next, None
            if ahead is not None and ahead[0] == t:  # computed with the last broadcast
                _, self.pos, self.angle, self.speed = ahead
            else:
                self.pos, self.angle, self.speed, _ = self._at(t, driving)
            self.layer = driving.astype(np.int64)
            if account:
                # the time rolling in (t_prev, t]; without turning in place every leg began
                # rolling at its claim, at or before t_prev
                start = np.maximum(t_prev, turn_end) if self.turns else t_prev
                moved = np.maximum(np.minimum(t, t1) - start, 0.0)
                moved *= self.v_top * driving
                turned = (np.maximum(np.minimum(t, turn_end) - t_prev, 0.0) * self.spin
                          * driving) if self.turns else self._zeros
        else:
            self.speed = self._zeros
            self.layer = self._no_layer
            moved = turned = self._zeros
        span = t - t_prev
        if account and span > 0:
            drive_s = moved * (1.0 / self.v_top)
            base = self.cfg.robot.base_power
            if self.turns:
                turn_s = turned / self.spin
                still_s = np.maximum(span - drive_s - turn_s, 0.0)
                power = (self.p_drive * drive_s + self.p_turn * turn_s
                         + base * still_s) * (1.0 / span)
            else:  # no turning time: the same sums without their zero terms
                still_s = np.maximum(span - drive_s, 0.0)
                power = (self.p_drive * drive_s + base * still_s) * (1.0 / span)
            status = self.status
            self.accounts.account_span(t, span, status <= IN_PLAY, status == FREE, moved,
                                       turned, power)

    def _sense(self) -> None:
        noise = self.cfg.sensors
        gps = np.empty((self.m, 3))
        gps[:, :2] = self.pos
        gps[:, 2] = self.angle
        if noise.gps_noise > 0:
            gps[:, :2] += self.rng_sensors.normal(0.0, noise.gps_noise, (self.m, 2))
        if noise.gps_heading_noise > 0:
            gps[:, 2] += self.rng_sensors.normal(0.0, noise.gps_heading_noise, self.m)
        self.gps = gps

    def _broadcast_until(self, t: float, driving: np.ndarray) -> None:
        """Send the pose broadcasts due before ``t`` (s), each with the robots' poses at its
        own time (legs are straight lines between events, so those poses are exact). On an
        ideal radio (no loss, no latency) only the last of them can matter to a receiver:
        it is sent standing for all of them, which gives the same counts and knowledge."""
        radio, period = self.radio, self.cfg.radio.pose_period
        due = int(math.floor((t - EPS - radio.next_pose_time) / period)) + 1
        if due <= 0:
            return
        sensors = self.cfg.sensors
        times = [radio.next_pose_time + k * period for k in range(due)]
        radio.next_pose_time = times[-1] + period
        if radio.ideal and sensors.gps_noise == 0 and sensors.gps_heading_noise == 0:
            # noise-free GPS reads the true pose: the last broadcast's poses, computed once,
            # with those at t, where the move that follows puts the robots (one pass)
            if np.count_nonzero(driving):
                pos, angle, speed, _ = self._at(np.array([[times[-1]], [t]]), driving)
                if self.turns:
                    self._at_next = (t, pos[1], angle[1], speed[1])
                    angle = angle[0]
                else:
                    self._at_next = (t, pos[1], angle, speed[1])
                pos, speed = pos[0], speed[0]
            else:
                pos, angle, speed = self.pos, self.angle, self._zeros
            self._broadcast_poses(times[-1], due, xy=pos, heading=angle, speed=speed)
            return
        saved = self.pos, self.angle, self.speed, self.layer, self.gps
        for tb in times:
            self._move(tb, account=False)
            self._sense()
            self._broadcast_poses(tb)
        self.pos, self.angle, self.speed, self.layer, self.gps = saved

    def _radio_due(self) -> None:
        radio = self.radio
        if radio.has_pending:
            radio.deliver_due(self.time, self.alive)
        if self.time + EPS >= radio.next_pose_time:
            self._broadcast_poses(self.time)
            radio.next_pose_time += self.cfg.radio.pose_period

    def _inspect(self) -> None:
        """The inspections that end now end, then the robots that reached their tasks (or
        waited there for this instant) begin theirs, in index order: a robot may begin the
        instant a teammate's inspection of its task ends, never while it is under way."""
        now = self.time
        dwell = self.cfg.inspection.dwell_time
        if dwell > 0:
            done = ((self.status == INSPECTING) & (self.dwell_end <= now + EPS)).nonzero()[0]
            for robot in done.tolist():
                self._finish_inspection(robot)
        reached = self.leg_t1 <= now + EPS
        if self._waiting:
            waited = self.wait_until <= now + EPS
            self.wait_until[waited] = np.inf
            self._waiting = bool(np.isfinite(self.wait_until).any())
            reached |= waited
        arrived = ((self.status == ASSIGNED) & reached).nonzero()[0]
        if not len(arrived):
            return
        self._new_instant()
        if not self.coordination.exclusive:
            arrived = self._refuse_at_arrival(arrived)
        elif self.inspected_now:
            arrived = self._wait_at_arrival(arrived)
        if len(arrived) > FEW:
            self._end_legs(arrived)
        else:
            for robot in arrived.tolist():
                self._end_legs(robot)
        for robot in arrived.tolist():
            self._begin_inspection(robot)
            if dwell == 0:  # the inspection ends as it begins
                self._finish_inspection(robot)
        if dwell > 0 and len(arrived):
            self.status[arrived] = INSPECTING
            self.dwell_end[arrived] = now + dwell
