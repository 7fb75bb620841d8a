"""The simulation: arena, Corobots, task board, radio, clock and event log. No PettingZoo here.

One control tick (``control_period`` seconds) runs ``substeps`` physics steps of
``physics_dt`` with the wheel commands held, then senses (GPS, IR, bumpers), delivers and
sends radio broadcasts, adds arriving tasks, checks inspections, retires robots that have
nothing left to do, and runs the subsumption controller for the next tick. Task events are
therefore detected at the control rate.

Robot life cycle: ``FREE`` (no task; stands still) -> ``ASSIGNED`` (driving to its task) ->
``INSPECTING`` (within the inspection radius, for the dwell time) -> ``FREE`` ... ->
``RETIRED`` (its controller terminated: it stands still, still a physical obstacle, and its
clock stops). A free robot retires by itself when no more tasks will arrive and it cannot
inspect any task left on the board (it inspected all of them), unless ``auto_retire`` is
False; an allocator may also retire
a free robot whose schedule is done (:meth:`World.retire`).
"""

from __future__ import annotations

import math

import numpy as np

from ..config import EnvConfig
from .accounts import RobotAccounts
from .arena import COLLISION_NAMES, ROBOT, Arena
from .arrivals import make_arrivals
from .controller import Pilot, Senses
from .dynamics import SkidSteer
from .geometry import distances
from .radio import Radio
from .records import ASSIGNED, DECISION_EVENTS, FREE, INSPECTING, RETIRED, Event, Status
from .robot import Team
from .scenario import build_scenario
from .sensors import Bumpers, Gps, InfraredArray
from .tasks import UNASSIGNED, AllocationRuleError, TaskBoard
from .views import BoardView, RenderState, board_view, render_state

__all__ = ["DECISION_EVENTS", "Event", "Status", "World"]


