"""The PettingZoo ParallelEnv over a world of :mod:`mrta_env.sim` (a thin layer: spaces,
observations, rewards, terminations, rendering)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from ..config import EnvConfig, make_config
from ..sim import make_world
from ..sim.records import Status
from ..sim.tasks import AllocationRuleError
from ..sim.views import BoardView, belief_view
from .metrics import episode_metrics
from .observations import MATE_FEATURES, TASK_FEATURES, ObservationBuilder
from .messages import check_payload
from .rewards import reward_terms, team_reward

STATUS_NAMES = tuple(s.name.lower() for s in Status)  # by status code


class MRTAParallelEnv(ParallelEnv):
    """
    ## Description

    Multi-robot task allocation after Lenagh (2013), "Multi-Robot Task Allocation: A Spatial
    Queuing Approach". A team of ``num_robots`` Coroware Corobots (skid-steer, four IR range
    sensors, two front bumpers, GPS, a broadcast radio) works in a walled 20 x 20 m arena
    simulated with pymunk. Tasks are points that need several inspections by distinct robots,
    one robot at a time (MR-ST-TA). Each agent is a robot's task allocator: it claims tasks;
    the robot's subsumption controller (goal seeking, Braitenberg obstacle avoidance,
    collision prediction from broadcast poses) drives it there, and an inspection happens when
    its centre comes within ``inspection.radius`` of the task.

    ## Action Space

    ``action_mode="allocate"`` (default): ``Discrete(max_tasks + 1)`` per agent. ``0`` = no
    new assignment (carry on, or stay free); ``k >= 1`` = claim task id ``k - 1`` (ids in
    arrival order; for a task file, its row order). A claim is valid only when the action
    mask allows it: the robot is free and the task has arrived, is not complete, is held by no
    robot and was not inspected by this robot. A masked action raises ``ValueError`` naming
    the agent and the action (``invalid_action="ignore"`` drops it, counts it in
    ``infos[agent]["invalid_action"]`` and adds the ``invalid`` reward term). When several
    robots claim one task in one step, the nearest (GPS) wins, ties to the lower index; the
    others stay free (``infos[agent]["claim_lost"]``). Agents missing from the action dict
    take action 0.

    ``action_mode="wheels"``: ``Box(-max_wheel_speed, max_wheel_speed, (2,), float32)``, the
    left and right wheel rim speeds (m/s); the controller is bypassed and a free robot that
    drives onto a claimable task claims and inspects it. NaN, infinite or out-of-range wheel
    speeds raise ``ValueError``.

    ## Observation Space

    ``Dict(observation=Box(float32, (D,)), action_mask=Box(int8 0/1, (max_tasks + 1,)))``
    (in wheels mode the mask key is ``claimable``). ``D = 14 + k + 9 * max_tasks +
    4 * (num_robots - 1)`` with ``k`` IR sensors (4 by default):

    | index | element | unit |
    |-------|---------|------|
    | 0, 1 | own GPS position x, y | m |
    | 2, 3 | cos, sin of own GPS heading | - |
    | 4 | forward speed | m/s |
    | 5 | yaw rate | rad/s |
    | 6 .. 5+k | IR readings (``sensors.ir_angles`` order; ``ir_range`` when clear) | m |
    | 6+k, 7+k | left, right front bumper pressed | 0/1 |
    | 8+k .. 10+k | status: free, assigned, inspecting (one-hot) | 0/1 |
    | 11+k, 12+k | vector to the task held (0 when none) | m |
    | 13+k | simulation time | s |
    | per task slot (9 each) | dx, dy to the task; distance | m |
    | | remaining inspections | count |
    | | on board, claimable by me, held by me, held by another, inspected by me | 0/1 |
    | per teammate (4 each, index order) | dx, dy to its last broadcast position | m |
    | | age of that broadcast; known | s; 0/1 |

    Slots of tasks not on the board (not yet arrived, or complete) hold zeros apart from the
    remaining count and the flags. Values are clipped into the Box bounds.

    ``infos[agent]`` holds ``pose`` (own GPS pose), ``status``, ``task``, ``board`` (a
    :class:`BoardView` shared by all agents), ``reward_terms``, and after a step
    ``invalid_action`` and ``claim_lost``.

    ## Rewards

    A team reward, the same for every agent: named terms times weights from ``rewards``
    (see :mod:`mrta_env.api.rewards`): ``time`` (-1 per simulated second while work remains),
    ``inspection`` (+1 each), ``completion`` (+5 per completed task), ``invalid`` (-1 per
    ignored masked claim).

    ## Starting State

    Robots start at the same poses every run (``start_poses`` or the default deployment of
    :mod:`mrta_env.sim.deployment`), free. Tasks due at t = 0 are on the board.

    ## Episode End

    Termination when every task is complete and no more will arrive (every agent terminates).
    A robot whose controller terminates (it is free and can inspect no task on the board and
    no more tasks will arrive, or the allocator retired it with :meth:`retire`) terminates
    alone: it leaves ``agents`` and its clock stops. Truncation at ``max_time`` seconds.

    ## Stepping

    Physics runs at ``physics_dt`` (1/60 s), sensing, radio, controller and task events every
    ``control_period`` (0.1 s). ``decision_mode="event"`` (default): one ``step`` runs until
    a decision is due (a task arrived, an inspection was performed or a task completed, and
    some free robot has a claimable task) or the episode ends. ``decision_mode="fixed"``: one
    ``step`` lasts ``fixed_period`` seconds. Wheels mode steps one control period.

    ## Arguments

    ``mrta_env.parallel_env(render_mode=None, **config)``: any :class:`EnvConfig` key, for
    example ``num_robots``, ``task_file`` or ``tasks``, ``arrivals`` (``"static"``,
    ``"scheduled"``, ``"poisson"`` or a dict of :class:`ArrivalConfig` keys), ``max_time``,
    ``decision_mode``, ``action_mode``, ``invalid_action``, ``start_poses``, ``observation``
    (``"full"`` or ``"own"``: the own block only, for large teams) and the sections
    ``arena``, ``robot``, ``sensors``, ``radio``, ``controller``, ``inspection``, ``rewards``
    as dicts. An unknown key raises ``ConfigError`` naming it. ``render_mode``: ``"human"``
    (pygame window) or ``"rgb_array"``.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "name": "mrta_v0",
                "is_parallelizable": True, "render_fps": 10}

    def __init__(self, render_mode: str | None = None, config: EnvConfig | None = None,
                 **kwargs: Any) -> None:
        if config is not None and kwargs:
            raise TypeError("give either config=EnvConfig(...) or keyword arguments, not both")
        self.config = config if config is not None else make_config(**kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or "
                             f"None, got {render_mode!r}")
        self.render_mode = render_mode
        self.world = make_world(self.config)
        self.possible_agents = [f"corobot_{i}" for i in range(self.world.m)]
        self.agent_index = {a: i for i, a in enumerate(self.possible_agents)}
        self.max_tasks = self.world.capacity
        self._obs_builder = ObservationBuilder(self.world)
        self._renderer = None
        self.agents: list[str] = []
        self._seed: int | None = None
        # one space object per agent, as PettingZoo's API test expects; kept on the instance
        # (a functools.cache on the method would keep every env alive)
        self._observation_spaces: dict[str, gymnasium.spaces.Space] = {}
        self._action_spaces: dict[str, gymnasium.spaces.Space] = {}

    # ----------------------------------------------------------------- spaces
    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        space = self._observation_spaces.get(agent)
        if space is None:
            self._check_agent(agent)
            b = self._obs_builder
            mask_key = "action_mask" if self.config.action_mode == "allocate" else "claimable"
            space = self._observation_spaces[agent] = gymnasium.spaces.Dict({
                "observation": gymnasium.spaces.Box(b.low, b.high, dtype=np.float32),
                mask_key: gymnasium.spaces.Box(0, 1, (self.max_tasks + 1,), dtype=np.int8),
            })
        return space

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        space = self._action_spaces.get(agent)
        if space is None:
            self._check_agent(agent)
            if self.config.action_mode == "wheels":
                top = self.config.robot.max_wheel_speed
                space = gymnasium.spaces.Box(-top, top, (2,), dtype=np.float32)
            else:
                space = gymnasium.spaces.Discrete(self.max_tasks + 1)
            self._action_spaces[agent] = space
        return space

    def _check_agent(self, agent: str) -> None:
        if agent not in self.agent_index:
            raise KeyError(f"unknown agent {agent!r}; agents are {self.possible_agents[0]} .. "
                           f"{self.possible_agents[-1]}")

    @property
    def observation_layout(self) -> dict[str, Any]:
        """Names and offsets of the flat observation, for users who slice it."""
        lay = self._obs_builder.layout
        return {"own": lay.own_names, "task_offset": lay.task_offset,
                "task_features": TASK_FEATURES, "mate_offset": lay.mate_offset,
                "mate_features": MATE_FEATURES, "size": lay.size}

    # ----------------------------------------------------------------- API
    def reset(self, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict[str, dict], dict[str, dict]]:
        if seed is not None:
            self._seed = seed
        elif self._seed is None:
            self._seed = int(np.random.SeedSequence().generate_state(1)[0])
        else:  # a fresh episode from the seeded stream, as Gymnasium envs do
            self._seed = int(np.random.SeedSequence(self._seed).generate_state(1)[0])
        self.world.reset(self._seed)
        self.agents = [a for a, i in self.agent_index.items() if self.world.alive[i]]
        reset_events = tuple(self.world.events)
        self._events_seen = len(reset_events)
        if self.world.wheel_override is None and self.config.action_mode == "wheels":
            self.world.set_wheels(np.zeros((self.world.m, 2)))
        obs = self._observations(self.agents)
        infos = self._infos(self.agents, self.world.board_view(reset_events), {}, {}, [])
        if self.render_mode == "human":
            self.render()
        return obs, infos

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("step() called with no agents in play; call reset()")
        w = self.world
        unknown = [a for a in actions if a not in self.agent_index]
        if unknown:
            raise ValueError(f"actions for unknown agent(s) {unknown}")
        dead = [a for a in actions if a not in self.agents]
        if dead:
            raise ValueError(f"actions for agent(s) no longer in play: {dead}")
        acting = list(self.agents)
        t0 = w.time
        work_before = not w.finished
        invalid: dict[str, int] = {}
        lost: list[int] = []
        if self.config.action_mode == "wheels":
            w.set_wheels(self._wheel_commands(actions))
            w.advance("duration", self.config.control_period)
        else:
            claims = self._claims(actions, invalid)
            lost = w.resolve_claims(claims)
            if self.config.decision_mode == "event":
                w.advance("event")
            else:
                w.advance("duration", self.config.fixed_period)
        events = tuple(w.events[self._events_seen:])
        self._events_seen = len(w.events)
        elapsed = (w.time - t0) if work_before else 0.0
        counts = reward_terms(events, elapsed, sum(invalid.values()))
        reward = team_reward(counts, self.config.rewards)
        finished, truncated = w.finished, w.truncated and not w.finished
        terminations = {a: bool(finished or not w.alive[self.agent_index[a]]) for a in acting}
        truncations = {a: bool(truncated and not terminations[a]) for a in acting}
        self.agents = [a for a in acting if not (terminations[a] or truncations[a])]
        obs = self._observations(acting)
        infos = self._infos(acting, self.world.board_view(events), counts, invalid, lost)
        rewards = dict.fromkeys(acting, reward)
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    # ----------------------------------------------------------------- actions
    def _claims(self, actions: Mapping[str, Any], invalid: dict[str, int]) -> dict[int, int]:
        space = self.action_space(self.possible_agents[0])
        claimable = self.world.claimable()
        claims: dict[int, int] = {}
        for agent, action in actions.items():
            if isinstance(action, (bool, np.bool_)) or not isinstance(
                    action, (int, np.integer)) and not (
                    isinstance(action, np.ndarray) and action.shape == () and
                    np.issubdtype(action.dtype, np.integer)):
                raise ValueError(f"action for {agent} must be an integer in [0, "
                                 f"{space.n - 1}], got {action!r}")
            a = int(action)
            if not 0 <= a < space.n:
                raise ValueError(f"action {a} for {agent} is outside Discrete({space.n})")
            if a == 0:
                continue
            i = self.agent_index[agent]
            if not claimable[i, a - 1]:
                if self.config.invalid_action == "raise":
                    raise ValueError(self._why_masked(agent, a))
                invalid[agent] = invalid.get(agent, 0) + 1
                continue
            claims[i] = a - 1
        return claims

    def _why_masked(self, agent: str, action: int) -> str:
        i, task = self.agent_index[agent], action - 1
        w, b = self.world, self.world.board
        if w.status[i] != Status.FREE:
            why = f"the robot is {Status(w.status[i]).name.lower()} (holds task {w.task[i]})"
        elif not b.arrived[task]:
            why = "the task has not arrived"
        elif b.complete[task]:
            why = "the task is complete"
        elif b.assigned[task] >= 0:
            why = f"robot {b.assigned[task]} holds the task"
        else:
            why = "the robot already inspected the task"
        return f"masked action {action} (claim task {task}) for {agent}: {why}"

    def _wheel_commands(self, actions: Mapping[str, Any]) -> np.ndarray:
        top = self.config.robot.max_wheel_speed
        wheels = np.zeros((self.world.m, 2))
        for agent, action in actions.items():
            a = np.asarray(action, dtype=float)
            if a.shape != (2,):
                raise ValueError(f"wheel action for {agent} must have shape (2,), got "
                                 f"{a.shape}")
            if not np.isfinite(a).all():
                raise ValueError(f"wheel action for {agent} is not finite: {a.tolist()}")
            if (np.abs(a) > top + 1e-6).any():
                raise ValueError(f"wheel action for {agent} {a.tolist()} exceeds the wheel "
                                 f"speed limit of {top} m/s")
            wheels[self.agent_index[agent]] = a
        return wheels

    # ----------------------------------------------------------------- public extras
    def retire(self, agent: str) -> None:
        """Terminate a free robot's controller (its schedule is done): it leaves ``agents``
        at the next step and its clock stops now."""
        self._check_agent(agent)
        try:
            self.world.retire(self.agent_index[agent])
        except AllocationRuleError as exc:
            raise ValueError(f"{agent}: {exc}") from None

    def fail(self, agent: str) -> None:
        """Break ``agent``'s robot down now (a failure, as the ``faults`` section schedules
        them): it stops, sends nothing and leaves ``agents`` at the next step; in the ideal
        mode the task it held is released at once, in the distributed mode when its
        teammates miss its heartbeat."""
        self._check_agent(agent)
        try:
            self.world.fail(self.agent_index[agent])
        except AllocationRuleError as exc:
            raise ValueError(f"{agent}: {exc}") from None

    def broadcast(self, agent: str, kind: str, copies: int = 1, payload: tuple | None = None,
                  seq: int | None = None) -> None:
        """A protocol message from ``agent`` to every teammate in play (kinds and payloads:
        :mod:`mrta_env.sim.radio`).

        Ideal coordination: ``copies`` messages of ``kind`` (BID, ACCEPT, PERFORMED, TASK,
        PRICE) are only counted, for the message and byte metrics (a BID beyond the first of
        a decision counts as a re-bid). Distributed coordination: one real message, sent now,
        of an allocator's own kind (BID, PRICE, PLAN; the robots' software sends ACCEPT,
        PERFORMED, TASK and HELLO itself) with its ``payload`` (BID: ``(task, value)``;
        PRICE: ``(task, price)``; PLAN: ``(robot, (task, ...))``) and optional ``seq`` (the
        bidding round of a BID); it reaches the teammates' ``infos[agent]["inbox"]``
        subject to loss, latency and range."""
        self._check_agent(agent)
        w, i = self.world, self.agent_index[agent]
        if w.net is None:
            if isinstance(copies, bool) or not isinstance(copies, (int, np.integer)):
                raise ValueError(f"copies for {agent} must be an integer >= 0, got {copies!r}")
            w.radio.broadcast(kind, i, w.alive, int(copies))
            if kind == "BID" and copies > 1:
                w.rebids[i] += int(copies) - 1
            return
        if not w.alive[i]:
            raise ValueError(f"{agent} is out of play and cannot send")
        w.send_protocol(kind, i, check_payload(agent, kind, payload), seq)

    def set_timer(self, agent: str, at: float) -> None:
        """Distributed coordination: wake ``agent``'s allocator at simulation time ``at``
        (s; ``inf`` cancels): a step returns then, with ``infos[agent]["timer"]`` True."""
        self._check_agent(agent)
        if self.world.net is None:
            raise ValueError("set_timer is for coordination='distributed'")
        at = float(at)
        if not (at == at):
            raise ValueError(f"timer for {agent} must be a time in s, got {at!r}")
        self.world.net.set_timer(self.agent_index[agent], at)

    def metrics(self) -> dict[str, Any]:
        """Completion time and per-robot metrics of the episode so far (see
        :mod:`mrta_env.api.metrics`)."""
        return episode_metrics(self.world, self.possible_agents)

    @property
    def inspections(self) -> list[tuple[float, str, int]]:
        """Log of inspections: ``(time s, agent, task id)`` in the order they happened."""
        return [(t, self.possible_agents[r], k) for t, r, k in self.world.inspections]

    # ----------------------------------------------------------------- observations
    def _observations(self, agents: list[str]) -> dict[str, dict[str, np.ndarray]]:
        w = self.world
        claimable = w.claimable()
        flat = self._obs_builder.build(claimable)
        masks = np.zeros((w.m, self.max_tasks + 1), dtype=np.int8)
        masks[:, 0] = 1
        masks[:, 1:] = claimable
        key = "action_mask" if self.config.action_mode == "allocate" else "claimable"
        out = {}
        for a in agents:
            i = self.agent_index[a]
            out[a] = {"observation": flat[i], key: masks[i]}
        return out

    def _infos(self, agents: list[str], board: BoardView, counts: dict[str, float],
               invalid: dict[str, int], lost: list[int]) -> dict[str, dict]:
        w = self.world
        out = {}
        for a in agents:
            i = self.agent_index[a]
            view = board if w.net is None else belief_view(w, i, board.events)
            out[a] = {"pose": view.poses[i], "status": STATUS_NAMES[w.status[i]],
                      "task": int(w.task[i]), "board": view, "reward_terms": counts,
                      "invalid_action": invalid.get(a, 0), "claim_lost": i in lost}
            if w.net is not None:
                out[a]["inbox"] = w.net.take_mail(i)
                out[a]["timer"] = bool(w.timer_fired[i])
        if w.net is not None:
            w.timer_fired[:] = False
        return out

    # ----------------------------------------------------------------- rendering
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass "
                                  "render_mode='rgb_array' or 'human' to the env")
            return None
        if not self.world.ready:
            raise RuntimeError("call reset() before render()")
        from ..render.renderer import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.config, mode=self.render_mode)
        return self._renderer.render(self.world.render_state())

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def state(self) -> np.ndarray:
        """Global state: every robot's observation vector, concatenated."""
        return self._obs_builder.build(self.world.claimable()).reshape(-1)
