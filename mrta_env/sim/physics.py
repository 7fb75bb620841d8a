"""The physics world: pymunk arena, Corobots, sensors and the subsumption controller, over the
shared rules and bookkeeping of :class:`~mrta_env.sim.core.World`. No PettingZoo here.

One control tick (``control_period`` seconds) runs ``substeps`` physics steps of
``physics_dt`` with the commands held, then senses (GPS, IR, bumpers), delivers and sends
radio broadcasts, adds arriving tasks, checks inspections (a robot inspects when its centre
is within ``inspection.radius`` of its task), retires robots that have nothing left to do,
and runs the subsumption controller for the next tick. Task events are therefore detected at
the control rate. With ``discovery.enabled`` a free robot explores (the goal layer drives it to
its coverage target, :mod:`mrta_env.sim.discovery`) and hidden tasks are discovered at the
first control tick a robot is within range. A retired robot stands still, still a physical
obstacle with ``retired_robots="stay"``, or lifted off the floor (the default).
"""

from __future__ import annotations

import numpy as np

from ..config import EnvConfig
from . import fmath
from .arena import COLLISION_NAMES, ROBOT, Arena
from .controller import Pilot, Senses
from .core import World
from .dynamics import SkidSteer
from .geometry import distances
from .guards import STEP_WORK_LIMIT
from .records import ASSIGNED, DECISION_EVENTS, FREE, INSPECTING
from .robot import Team
from .sensors import Bumpers, Gps, InfraredArray
from .tasks import UNASSIGNED
from .unjam import ProgressWatch, clear_spot

__all__ = ["PhysicsWorld"]