class World:
    """A whole MRTA simulation, usable without PettingZoo.

    Typical use: ``w = World(cfg); w.reset(seed); w.claim(0, 3); w.advance("event")``.
    """

    def __init__(self, cfg: EnvConfig) -> None:
        self.cfg = cfg
        self.scenario = build_scenario(cfg)
        self.m = cfg.num_robots
        self.capacity = self.scenario.capacity
        self.drive = SkidSteer(cfg.robot)
        self.pilot = Pilot(cfg, self.drive)
        self.ticks = 0
        self._ready = False

    # ----------------------------------------------------------------- set-up
    def reset(self, seed: int | None = None) -> None:
        """Build a fresh arena and put every robot at its start pose; tasks due at t = 0
        arrive. The same seed gives the same episode, bit for bit."""
        cfg, m = self.cfg, self.m
        seq = np.random.SeedSequence(seed)
        rng_arrivals, rng_sensors, rng_radio = (np.random.default_rng(s) for s in seq.spawn(3))
        self.rng_sensors = rng_sensors
        self.arena = Arena(cfg.arena, on_contact=self._on_contact)
        self.team = Team(self.arena, cfg.robot, self.scenario.start_poses)
        self.ir = InfraredArray(cfg.sensors, cfg.robot, self.arena)
        self.bumper_sensor = Bumpers(cfg.robot, self.arena.space, self.team.bodies)
        self.gps_sensor = Gps(cfg.sensors)
        self.radio = Radio(cfg.radio, m)
        self.radio.reset(rng_radio)
        self.board = TaskBoard(self.capacity, m)
        half = (cfg.arena.width / 2, cfg.arena.height / 2)
        self.arrivals = make_arrivals(cfg.arrivals, self.scenario.tasks, half)
        self.arrivals.reset(rng_arrivals)
        self.pilot.reset(m)

        self.status = np.full(m, FREE, dtype=np.int64)
        self.task = np.full(m, UNASSIGNED, dtype=np.int64)
        self.dwell_left = np.zeros(m)
        self.retire_pending = np.zeros(m, dtype=bool)
        self.accounts = RobotAccounts(m, cfg.robot, cfg.control_period)
        self.v_cmd = np.zeros(m)
        self.w_cmd = np.zeros(m)
        self.wheel_override: np.ndarray | None = None
        self.events: list[Event] = []
        self.inspections: list[tuple[float, int, int]] = []
        self._pending_events: list[Event] = []
        self.ticks = 0
        self._ready = True
        self.time = 0.0
        self._sense()
        self._radio_tick()
        self._arrive()
        self._retire_finished()
        self._control()

    @property
    def ready(self) -> bool:
        """True once :meth:`reset` has been called."""
        return self._ready

    def render_state(self) -> RenderState:
        """What the renderer needs, copied out of the world."""
        return render_state(self)

    def board_view(self, events: tuple[Event, ...] = ()) -> BoardView:
        """What every robot knows of the shared task list now (``events``: those since the
        previous decision)."""
        return board_view(self, events)

    @property
    def alive(self) -> np.ndarray:
        """(m,) bool: robots still in play (not retired)."""
        return self.status != RETIRED

    @property
    def free(self) -> np.ndarray:
        """(m,) bool: robots without a task, still in play."""
        return self.status == FREE

    def claimable(self) -> np.ndarray:
        """(m, capacity) bool: which robot may claim which task now."""
        return self.board.claimable(self.free)

    @property
    def finished(self) -> bool:
        """Every task is complete and no more will arrive, or every robot retired."""
        no_work = math.isinf(self.arrivals.next_time) and not self.board.active.any()
        return no_work or not self.alive.any()

    @property
    def truncated(self) -> bool:
        """The clock reached ``max_time``."""
        return self.time >= self.cfg.max_time - 1e-9

    # ----------------------------------------------------------------- commands
    def claim(self, robot: int, task: int) -> None:
        """Assign ``task`` to free ``robot``; raises AllocationRuleError if the rules forbid it."""
        if self.status[robot] != FREE:
            raise AllocationRuleError(f"robot {robot} is not free (status "
                                f"{Status(self.status[robot]).name})")
        self.board.assign(robot, task)
        self.pilot.stop(robot)
        self.retire_pending[robot] = False
        self.status[robot] = ASSIGNED
        self.task[robot] = task
        self._log("claim", robot, task)

    def resolve_claims(self, claims: dict[int, int]) -> list[int]:
        """Apply simultaneous claims ``{robot: task}``; returns the robots that lost a conflict.

        When several robots claim one task in the same step, the robot nearest to it (by its
        GPS position) wins, ties going to the lower robot index; the others stay free.
        """
        by_task: dict[int, list[int]] = {}
        for robot, task in sorted(claims.items()):
            by_task.setdefault(task, []).append(robot)
        losers: list[int] = []
        for task, robots in sorted(by_task.items()):
            d = [float(np.hypot(*(self.gps[r, :2] - self.board.xy[task]))) for r in robots]
            order = sorted(range(len(robots)), key=lambda k: (d[k], robots[k]))
            self.claim(robots[order[0]], task)
            losers.extend(robots[k] for k in order[1:])
        if claims:
            self._control()
        return sorted(losers)

    def retire(self, robot: int) -> None:
        """Terminate a free robot's controller: it leaves play and its clock stops. With
        ``retired_robots="stay"`` a robot still backing off from the task it just inspected
        first finishes backing off (so that it does not stay parked on the task)."""
        if self.status[robot] == RETIRED:
            return
        if self.status[robot] != FREE:
            raise AllocationRuleError(f"robot {robot} cannot retire while it holds task "
                                f"{self.task[robot]}")
        if self.cfg.retired_robots == "stay" and self.pilot.parking[robot]:
            self.retire_pending[robot] = True
            return
        self.retire_pending[robot] = False
        self.status[robot] = RETIRED
        self.pilot.stop(robot)
        if self.cfg.retired_robots == "remove":
            self.team.lift(robot)
        self.accounts.stop_clock(robot, self.time)
        self._log("retire", robot, -1)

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
        is truncated; runs at least one tick."""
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
        can_claim = bool(self.claimable().any())
        while not (self.finished or self.truncated):
            kinds = self.tick()
            done += 1
            if until == "duration":
                if done >= limit:
                    break
                continue
            if kinds:  # claimability changes only at events
                can_claim = bool(self.claimable().any())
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
        self._radio_tick()
        self._arrive()
        self._inspect()
        if self._pending_events:
            self._retire_finished()
        if self.retire_pending.any():
            for robot in np.flatnonzero(self.retire_pending & ~self.pilot.parking).tolist():
                self.retire(robot)
        self._control()
        return {e.kind for e in self._pending_events}

    # ----------------------------------------------------------------- internals
    def _log(self, kind: str, robot: int, task: int) -> None:
        ev = Event(self.time, kind, robot, task)
        self.events.append(ev)
        self._pending_events.append(ev)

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
        self.speed = np.cos(team.angle) * team.vel[:, 0] + np.sin(team.angle) * team.vel[:, 1]
        if self.bumper_sensor.touching:
            self.pilot.give_way(self.bumper_sensor.touching, self.status, self.gps)

    def _radio_tick(self) -> None:
        radio = self.radio
        radio.deliver_due(self.time)
        if self.time + 1e-9 >= radio.next_pose_time:
            senders = np.flatnonzero(self.alive)
            poses = np.column_stack([self.gps, self.speed, self.team.omega])
            radio.broadcast_poses(self.time, senders, poses, self.alive)
            radio.next_pose_time += self.cfg.radio.pose_period

    def _arrive(self) -> None:
        active_xy = self.board.xy[self.board.active]
        for task_id, spec in self.arrivals.pop_due(self.time + 1e-9, active_xy):
            self.board.add(task_id, spec, self.time)
            self._log("arrival", -1, task_id)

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
                self.status[robot] = INSPECTING
                self.dwell_left[robot] = self.cfg.inspection.dwell_time
            else:
                self.dwell_left[robot] -= self.cfg.control_period
            if self.dwell_left[robot] <= 1e-9:
                self._finish_inspection(robot)

    def _finish_inspection(self, robot: int) -> None:
        task = int(self.task[robot])
        completed = self.board.record_inspection(robot, task, self.time)
        self.inspections.append((self.time, robot, task))
        self.accounts.inspected(robot)
        self.status[robot] = FREE
        self.task[robot] = UNASSIGNED
        self.pilot.back_off(robot, self.gps[robot], self.board.xy[task])
        self._log("inspection", robot, task)
        if completed:
            self._log("completion", -1, task)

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

    def _retire_finished(self) -> None:
        if not self.cfg.auto_retire or not math.isinf(self.arrivals.next_time):
            return
        useless = self.free & ~self.board.can_contribute()
        for robot in np.flatnonzero(useless).tolist():
            self.retire(robot)

    @property
    def layer(self) -> np.ndarray:
        """(m,) index into ``pilot.layer_names`` of the controller layer that drove each
        robot in the last control tick (0: none, it stood still)."""
        return self.pilot.layer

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
            v_goal, w_goal = self.pilot.steer(senses, self.status, goal)
            v_goal, w_goal = v_goal * alive, w_goal * alive
        self.v_cmd, self.w_cmd = self.drive.ramp(self.v_cmd, self.w_cmd, v_goal, w_goal,
                                                 self.cfg.control_period)
        self.team.command(self.v_cmd, self.w_cmd)
