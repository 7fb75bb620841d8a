"""The PettingZoo ParallelEnv over a world of :mod:`mrta_env.sim` (a thin layer: spaces,
observations, rewards, terminations, infos, rendering, and the commands and radio of the
allocators)."""

from __future__ import annotations

import warnings
from collections import Counter
from collections.abc import Iterable, Mapping
from typing import Any

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from ..config import EnvConfig, make_config
from ..sim import make_world
from ..sim.coordination import is_system_kind
from ..sim.guards import LivelockError
from ..sim.messages import MessageKind
from ..sim.tasks import AllocationRuleError
from ..sim.views import BoardView
from ..worlds import path as world_path
from .actions import claims_of, wheel_commands
from .ends import episode_ends
from .infos import agent_infos
from .metrics import episode_metrics
from .modes import FeatureMode, make_mode
from .rewards import reward_terms, team_reward
from .spaces import SpaceBook
from .tables import action_table, feature_table, observation_table, reward_table

__all__ = ["DEFAULT_WORLD", "MAX_STILL_STEPS", "MRTAParallelEnv", "RESET_OPTIONS",
           "ResetOptionWarning", "UnknownAgentError", "with_default_world"]

MAX_STILL_STEPS = 10_000  # steps in a row without the clock moving before a livelock error
RESET_OPTIONS = ("auto_retire",)  # what reset(options=...) accepts
DEFAULT_WORLD = "t12_w00"  # the shipped world of an env built without a task source


class ResetOptionWarning(UserWarning):
    """``reset(options=...)`` was given a key it does not know, and ignored it (a typo such
    as ``auto_retier`` would otherwise pass unnoticed)."""


def with_default_world(config: Mapping[str, Any]) -> dict[str, Any]:
    """``config`` with ``task_file`` set to the shipped world :data:`DEFAULT_WORLD` when it
    names no task source (neither ``task_file`` nor ``tasks``) and its arrivals need one
    (every mode but ``"poisson"``, which draws its own tasks)."""
    out = dict(config)
    if out.get("task_file") is not None or out.get("tasks") is not None:
        return out
    arrivals = out.get("arrivals")
    mode = (arrivals if isinstance(arrivals, str)
            else arrivals.get("mode") if isinstance(arrivals, Mapping)
            else getattr(arrivals, "mode", None))
    if mode != "poisson":
        out["task_file"] = str(world_path(DEFAULT_WORLD))
    return out


