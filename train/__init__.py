"""Reinforcement learning for mrta: the learned allocator's training stack (stable-baselines3).

The top layer: may import :mod:`mrta_env`, :mod:`policies` and :mod:`baselines`; nothing
imports it but the ``mrta train`` command (lazily). Needs the ``train`` extra (torch first:
see :data:`policies.TRAIN_INSTALL_HINT`), except :mod:`train.launch`, the ``mrta`` console
script's entry point (core install), which checks that the ``baselines`` Python imports is
mrta's (OpenAI Baselines has the same import name) before it runs :mod:`baselines.cli`.

- The observation is the env's own ``observation="features"`` mode
  (:mod:`mrta_env.api.features`, count-independent: own state, the ``k_tasks`` nearest
  claimable tasks with their competition, the ``k_mates`` nearest teammates) with its slot
  action (0 = wait, j = claim the task in slot j - 1), ``agent_set="constant"``.
- :mod:`train.vec_env`: :class:`~train.vec_env.MRTAVecEnv`, an SB3 ``VecEnv`` in which every
  robot of every env copy is one sub-env (one shared policy), masks through
  ``env_method("action_masks")``, SB3 seeding, resets inside ``step_wait``. The one-robot
  Gymnasium view is :mod:`mrta_env.api.single` (``mrta/SingleRobot-v0``).
- :mod:`train.rllib`: RLlib's env wrapper and a PPO RLModule that applies the action mask
  (extra ``rllib``, a venv of its own).
- :mod:`train.imitation`: behaviour-cloning warm start from scripted teachers.
- :mod:`train.train`, :mod:`train.callbacks`, :mod:`train.progress`, :mod:`train.cli`:
  MaskablePPO training (``mrta train``): CSV and TensorBoard logs, checkpoints, resume, a
  wall-time budget, progress bars.
- :mod:`train.validation`: validation on held-out generated worlds through the evaluation
  runner of :mod:`baselines` (one episode path for the whole library).
- :mod:`train.plot`, :mod:`train.ship`: the curve PNG; shipping a model into the folder of
  shipped models (:data:`policies.learned.MODELS_DIR`).

Comparisons against the scripted allocators go through ``mrta evaluate --policies
learned,... --model PATH``. The design choices (features, reward, teachers, why) are written
up in ``train/RESULTS.md``.
"""
