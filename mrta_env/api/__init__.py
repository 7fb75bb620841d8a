"""The PettingZoo layer over :mod:`mrta_env.sim`: the ParallelEnv, its spaces and
observations, rewards, metrics, and the count-independent observation features.

May import gymnasium, PettingZoo, :mod:`mrta_env.config` and :mod:`mrta_env.sim`; never
:mod:`policies`, :mod:`baselines` or :mod:`train`. Rendering is imported lazily from
:mod:`mrta_env.render`.

| module | holds |
|--------|-------|
| ``env`` | :class:`MRTAParallelEnv` (its docstring is the manual) |
| ``observations`` | the flat per-robot observation vectors and their bounds |
| ``features`` | the fixed-size features that do not depend on team or task count |
| ``rewards`` | the named team-reward terms |
| ``metrics`` | episode, per-robot and per-task metrics (thesis 4.4) |
"""

from .env import MRTAParallelEnv

__all__ = ["MRTAParallelEnv"]