class UnknownAgentError(KeyError, ValueError):
    """An agent name that is not one of the env's ``possible_agents`` (a ``KeyError`` for
    lookups such as ``observation_space``, a ``ValueError`` for commands)."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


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

    ``mrta_env.parallel_env()`` with no argument is a documented default: 5 robots on the
    shipped thesis world ``t12_w00`` (:data:`DEFAULT_WORLD`: 12 tasks, 3 to 5 inspections
    each), physics motion, ideal coordination, one step per decision event, masked claims
    ignored, truncation at ``max_time`` = 1800 s. ``mrta_env.env()`` is its AEC form,
    ``mrta_env.raw_env()`` the AEC form without PettingZoo's order-enforcing wrapper, and
    ``from mrta_env import mrta_v0`` the versioned module of all three (``metadata["name"]``).

    ## Action Space

    {{action table}}

    A claim is valid only when the action mask allows it: the robot is free and the task has
    arrived, is not complete, is held by no robot and was not inspected by this robot (and,
    where tasks require sensor types, the robot carries the one the task needs). When
    several robots claim one task in one step, the nearest (GPS) wins, ties to the lower
    index; the others stay free (``infos[agent]["claim_lost"]``). Agents missing from the
    action dict take action 0. With slot actions the mask allows exactly the filled slots
    (and 0). NaN, infinite or out-of-range wheel speeds raise ``ValueError``.

    A masked action, by default (``invalid_action="ignore"``), is dropped as if the agent had
    taken action 0, counted in ``infos[agent]["invalid_action"]`` and penalised by the
    ``invalid`` reward term (-1 each). That default is chosen so that the PettingZoo user's
    tools work unchanged: ``pettingzoo.test.parallel_seed_test`` and ``max_cycles_test``
    sample actions with ``action_space(agent).sample()``, without the mask, as do learners
    that do not mask; they get a penalty, not a crash. ``invalid_action="raise"`` raises
    ``ValueError`` naming the agent, the action and why it is masked, for debugging an
    allocator (:func:`policies.make_env` sets it for the allocators of :mod:`policies`, so
    that a masked claim of theirs is an error in every run of the evaluation grid).

    ## Observation Space

    ``Dict(observation=Box(float32, (D,)), action_mask=Box(int8 0/1, (A,)))`` with ``A`` the
    number of actions (in wheels mode the mask key is ``claimable``, ``A = max_tasks + 1``).
    ``observation="full"`` (default): ``D = 14 + k + 9 * max_tasks + 4 * (num_robots - 1)``
    with ``k`` IR sensors (4 by default: the indices below); ``"own"``: the own block only,
    ``D = 14 + k``; ``"none"``: ``D = 0``, the mask alone (what the scripted allocators read,
    with :meth:`board_view`). :attr:`observation_layout` gives the names and offsets.

    {{observation table}}

    Slots of tasks not on the board (not yet arrived, or complete) hold zeros apart from the
    remaining count and the flags. Values are clipped into the Box bounds.

    ``observation="features"``: the count-independent vector of :mod:`mrta_env.api.features`
    (the learned allocator's), ``Box(-10, 10, (10 + 9 * k_tasks + 6 * k_mates,))``, 82 numbers
    with the default ``features={"k_tasks": 6, "k_mates": 3}``; scaled, dimensionless:

    {{feature table}}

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
    ``rewards`` (see :mod:`mrta_env.api.rewards`); a robot already out of play gets 0. The
    counts follow ``objective``: with ``"weighted_completion"`` the time term counts
    priority-weighted task-seconds and completions count their priorities.

    {{reward table}}

    ## Starting State

    Robots start at the same poses every run (``start_poses`` or the default deployment of
    :mod:`mrta_env.sim.deployment`), free. Tasks due at t = 0 are on the board (with
    ``discovery``, only those within a robot's detection radius: the others are hidden).

    ## Episode End

    Termination when every task is complete (or expired at its deadline) and no more will
    arrive, when the tasks left can
    never complete (each needs more inspections than the robots still in play that have not
    inspected it: after failures or retirements), or when no robot is left in play (every
    agent terminates). ``metrics()["end_reason"]`` says which: ``"complete"``, ``"expired"``
    (every task complete or expired, some expired), ``"stranded"``
    (``stranded_by``: ``"failures"``, ``"retirements"`` or both), ``"truncated"``, or, with
    ``discovery`` (tasks hidden until a robot comes within range; free robots explore),
    ``"undiscovered"``: the search of the coverage grid was exhausted with tasks never found.
    A robot whose controller terminates (it is free and can inspect no task on the board and
    no more tasks will arrive, or the allocator retired it with :meth:`retire`) is out of
    play and its clock stops. ``agent_set="shrinking"`` (default): it terminates alone and
    leaves ``agents``. ``agent_set="constant"``: it stays in ``agents`` until the episode ends,
    observing zeros, only action 0 valid, reward 0, never terminated before the end (what
    SuperSuit's vector envs and TorchRL's fixed agent groups need). Truncation (every agent
    not terminated) at ``max_time`` seconds of simulated time or, with ``max_cycles`` set,
    after ``max_cycles`` decision steps (calls of :meth:`step`), whichever comes first; the
    attribute :attr:`max_cycles` may be set between episodes (PettingZoo's API test does).
    ``metrics()["truncated"]`` says either. The observation returned by the step that ends
    the episode is a real one for every robot that was in play when the step began.

    ## Reset

    ``reset(seed=None, options=None)``: the same seed gives the same episode; without a seed
    the next episode's seed is drawn from the previous one's stream. ``options`` takes
    ``{"auto_retire": bool}`` (an allocator's retire rule for this episode); any other key is
    ignored with a :class:`ResetOptionWarning` naming it. The warning stays on purpose: a
    mistyped option would otherwise change nothing, silently. PettingZoo's API tests pass
    ``options={"options": 1}`` to check that ``reset`` takes the argument, and so show that
    warning once per test; filter it with ``warnings.filterwarnings("ignore",
    category=mrta_env.ResetOptionWarning)`` if it is in the way.

    When tasks arrive over time the retire rule waits for the last arrival: while more tasks
    will arrive (the arrival schedule is public) no robot retires by itself, and the
    allocators' rules do the same (a Hungarian robot whose schedule is done waits for the
    re-plan). A robot that retired is not called back, so a later failure can strand tasks
    that it could have done (``stranded_by`` then names both).

    ## Stepping

    Physics runs at ``physics_dt`` (1/60 s), sensing, radio, controller and task events every
    ``control_period`` (0.1 s). ``decision_mode="event"`` (default): one ``step`` runs until
    a decision is due (a task arrived, an inspection was performed or a task completed, and
    some free robot has a claimable task) or the episode ends. ``decision_mode="fixed"``: one
    ``step`` lasts ``fixed_period`` seconds. Wheels mode steps one control period. A step
    runs at most :data:`~mrta_env.sim.guards.STEP_WORK_LIMIT` events or control ticks and
    then returns with nothing due (the next step carries on), so that a huge ``max_time``
    with nothing left to happen never keeps one call from returning.

    ## Integrations

    TorchRL's ``PettingZooWrapper``: ``infos="numeric"``, ``agent_set="constant"``. SuperSuit:
    ``agent_set="constant"``. RLlib's ``ParallelPettingZooEnv``: as is, with the masking RLModule
    of ``train.rllib``. One robot as a Gymnasium env: ``gymnasium.make("mrta/SingleRobot-v0")``
    (:mod:`mrta_env.api.single`). ``docs/integrations.md`` has a tested example of each.

    ## Arguments

    ``mrta_env.parallel_env(render_mode=None, **config)``: any :class:`EnvConfig` key, for
    example ``num_robots``, ``task_file`` or ``tasks``, ``arrivals`` (``"static"``,
    ``"scheduled"``, ``"poisson"`` or a dict of :class:`ArrivalConfig` keys), ``max_time``,
    ``decision_mode``, ``action_mode``, ``invalid_action``, ``start_poses``, ``observation``
    (``"full"``, ``"own"`` or ``"features"``), ``features`` (``k_tasks``, ``k_mates``,
    ``half_extent``), ``infos`` (``"full"`` or ``"numeric"``), ``agent_set``
    (``"shrinking"`` or ``"constant"``), ``max_cycles`` and the sections ``arena``,
    ``robot``, ``sensors``, ``radio``, ``controller``, ``inspection``, ``rewards`` as dicts.
    An unknown key raises ``ConfigError`` naming it. Without ``task_file`` or ``tasks`` (and
    with arrivals other than ``"poisson"``), the world is :data:`DEFAULT_WORLD`.

    ## Rendering

    ``render_mode="rgb_array"``: :meth:`render` returns an ``(H, W, 3)`` uint8 frame.
    ``"human"``: a pygame window, drawn at every :meth:`reset` and :meth:`step`;
    :meth:`render` returns None. On Linux without a display (no ``DISPLAY`` or
    ``WAYLAND_DISPLAY``, no ``SDL_VIDEODRIVER``) the window is SDL's dummy driver: nothing
    shows, and the first :meth:`step` of a human-mode episode says so with a
    ``RuntimeWarning``. Building, resetting and rendering one frame (what Gymnasium's
    ``check_env`` does for every declared render mode) does not warn.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "name": "mrta_v0",
                "is_parallelizable": True, "render_fps": 10}

    def __init__(self, render_mode: str | None = None, config: EnvConfig | None = None,
                 **kwargs: Any) -> None:
        if config is not None and kwargs:
            raise TypeError("give either config=EnvConfig(...) or keyword arguments, not both")
        self.config = config if config is not None else make_config(
            **with_default_world(kwargs))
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
        self._views: list[BoardView] | None = None  # each robot's own (distributed mode)
        self._extras: list[dict[str, Any]] | None = None  # per-robot infos of the mode
        self._still_steps = 0  # steps in a row without the clock moving (distributed mode)
        self.max_cycles: int | None = self.config.max_cycles  # decision steps (PettingZoo)
        self._cycles = 0  # steps of this episode
        self._cut = False  # the episode was truncated at max_cycles steps
        self._headless_said = False  # the human-mode warning without a display was given
        self._still_mail: Counter[str] = Counter()  # what those steps delivered
        self._observed = np.zeros(m, dtype=bool)  # robots in play at the last observation
        self._obs = np.zeros((m, self._mode.box.shape[0]), dtype=np.float32)
        self._masks = np.zeros((m, self._mode.n_actions), dtype=np.int8)

    # ----------------------------------------------------------------- spaces
    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        self._robot(agent)
        return self._spaces.observation(agent)

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        self._robot(agent)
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

    def _robot(self, agent: str) -> int:
        """The robot index of ``agent``; :class:`UnknownAgentError` names the agents."""
        i = self.agent_index.get(agent) if isinstance(agent, str) else None
        if i is None:
            raise UnknownAgentError(f"unknown agent {agent!r}; agents are "
                                    f"{self.possible_agents[0]} .. {self.possible_agents[-1]}")
        return i

    @property
    def observation_layout(self) -> dict[str, Any]:
        """Names and offsets of the observation vector's blocks, for users who slice it."""
        return self._mode.layout()

    # ----------------------------------------------------------------- API
    def reset(self, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict[str, dict], dict[str, dict]]:
        """Start an episode (the same seed, the same episode). ``options``:
        ``{"auto_retire": bool}`` overrides the config's ``auto_retire`` for this episode
        (an allocator's retire rule: :func:`policies.rollout` passes it); other keys are
        ignored with a :class:`ResetOptionWarning` (see the class docstring's Reset)."""
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS), key=str)
        if unknown:  # PettingZoo's API test passes options of its own: warn, do not raise
            warnings.warn(f"reset ignores the option(s) {unknown}; it knows "
                          f"{', '.join(RESET_OPTIONS)}", ResetOptionWarning, stacklevel=2)
        if seed is not None:
            self._seed = seed
        elif self._seed is None:
            self._seed = int(np.random.SeedSequence().generate_state(1)[0])
        else:  # a fresh episode from the seeded stream, as Gymnasium envs do
            self._seed = int(np.random.SeedSequence(self._seed).generate_state(1)[0])
        w = self.world
        w.reset(self._seed, auto_retire=options.get("auto_retire"))
        constant = self.config.agent_set == "constant"
        alive = w.alive
        self.agents = [a for a, i in self.agent_index.items() if constant or alive[i]]
        self._still_steps = 0
        self._cycles, self._cut = 0, False
        self._still_mail.clear()
        reset_events = tuple(w.events)
        self._events_seen = len(reset_events)
        if w.wheel_override is None and self.config.action_mode == "wheels":
            w.set_wheels(np.zeros((w.m, 2)))
        self._publish(w.board_view(reset_events), w.alive.copy())
        obs = self._observations(self.agents)
        infos = self._infos(self.agents, {}, {}, [])
        if self.render_mode == "human":
            self._draw()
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
        self._cycles += 1
        finished = w.finished
        cut = self.max_cycles is not None and self._cycles >= self.max_cycles
        self._cut = cut and not finished
        events = tuple(w.events[self._events_seen:])
        self._events_seen = len(w.events)
        objective = self.config.objective
        counts = reward_terms(events, (w.time - t0) if work_before else 0.0,
                              sum(invalid.values()), objective,
                              w.weighted_wait(t0, w.time) if objective ==
                              "weighted_completion" else 0.0, w.board.priority)
        reward = team_reward(counts, self.config.rewards)
        terminations, truncations = episode_ends(w, acting, self.agent_index,
                                                 self.config.agent_set, cut, finished)
        over = finished or w.truncated or cut
        self.agents = [a for a in acting if not (terminations[a] or truncations[a])] \
            if any(terminations.values()) or any(truncations.values()) else acting
        self._publish(w.board_view(events), live_before if over else w.alive.copy())
        self._check_livelock(t0)
        obs = self._observations(acting)
        infos = self._infos(acting, counts, invalid, lost)
        if np.count_nonzero(live_before) == len(live_before):  # all (cheaper on a few)
            rewards = dict.fromkeys(acting, reward)
        else:
            live, index = live_before.tolist(), self.agent_index
            rewards = {a: reward if live[index[a]] else 0.0 for a in acting}
        if self.render_mode == "human":
            self._draw()
            self._say_headless()
        return obs, rewards, terminations, truncations, infos

    def _check_livelock(self, t0: float) -> None:
        """Distributed mode: steps return without the clock moving while robots have mail; an
        allocator protocol that answers every message with messages would never let time
        move. After :data:`MAX_STILL_STEPS` such steps in a row, raise
        :class:`~mrta_env.sim.guards.LivelockError` naming the messages (kind, sender) and
        the timers that those steps handed to the allocators, most frequent first."""
        if self.world.time > t0:
            self._still_steps = 0
            self._still_mail.clear()
            return
        self._still_steps += 1
        for agent, extras in zip(self.possible_agents, self._extras or ()):
            self._still_mail.update(f"{m.kind} from {self.possible_agents[m.sender]}"
                                    for m in extras.get("inbox", ()))
            if extras.get("timer"):
                self._still_mail[f"timer of {agent}"] += 1
        if self._still_steps > MAX_STILL_STEPS:
            looping = ", ".join(f"{what} x {n}" for what, n in self._still_mail.most_common(8))
            raise LivelockError(f"{MAX_STILL_STEPS} steps in a row at t = {t0:.3f} s without "
                                "the clock moving: the allocators' messages answer each other "
                                f"for ever (a protocol livelock); delivered in those steps: "
                                f"{looping or 'nothing'}")

    def _publish(self, board: BoardView, observed: np.ndarray) -> None:
        """The step's outcome for the agents: the board view (the truth), each robot's own
        view (distributed mode), the messages and timers handed over (taken out of the
        coordination mode once, here), every robot's observation (``observed``: those in
        play)."""
        w = self.world
        self._board = board
        self._views = w.coordination.views(w, board)
        self._extras = w.coordination.collect(w)
        self._observed = observed
        views = self._views
        self._obs, self._masks = self._mode.observe(
            board, observed, None if views is None else views.__getitem__)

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
        """The infos of ``agents`` from the step's published outcome (no side effects)."""
        assert self._board is not None
        index = self.agent_index
        slots = self._mode.slots if isinstance(self._mode, FeatureMode) else None
        # ideal mode: one view, the truth, shared by every agent
        views = self._board if self._views is None else {
            a: self._views[index[a]] for a in agents}
        out = agent_infos(agents, index, views, counts, invalid, lost,
                          self.config.infos == "numeric", slots)
        if self._extras is not None:
            for a in agents:
                out[a].update(self._extras[index[a]])
        return out

    # ----------------------------------------------------------------- the allocators' side
    @property
    def scenario_features(self) -> frozenset[str]:
        """The scenario features this env's world uses beyond the thesis's
        (:data:`mrta_env.sim.scenario.FEATURES`: ``"priorities"`` under a weighted
        objective, ``"deadlines"`` when some task has one, ``"speeds"`` for a team of
        mixed top speeds); an allocator runs here only if
        it handles them all (:func:`policies.rollout` refuses it otherwise)."""
        return self.world.scenario.features

    def board_view(self, agent: str) -> BoardView:
        """What ``agent`` knows of the task board at the current decision: task positions,
        remaining inspections, holders, who inspected what, every robot's GPS pose and
        status, the events since the previous step (see :class:`BoardView`).

        With ``coordination="ideal"`` every agent's view is the truth and the same object;
        with ``coordination="distributed"`` it is the robot's own belief (the tasks it heard
        of, the holders and inspections it was told, its teammates' last broadcast poses:
        :meth:`mrta_env.sim.coordination.DistributedCoordination.views`), so ask per agent
        and do not assume two agents' views are equal."""
        i = self._robot(agent)
        if self._board is None:
            raise RuntimeError("call reset() before board_view()")
        return self._board if self._views is None else self._views[i]

    def retire(self, agent: str) -> None:
        """Terminate a free robot's controller (its schedule is done): it is out of play at
        the next step (with ``agent_set="shrinking"`` it leaves ``agents`` there) and its
        clock stops now. With ``discovery``, while tasks are hidden the request is declined
        and the robot keeps exploring."""
        i = self._robot(agent)
        try:
            self.world.retire(i)
        except AllocationRuleError as exc:
            raise ValueError(f"{agent}: {exc}") from None

    def fail(self, agent: str) -> None:
        """Break ``agent``'s robot down now (a failure, as the ``faults`` section schedules
        them): it stops, sends nothing and leaves ``agents`` at the next step; in the ideal
        mode the task it held is released at once, in the distributed mode when its
        teammates miss its heartbeat."""
        i = self._robot(agent)
        try:
            self.world.fail(i)
        except AllocationRuleError as exc:
            raise ValueError(f"{agent}: {exc}") from None

    def broadcast(self, agent: str, kind: MessageKind, copies: int = 1,
                  payload: tuple | None = None, seq: int | None = None) -> None:
        """A protocol message of a declared ``kind`` (:class:`~mrta_env.sim.messages.
        MessageKind`; an allocator declares its own) from ``agent`` to every teammate in play.

        Ideal coordination: ``copies`` messages of ``kind`` are only counted, for the message
        and byte metrics (a system kind, ACCEPT or PERFORMED, included: in this mode the
        allocator speaks for its robots' software; of a kind that counts re-bids, each copy
        beyond the first is a re-bid). Distributed coordination: one real message of an
        allocator's own kind (the robots' software sends ACCEPT, PERFORMED, TASK, HELLO and
        POSE itself), sent now, with its ``payload`` checked against the kind's schema and an
        optional ``seq`` (the bidding round of a bid); it reaches the teammates'
        ``infos[agent]["inbox"]`` subject to loss, latency and range."""
        i = self._robot(agent)
        w = self.world
        _check_kind(agent, kind)
        if not w.coordination.distributed:
            w.broadcast(i, kind, _copies(agent, copies))
            return
        if is_system_kind(kind):
            raise ValueError(f"{agent} may send only its allocator's own kinds in the "
                             f"distributed mode (its robot sends ACCEPT, PERFORMED, TASK, "
                             f"HELLO and POSE itself), not {kind.name}")
        if not w.alive[i]:
            raise ValueError(f"{agent} is out of play and cannot send")
        if seq is not None and (isinstance(seq, bool) or not isinstance(seq, (int, np.integer))
                                or not seq >= 0):
            raise ValueError(f"broadcast from {agent}: seq must be a whole number >= 0, got "
                             f"{seq!r}")
        w.broadcast(i, kind, 1, kind.check(agent, payload),
                    None if seq is None else int(seq))

    def broadcast_all(self, messages: Iterable[Any]) -> None:
        """:meth:`broadcast` of each of ``messages`` in order: objects with ``sender`` (an
        agent), ``kind``, ``copies``, ``payload`` and ``seq`` (a
        :class:`policies.Broadcast` has them). Ideal coordination: all of them checked, then
        counted in one pass (the same counts as one call each; nothing counted when one is
        refused); distributed: one :meth:`broadcast` each."""
        w = self.world
        if w.coordination.distributed:
            for msg in messages:
                self.broadcast(msg.sender, msg.kind, msg.copies, payload=msg.payload,
                               seq=msg.seq)
            return
        counted = []
        for msg in messages:
            i = self._robot(msg.sender)
            _check_kind(msg.sender, msg.kind)
            counted.append((i, msg.kind, _copies(msg.sender, msg.copies)))
        if counted:
            w.count_broadcasts(counted)

    def set_timer(self, agent: str, at: float) -> None:
        """Distributed coordination: wake ``agent``'s allocator at simulation time ``at``
        (s; ``inf`` cancels): a step returns then, with ``infos[agent]["timer"]`` True."""
        i = self._robot(agent)
        if self.config.coordination != "distributed":
            raise ValueError("set_timer is for coordination='distributed'")
        if not self.world.ready:
            raise RuntimeError("call reset() before set_timer()")
        at = float(at)
        if not (at == at):
            raise ValueError(f"timer for {agent} must be a time in s, got {at!r}")
        self.world.coordination.set_timer(i, at)

    def metrics(self) -> dict[str, Any]:
        """Completion time and per-robot metrics of the episode so far (see
        :mod:`mrta_env.api.metrics`); ``truncated`` is True too when the episode was cut at
        :attr:`max_cycles` steps."""
        out = episode_metrics(self.world, self.possible_agents)
        if self._cut:
            out["truncated"] = True
        return out

    @property
    def inspections(self) -> list[tuple[float, str, int]]:
        """Log of inspections: ``(time s, agent, task id)`` in the order they happened."""
        return [(t, self.possible_agents[r], k) for t, r, k in self.world.inspections]

    # ----------------------------------------------------------------- rendering
    def render(self) -> np.ndarray | None:
        """The current frame: an ``(H, W, 3)`` uint8 array in ``rgb_array`` mode; None in
        ``human`` mode, which draws into its window (see the class docstring's Rendering)."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass "
                                  "render_mode='rgb_array' or 'human' to the env")
            return None
        return self._draw()

    def _draw(self) -> np.ndarray | None:
        if not self.world.ready:
            raise RuntimeError("call reset() before render()")
        from ..render.renderer import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.config, mode=self.render_mode)
        return self._renderer.render(self.world.render_state())

    def _say_headless(self) -> None:
        """Once per env: a human-mode episode is being stepped with no display to show it."""
        if self._headless_said or self._renderer is None or not self._renderer.headless:
            return
        self._headless_said = True
        warnings.warn("no display found: human rendering uses SDL's dummy video driver (no "
                      "window); use render_mode='rgb_array' for frames", RuntimeWarning,
                      stacklevel=3)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _with_tables(doc: str) -> str:
    """``doc`` with its ``{{... table}}`` lines replaced by the tables of
    :mod:`mrta_env.api.tables`, indented as the line was (written once, in the code)."""
    tables = {"action": action_table, "observation": observation_table,
              "feature": feature_table, "reward": reward_table}
    out = []
    for line in doc.splitlines():
        name = line.strip()
        if name.startswith("{{") and name.endswith(" table}}"):
            indent = line[:len(line) - len(line.lstrip())]
            out += [indent + row for row in tables[name[2:-8]]().splitlines()]
        else:
            out.append(line)
    return "\n".join(out)


MRTAParallelEnv.__doc__ = _with_tables(MRTAParallelEnv.__doc__ or "")


def _check_kind(agent: str, kind: Any) -> None:
    """Refuse a message ``kind`` from ``agent`` that is not a declared MessageKind."""
    if not isinstance(kind, MessageKind):
        raise ValueError(f"broadcast from {agent}: kind must be a declared MessageKind "
                         f"(mrta_env.MessageKind), got {kind!r}")


def _copies(agent: str, copies: Any) -> int:
    """``copies`` of a counted message from ``agent``: a whole number >= 0."""
    if isinstance(copies, bool) or not isinstance(copies, (int, np.integer)) or copies < 0:
        raise ValueError(f"broadcast from {agent}: copies must be a whole number >= 0, got "
                         f"{copies!r}")
    return int(copies)
