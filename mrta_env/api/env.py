"""The PettingZoo ParallelEnv over a world of :mod:`mrta_env.sim` (a thin layer: spaces,
observations, rewards, terminations, infos, rendering)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from ..config import EnvConfig, make_config
from ..sim import make_world
from ..sim.views import BoardView, belief_views
from .actions import claims_of, wheel_commands
from .ends import episode_ends
from .extras import EnvExtras
from .infos import agent_infos
from .modes import FeatureMode, make_mode
from .rewards import reward_terms, team_reward
from .spaces import SpaceBook

MAX_STILL_STEPS = 10_000  # steps in a row without the clock moving before a livelock error


class MRTAParallelEnv(EnvExtras, ParallelEnv):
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

    With ``observation="features"`` the actions are *slot actions*, ``Discrete(k_tasks + 1)``
    whatever the team and task count: ``0`` = no new assignment, ``j >= 1`` = claim the task
    in slot ``j - 1`` of the agent's last observation (``infos[agent]["slots"]`` names it);
    the mask allows exactly the filled slots (and 0).

    ``action_mode="wheels"``: ``Box(-max_wheel_speed, max_wheel_speed, (2,), float32)``, the
    left and right wheel rim speeds (m/s); the controller is bypassed and a free robot that
    drives onto a claimable task claims and inspects it. NaN, infinite or out-of-range wheel
    speeds raise ``ValueError``.

    ## Observation Space

    ``Dict(observation=Box(float32, (D,)), action_mask=Box(int8 0/1, (A,)))`` with ``A`` the
    number of actions (in wheels mode the mask key is ``claimable``, ``A = max_tasks + 1``).
    ``observation="full"`` (default): ``D = 14 + k + 9 * max_tasks + 4 * (num_robots - 1)``
    with ``k`` IR sensors (4 by default); ``"own"``: the own block only, ``D = 14 + k``:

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

    ``observation="features"``: the count-independent vector of :mod:`mrta_env.api.features`
    (the learned allocator's), ``Box(-10, 10, (10 + 9 * k_tasks + 6 * k_mates,))``, 82 numbers
    with the default ``features={"k_tasks": 6, "k_mates": 3}``; scaled, dimensionless:

    | block | element | scale |
    |-------|---------|-------|
    | own (10) | free (may claim now) | 0/1 |
    | | own GPS x, y | / half_extent (10 m) |
    | | tasks I may claim | / 24 |
    | | free robots in play; robots in play | / 20 |
    | | tasks on the board | / 24 |
    | | inspections left on the board | / 100 |
    | | simulation time | / 300 s |
    | | more tasks will arrive | 0/1 |
    | task slot (9 each, the ``k_tasks`` nearest tasks I may claim) | filled | 0/1 |
    | | dx, dy to the task; distance | / 10 m; / 20 m |
    | | inspections left | / 5 |
    | | free robots that may claim it and are nearer than me (at most 4) | / 4 |
    | | my distance minus the nearest other such robot's | / 10 m |
    | | free robots that may claim it | / 20 |
    | | density: sum of 1 / max(d, 1 m) over the other tasks on the board | / 5 |
    | teammate slot (6 each, the ``k_mates`` nearest in play) | filled | 0/1 |
    | | dx, dy to it; distance | / 10 m; / 20 m |
    | | free | 0/1 |
    | | its distance to the nearest task it may claim (40 m if none) | / 20 m |

    A robot out of play (retired; see Episode End) observes zeros and may only take action 0.

    ## Infos

    ``infos="full"`` (default): ``pose`` (own GPS pose), ``status`` (a word), ``task``,
    ``in_play``, ``time``, ``board`` (a :class:`BoardView`, the same object for every agent),
    ``reward_terms`` (a dict), ``invalid_action``, ``claim_lost`` and, with features,
    ``slots``. ``infos="numeric"``: the same keys without ``board``, every value a number or
    a fixed-shape array (status as its code, ``reward_terms`` an array), as TorchRL needs;
    see :mod:`mrta_env.api.infos`. In either mode :meth:`board_view` gives an agent's view of
    the task board (what scripted allocators read; :func:`policies.rollout` fetches it when
    the infos have none).

    ## State

    :meth:`state` is every robot's observation vector (the ``observation`` entry, zeros for
    robots out of play) concatenated in index order; :attr:`state_space` is its
    ``Box(float32, (num_robots * D,))``, for centralized critics.

    ## Rewards

    A team reward, the same for every agent in play: named terms times weights from
    ``rewards`` (see :mod:`mrta_env.api.rewards`): ``time`` (-1 per simulated second while
    work remains), ``inspection`` (+1 each), ``completion`` (+5 per completed task),
    ``invalid`` (-1 per ignored masked claim). A robot already out of play gets 0.

    ## Starting State

    Robots start at the same poses every run (``start_poses`` or the default deployment of
    :mod:`mrta_env.sim.deployment`), free. Tasks due at t = 0 are on the board.

    ## Episode End

    Termination when every task is complete and no more will arrive (every agent terminates).
    A robot whose controller terminates (it is free and can inspect no task on the board and
    no more tasks will arrive, or the allocator retired it with :meth:`retire`) is out of
    play and its clock stops. ``agent_set="shrinking"`` (default): it terminates alone and
    leaves ``agents``. ``agent_set="constant"``: it stays in ``agents`` until the episode ends,
    observing zeros, only action 0 valid, reward 0, never terminated before the end (what
    SuperSuit's vector envs and TorchRL's fixed agent groups need). Truncation at
    ``max_time`` seconds. The observation returned by the step that ends the episode is a real
    one for every robot that was in play when the step began.

    ## Stepping

    Physics runs at ``physics_dt`` (1/60 s), sensing, radio, controller and task events every
    ``control_period`` (0.1 s). ``decision_mode="event"`` (default): one ``step`` runs until
    a decision is due (a task arrived, an inspection was performed or a task completed, and
    some free robot has a claimable task) or the episode ends. ``decision_mode="fixed"``: one
    ``step`` lasts ``fixed_period`` seconds. Wheels mode steps one control period.

    ## Integrations

    TorchRL's ``PettingZooWrapper``: ``infos="numeric"``, ``agent_set="constant"``. SuperSuit:
    ``agent_set="constant"``. RLlib's ``ParallelPettingZooEnv``: as is, with the masking RLModule
    of ``train.rllib``. One robot as a Gymnasium env: ``gymnasium.make("mrta/SingleRobot-v0")``
    (:mod:`mrta_env.api.single`). The README has an example of each.

    ## Arguments

    ``mrta_env.parallel_env(render_mode=None, **config)``: any :class:`EnvConfig` key, for
    example ``num_robots``, ``task_file`` or ``tasks``, ``arrivals`` (``"static"``,
    ``"scheduled"``, ``"poisson"`` or a dict of :class:`ArrivalConfig` keys), ``max_time``,
    ``decision_mode``, ``action_mode``, ``invalid_action``, ``start_poses``, ``observation``
    (``"full"``, ``"own"`` or ``"features"``), ``features`` (``k_tasks``, ``k_mates``,
    ``half_extent``), ``infos`` (``"full"`` or ``"numeric"``), ``agent_set``
    (``"shrinking"`` or ``"constant"``) and the sections ``arena``, ``robot``, ``sensors``,
    ``radio``, ``controller``, ``inspection``, ``rewards`` as dicts. An unknown key raises
    ``ConfigError`` naming it. ``render_mode``: ``"human"`` (pygame window) or
    ``"rgb_array"``.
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
        m = self.world.m
        self.possible_agents = [f"corobot_{i}" for i in range(m)]
        self.agent_index = {a: i for i, a in enumerate(self.possible_agents)}
        self.max_tasks = self.world.capacity
        self._mode = make_mode(self.world)
        self._spaces = SpaceBook(self.config, self._mode, m)
        self._renderer = None
        self.agents: list[str] = []
        self._seed: int | None = None
        self._board: BoardView | None = None
        self._still_steps = 0  # steps in a row without the clock moving (distributed mode)
        self._observed = np.zeros(m, dtype=bool)  # robots in play at the last observation
        self._obs = np.zeros((m, self._mode.box.shape[0]), dtype=np.float32)
        self._masks = np.zeros((m, self._mode.n_actions), dtype=np.int8)

    # ----------------------------------------------------------------- spaces
    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        self._check_agent(agent)
        return self._spaces.observation(agent)

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        self._check_agent(agent)
        return self._spaces.action(agent)

    @property
    def state_space(self) -> gymnasium.spaces.Box:
        """The space of :meth:`state`: ``Box(float32, (num_robots * D,))``."""
        return self._spaces.state

    def state(self) -> np.ndarray:
        """Global state (float32, ``(num_robots * D,)``): every robot's current observation
        vector in index order, zeros for robots out of play; inside :attr:`state_space`."""
        if self._board is None:
            raise RuntimeError("call reset() before state()")
        return self._obs.reshape(-1).copy()

    def _check_agent(self, agent: str) -> None:
        if agent not in self.agent_index:
            raise KeyError(f"unknown agent {agent!r}; agents are {self.possible_agents[0]} .. "
                           f"{self.possible_agents[-1]}")

    @property
    def observation_layout(self) -> dict[str, Any]:
        """Names and offsets of the observation vector's blocks, for users who slice it."""
        return self._mode.layout()

    # ----------------------------------------------------------------- API
    def reset(self, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict[str, dict], dict[str, dict]]:
        if seed is not None:
            self._seed = seed
        elif self._seed is None:
            self._seed = int(np.random.SeedSequence().generate_state(1)[0])
        else:  # a fresh episode from the seeded stream, as Gymnasium envs do
            self._seed = int(np.random.SeedSequence(self._seed).generate_state(1)[0])
        w = self.world
        w.reset(self._seed)
        constant = self.config.agent_set == "constant"
        alive = w.alive
        self.agents = [a for a, i in self.agent_index.items() if constant or alive[i]]
        self._still_steps = 0
        reset_events = tuple(w.events)
        self._events_seen = len(reset_events)
        if w.wheel_override is None and self.config.action_mode == "wheels":
            w.set_wheels(np.zeros((w.m, 2)))
        self._publish(w.board_view(reset_events), w.alive.copy())
        obs = self._observations(self.agents)
        infos = self._infos(self.agents, {}, {}, [])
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
        in_play = set(self.agents)
        dead = [a for a in actions if a not in in_play]
        if dead:
            raise ValueError(f"actions for agent(s) no longer in play: {dead}")
        acting = list(self.agents)
        live_before = self._observed.copy()
        t0, work_before = w.time, not w.finished
        invalid: dict[str, int] = {}
        lost: list[int] = []
        if self.config.action_mode == "wheels":
            w.set_wheels(wheel_commands(actions, self.agent_index, w.m,
                                        self.config.robot.max_wheel_speed))
            w.advance("duration", self.config.control_period)
        else:
            claims = claims_of(actions, self.agent_index, w, self._mode,
                               self.config.invalid_action == "raise", invalid)
            lost = w.resolve_claims(claims)
            if self.config.decision_mode == "event":
                w.advance("event")
            else:
                w.advance("duration", self.config.fixed_period)
        self._check_livelock(t0)
        events = tuple(w.events[self._events_seen:])
        self._events_seen = len(w.events)
        counts = reward_terms(events, (w.time - t0) if work_before else 0.0,
                              sum(invalid.values()))
        reward = team_reward(counts, self.config.rewards)
        terminations, truncations = episode_ends(w, acting, self.agent_index,
                                                 self.config.agent_set)
        over = w.finished or w.truncated
        self.agents = [a for a in acting if not (terminations[a] or truncations[a])] \
            if any(terminations.values()) or any(truncations.values()) else acting
        self._publish(w.board_view(events), live_before if over else w.alive.copy())
        obs = self._observations(acting)
        infos = self._infos(acting, counts, invalid, lost)
        if np.count_nonzero(live_before) == len(live_before):  # all (cheaper on a few)
            rewards = dict.fromkeys(acting, reward)
        else:
            live, index = live_before.tolist(), self.agent_index
            rewards = {a: reward if live[index[a]] else 0.0 for a in acting}
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def _check_livelock(self, t0: float) -> None:
        """Distributed mode: steps return without the clock moving while robots have mail; an
        allocator protocol that answers every message with messages would never let time
        move. Raise after :data:`MAX_STILL_STEPS` such steps in a row."""
        if self.world.time > t0:
            self._still_steps = 0
            return
        self._still_steps += 1
        if self._still_steps > MAX_STILL_STEPS:
            raise RuntimeError(f"{MAX_STILL_STEPS} steps in a row at t = {t0:.3f} s without "
                               "the clock moving: the allocators' messages answer each other "
                               "for ever (a protocol livelock)")

    def _publish(self, board: BoardView, observed: np.ndarray) -> None:
        """Observe every robot (``observed``: those in play) and keep the board view (the
        truth; in the distributed mode each robot's belief is built from it on demand)."""
        self._board = board
        self._beliefs: list[BoardView] = []
        self._observed = observed
        view = None if self.world.net is None else self._belief_of
        self._obs, self._masks = self._mode.observe(board, observed, view)

    def _belief_of(self, robot: int) -> BoardView:
        """``robot``'s belief view at this decision (distributed mode; every robot's is
        built at the first ask)."""
        assert self._board is not None
        if not self._beliefs:
            self._beliefs = belief_views(self.world, self._board.events)
        return self._beliefs[robot]

    # ----------------------------------------------------------------- observations
    def _observations(self, agents: list[str]) -> dict[str, dict[str, np.ndarray]]:
        key, index = self._spaces.mask_key, self.agent_index
        obs, masks = list(self._obs), list(self._masks)  # row views, made in one C loop
        if len(agents) == len(obs):  # every robot, in index order: row k is agents[k]'s
            return {a: {"observation": o, key: k} for a, o, k in zip(agents, obs, masks)}
        return {a: {"observation": obs[i], key: masks[i]}
                for a, i in zip(agents, [index[a] for a in agents])}

    def _infos(self, agents: list[str], counts: dict[str, float], invalid: dict[str, int],
               lost: list[int]) -> dict[str, dict]:
        assert self._board is not None
        w = self.world
        slots = self._mode.slots if isinstance(self._mode, FeatureMode) else None
        # ideal mode: one view, the truth, shared by every agent
        views = self._board if w.net is None else {
            a: self._belief_of(self.agent_index[a]) for a in agents}
        out = agent_infos(agents, self.agent_index, views, counts, invalid, lost,
                          self.config.infos == "numeric", slots)
        if w.net is not None:
            for a in agents:
                i = self.agent_index[a]
                out[a]["inbox"] = w.net.take_mail(i)
                out[a]["timer"] = bool(w.timer_fired[i])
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
