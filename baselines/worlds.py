"""The thesis's 40 worlds, re-exported from their home, :mod:`mrta_env.worlds` (so that
``baselines.worlds.path("t12_w00")`` and ``mrta_env.worlds.path("t12_w00")`` are one
accessor)."""

from mrta_env.worlds import (
    SCENARIOS,
    SHIPPED_DIR,
    SHIPPED_SEED,
    TIERS,
    WORLDS_PER_TIER,
    find_worlds,
    generate_worlds,
    names,
    parse_world_name,
    path,
    scenario_dir,
    world_name,
)

__all__ = ["SCENARIOS", "SHIPPED_DIR", "SHIPPED_SEED", "TIERS", "WORLDS_PER_TIER", "find_worlds",
           "generate_worlds", "names", "parse_world_name", "path", "scenario_dir", "world_name"]
