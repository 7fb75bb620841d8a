"""``mrta_v0``: the env under its versioned PettingZoo name, as PettingZoo's own envs are
(``from pettingzoo.butterfly import pistonball_v6``):

>>> from mrta_env import mrta_v0
>>> env = mrta_v0.parallel_env()            # the ParallelEnv (5 robots on t12_w00)
>>> aec = mrta_v0.env(max_cycles=50)        # the AEC form, with PettingZoo's wrappers
>>> raw = mrta_v0.raw_env()                 # the AEC form, unwrapped

The version in the name (``metadata["name"] == "mrta_v0"``) follows PettingZoo's rule: it is
to be raised when a change makes the episodes of one config differ (observations, rewards,
dynamics), so that results recorded under one name stay comparable (``CHANGELOG.md``).
Each function takes ``render_mode`` and any :class:`mrta_env.EnvConfig` key
(``max_cycles``, ``num_robots``, ``task_file``, ...); with none, the default world of
:data:`mrta_env.api.env.DEFAULT_WORLD`.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.env import AECEnv
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from .api.env import MRTAParallelEnv

__all__ = ["env", "parallel_env", "raw_env"]


def parallel_env(render_mode: str | None = None, **config: Any) -> MRTAParallelEnv:
    """The ParallelEnv; ``config`` takes any :class:`~mrta_env.EnvConfig` key (see its
    docstring), none for the default world."""
    return MRTAParallelEnv(render_mode=render_mode, **config)


def raw_env(render_mode: str | None = None, **config: Any) -> AECEnv:
    """The AEC form of :func:`parallel_env` as PettingZoo's ``parallel_to_aec`` builds it,
    without the order-enforcing wrapper (the robots act in index order; one AEC cycle is
    one decision step of the ParallelEnv)."""
    return parallel_to_aec_wrapper(parallel_env(render_mode=render_mode, **config))


def env(render_mode: str | None = None, **config: Any) -> AECEnv:
    """The AEC form of :func:`parallel_env`: :func:`raw_env` in PettingZoo's
    ``OrderEnforcingWrapper`` (an error for stepping before reset, and the like), what
    ``pettingzoo.utils.conversions.parallel_to_aec`` returns."""
    return OrderEnforcingWrapper(raw_env(render_mode=render_mode, **config))
