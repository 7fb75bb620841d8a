"""The PettingZoo layer over :mod:`mrta_env.sim`: the ParallelEnv, its spaces and
observations, rewards, metrics, the count-independent observation features, and the
single-robot Gymnasium view.

May import gymnasium, PettingZoo, :mod:`mrta_env.config` and :mod:`mrta_env.sim`; never
:mod:`policies`, :mod:`baselines` or :mod:`train`. Rendering is imported lazily from
:mod:`mrta_env.render`.

| module | holds |
|--------|-------|
| ``env`` | :class:`MRTAParallelEnv` (its docstring is the manual) |
| ``modes`` | the observation modes: flat (full, own) with env actions, features with slot actions |
| ``observations`` | the flat per-robot observation vectors and their bounds |
| ``features`` | the fixed-size features that do not depend on team or task count |
| ``spaces`` | per-instance observation, action and state spaces |
| ``actions`` | action checks, claims, wheel commands, masked-action messages |
| ``infos`` | the per-agent infos, full or numeric |
| ``rewards`` | the named team-reward terms |
| ``metrics`` | episode, per-robot and per-task metrics (thesis 4.4) |
| ``sampler`` | fresh worlds per episode; a team run in the features mode as arrays |
| ``single`` | the single-robot Gymnasium env, registered as ``mrta/SingleRobot-v0`` |
"""

from .env import MRTAParallelEnv

__all__ = ["MRTAParallelEnv"]