class PhysicsWorld(World):
    """A whole MRTA simulation in pymunk physics, usable without PettingZoo.

    Typical use: ``w = PhysicsWorld(cfg); w.reset(seed); w.claim(0, 3); w.advance("event")``.
    """

    motion = "physics"

    def __init__(self, cfg: EnvConfig) -> None:
        super().__init__(cfg)
        self.drive = SkidSteer(cfg.robot)
        # m/s: each robot's top speed (team.speeds), a cap on its commands; None: the Corobot's
        self.speed_cap = None if cfg.team.speeds is None else np.array(cfg.team.speeds,
                                                                        dtype=float)
        self.pilot = Pilot(cfg, self.drive)
        self.ticks = 0

    # ----------------------------------------------------------------- set-up
    def _build(self) -> None:
        cfg, m = self.cfg, self.m
        self.arena = Arena(cfg.arena, on_contact=self._on_contact)
        self.team = Team(self.arena, cfg.robot, self.scenario.start_poses)
        self.ir = InfraredArray(cfg.sensors, cfg.robot, self.arena)
        self.bumper_sensor = Bumpers(cfg.robot, self.arena.space, self.team.bodies)
        self.gps_sensor = Gps(cfg.sensors)
        self.pilot.reset(m)
        self.watch = ProgressWatch(m, cfg.inspection.give_up_after)
        self._cleared = np.zeros(m, dtype=bool)  # parked clear of the tasks before retiring
        self.v_cmd = np.zeros(m)
        self.w_cmd = np.zeros(m)
        self.wheel_override: np.ndarray | None = None
        self.ticks = 0

    def _start(self) -> None:
        self._sense()
        self._radio_tick()
        self._arrive()
        self._discover()
        self._begin_coordination()
        self._coordinate()
        self._retire_finished()
        self._control()

    @property
    def omega(self) -> np.ndarray:
        """(m,) yaw rates (rad/s)."""
        return self.team.omega

    def true_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """True positions (m, 2) m and headings (m,) rad (not the GPS readings)."""
        return self.team.pos, self.team.angle

    def ir_beams(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every IR beam as read in the last tick: start and end points (m, k, 2) m, and
        whether it hit something (m, k)."""
        start, end = self.ir.beams(self.team.pos, self.team.angle)
        frac = (self.ir_readings / self.ir.range)[..., None]
        return start, start + (end - start) * frac, self.ir_readings < self.ir.range

    def obstacle_outlines(self) -> tuple[tuple[tuple[float, float], ...], ...]:
        """Vertices (m) of every obstacle."""
        return tuple(tuple((float(v.x), float(v.y)) for v in s.get_vertices())
                     for s in self.arena.obstacles)

    @property
    def layer_names(self) -> tuple[str, ...]:
        """Names of the controller layers indexed by :attr:`layer`."""
        return self.pilot.layer_names

    # ----------------------------------------------------------------- commands
    def _on_claim(self, robot: int) -> None:
        self.pilot.stop(robot)
        self.watch.start(robot, self.time)
        self._cleared[robot] = False

    def _after_claims(self) -> None:
        self._control()

    def _defer_retire(self, robot: int) -> bool:
        if self.cfg.retired_robots != "stay":
            return False
        if not self._cleared[robot] and not self.pilot.parking[robot]:
            self._cleared[robot] = True  # one try: park clear of the tasks still to do
            todo = self.board.active
            others = np.flatnonzero(self.team.solid & (np.arange(self.m) != robot))
            goal = clear_spot(self.team.pos[robot], self.board.xy[todo],
                              self.team.pos[others], self.cfg.arena, self.cfg.robot.radius,
                              self.cfg.inspection.park_clearance)
            if goal is not None:
                self.pilot.park(robot, goal)
        return bool(self.pilot.parking[robot])

    def _after_give_up(self, robot: int, task: int) -> None:
        self.pilot.give_way_from(robot, self.gps[robot], self.board.xy[task])

    def _on_retire(self, robot: int) -> None:
        self.pilot.stop(robot)
        if self.cfg.retired_robots == "remove":
            self.team.lift(robot)

    def _on_fail(self, robot: int) -> None:
        self.pilot.stop(robot)
        if self.cfg.faults.failed_robots == "remove":
            self.team.lift(robot)

    def _after_refusal(self, robot: int, task: int) -> None:
        self.pilot.back_off(robot, self.gps[robot], self.board.xy[task])

    def _after_inspection(self, robot: int, task: int) -> None:
        self.pilot.back_off(robot, self.gps[robot], self.board.xy[task])

    def set_wheels(self, wheels: np.ndarray) -> None:
        """Drive every robot directly with wheel rim speeds (m, 2) (left, right) in m/s,
        bypassing the controller from now on. Validated by the caller."""
        self.wheel_override = np.asarray(wheels, dtype=float).reshape(self.m, 2).copy()
        self._control()

    # ----------------------------------------------------------------- stepping
    def advance(self, until: str = "event", duration: float | None = None) -> None:
        """Run control ticks. ``until="event"``: until a decision is due (an arrival,
        inspection or completion after which some free robot has a claimable task, or
        ``redecide_after`` seconds while a free robot has a claimable task it was not given);
        ``"duration"``: for ``duration`` seconds. Always stops when the episode finishes or
        is truncated; runs at least one tick and at most
        :data:`~mrta_env.sim.guards.STEP_WORK_LIMIT`."""
        if not self._ready:
            raise RuntimeError("call reset() before advance()")
        period = self.cfg.control_period
        if until == "duration":
            if duration is None:
                raise ValueError("advance(until='duration') needs a duration")
            limit = max(1, int(round(duration / period)))
        elif until == "event":
            limit = max(1, int(round(self.cfg.redecide_after / period)))
        else:
            raise ValueError(f"until must be 'event' or 'duration', got {until!r}")
        done = 0
        # distributed: messages sent this instant without latency are delivered now, and
        # the step returns before the clock moves when some robot has mail or a timer
        self._coordinate()
        if self.coordination_due():
            return
        can_claim = self.any_claimable()
        while not (self.finished or self.truncated):
            kinds = self.tick()
            done += 1
            if self.coordination_due() or done >= STEP_WORK_LIMIT:
                break
            if until == "duration":
                if done >= limit:
                    break
                continue
            if kinds:  # claimability changes only at events
                can_claim = self.any_claimable()
                if can_claim and kinds & DECISION_EVENTS:
                    break
            if can_claim and done >= limit:
                break

    def tick(self) -> set[str]:
        """One control period; returns the kinds of the events it produced."""
        cfg = self.cfg
        team = self.team
        alive = self.alive
        idle = self.free
        pos_before, angle_before = team.pos.copy(), team.angle.copy()
        step = self.arena.space.step
        dt = cfg.physics_dt
        for _ in range(cfg.substeps):
            step(dt)
        self.ticks += 1
        self.time = self.ticks * cfg.control_period
        self._pending_events.clear()
        self._sense()
        self.accounts.account(self.time, alive, idle, pos_before, angle_before, team.pos,
                            team.angle, self.speed)
        self._check_faults()
        self._radio_tick()
        self._coordinate()
        self._arrive()
        if self.discovery is not None:
            self._survey(pos_before, team.pos)
        self._expire()
        self._inspect()
        if self.watch.timeout > 0:
            self._watch_progress()
        if self._pending_events:
            self._retire_finished()
        if self.retire_pending.any():
            for robot in np.flatnonzero(self.retire_pending & ~self.pilot.parking).tolist():
                self.retire(robot)
        self._control()
        if self._watchers:
            self._moved()
        return {e.kind for e in self._pending_events}

    # ----------------------------------------------------------------- internals
    def _on_contact(self, a, b) -> None:  # noqa: ANN001 - pymunk shapes
        index = self.team.index_of_shape
        for mine, other in ((a, b), (b, a)):
            if mine.collision_type == ROBOT and mine in index:
                self.accounts.collision(index[mine], COLLISION_NAMES[other.collision_type])

    def _sense(self) -> None:
        team = self.team
        team.read()
        self.gps = self.gps_sensor.read(team.pos, team.angle, self.rng_sensors)
        self.ir_readings = self.ir.read(team.pos, team.angle, self.rng_sensors, team.solid)
        self.bumpers = self.bumper_sensor.read(team.pos, team.angle)
        self.speed = fmath.cos(team.angle) * team.vel[:, 0] + fmath.sin(team.angle) * team.vel[:, 1]
        if self.bumper_sensor.touching:
            self.pilot.give_way(self.bumper_sensor.touching, self.status, self.gps)

    def _radio_tick(self) -> None:
        radio = self.radio
        radio.deliver_due(self.time, self.alive)
        if self.time + 1e-9 >= radio.next_pose_time:
            self._broadcast_poses(self.time)
            radio.next_pose_time += self.cfg.radio.pose_period

    def _watch_progress(self) -> None:
        """The progress watchdog (``inspection.give_up_after``): stuck holders give up."""
        going = np.flatnonzero(self.status == ASSIGNED)
        if len(going) == 0:
            return
        dist = np.hypot(*(self.team.pos[going] - self.board.xy[self.task[going]]).T)
        for robot in self.watch.stuck(going, dist, self.time).tolist():
            self.give_up(robot)

    def _inspect(self) -> None:
        board = self.board
        if self.wheel_override is not None:
            self._auto_claim()
        holding = np.flatnonzero((self.status == ASSIGNED)
                                 | (self.status == INSPECTING))
        if len(holding) == 0:
            return
        d = np.hypot(*(self.team.pos[holding] - board.xy[self.task[holding]]).T)
        within = d <= self.cfg.inspection.radius
        for robot, inside in zip(holding.tolist(), within.tolist()):
            if not inside:
                self.status[robot] = ASSIGNED
                continue
            if self.status[robot] == ASSIGNED:
                why = self._refusal(robot, int(self.task[robot]))
                if why:
                    self._refuse(robot, int(self.task[robot]), why)
                    continue
                self._begin_inspection(robot)
                self.status[robot] = INSPECTING
                self.dwell_left[robot] = self.cfg.inspection.dwell_time
            else:
                self.dwell_left[robot] -= self.cfg.control_period
            if self.dwell_left[robot] <= 1e-9:
                self._finish_inspection(robot)

    def _auto_claim(self) -> None:
        """Wheels mode: a free robot that drives onto a claimable task claims it."""
        claimable = self.claimable()
        if not claimable.any():
            return
        d = distances(self.team.pos, self.board.xy)
        reach = claimable & (d <= self.cfg.inspection.radius)
        for robot in np.flatnonzero(reach.any(axis=1)).tolist():
            options = np.flatnonzero(reach[robot] & (self.board.assigned == UNASSIGNED))
            if len(options):
                self.claim(robot, int(options[np.argmin(d[robot, options])]))

    @property
    def layer(self) -> np.ndarray:
        """(m,) index into ``pilot.layer_names`` of the controller layer that drove each
        robot in the last control tick (0: none, it stood still)."""
        return self.pilot.layer

    def _explore_goals(self, goal: np.ndarray) -> np.ndarray | None:
        """Discovery: write each explorer's coverage target into ``goal`` (m, 2) m and return
        which robots explore ((m,) bool; None: nobody)."""
        targets = self.explore_targets(np.flatnonzero(self.status == FREE))
        if not targets:
            return None
        explore = np.zeros(self.m, dtype=bool)
        for robot, xy in targets.items():
            goal[robot] = xy
            explore[robot] = True
        return explore

    def _control(self) -> None:
        alive = self.alive
        if self.wheel_override is not None:
            wheels = self.wheel_override
            self.pilot.layer = np.zeros(self.m, dtype=np.int64)
            v_goal, w_goal = self.drive.wheels_to_twist(wheels[:, 0] * alive,
                                                        wheels[:, 1] * alive)
        else:
            radio = self.radio
            senses = Senses(self.time, self.cfg.control_period, self.gps, self.speed,
                            self.ir_readings, self.bumpers, radio.known_pose, radio.known_time,
                            radio.deliveries)
            goal = self.board.xy[self.task * (self.task >= 0)]
            explore = self._explore_goals(goal)
            v_goal, w_goal = self.pilot.steer(senses, self.status, goal, explore)
            # robots in play, and parked ones making way (retired_robots="stay")
            moving = alive | self.pilot.parking
            v_goal, w_goal = v_goal * moving, w_goal * moving
        if self.speed_cap is not None:  # each command scaled into its robot's top speed
            left, right = self.drive.twist_to_wheels(v_goal, w_goal)
            cap = self.speed_cap
            scale = cap / np.maximum(np.maximum(np.abs(left), np.abs(right)), cap)
            v_goal, w_goal = self.drive.wheels_to_twist(left * scale, right * scale)
        self.v_cmd, self.w_cmd = self.drive.ramp(self.v_cmd, self.w_cmd, v_goal, w_goal,
                                                 self.cfg.control_period)
        self.team.command(self.v_cmd, self.w_cmd)
