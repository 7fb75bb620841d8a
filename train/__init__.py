"""Reinforcement learning for mrta: the learned allocator's training stack (stable-baselines3).

- :mod:`train.features`: the count-independent observation (own state, the ``k_tasks``
  nearest claimable tasks with their competition, the ``k_mates`` nearest teammates) and the
  slot action (0 = wait, j = claim the task in slot j - 1), mapped back to the env's action.
- :mod:`train.vec_env`: :class:`~train.vec_env.MRTAVecEnv`, an SB3 ``VecEnv`` in which every
  robot of every env copy is one sub-env (one shared policy), masks through
  ``env_method("action_masks")``, SB3 seeding, resets inside ``step_wait``; and a one-robot
  Gymnasium view for SB3's ``check_env``.
- :mod:`train.imitation`: behaviour-cloning warm start from scripted teachers.
- :mod:`train.train`, :mod:`train.callbacks`, :mod:`train.cli`: MaskablePPO training
  (``mrta train``): CSV and TensorBoard logs, validation on held-out generated worlds,
  checkpoints, resume, a wall-time budget.
- :mod:`train.plot`, :mod:`train.ship`, :mod:`train.evaluate`: the curve PNG, shipping a
  model into ``policies/models``, the grid comparison of ``train/RESULTS.md``.

Only :mod:`train.features` is imported by :mod:`policies.learned` at import time; it needs
numpy alone. Everything else needs ``pip install 'mrta[train]'`` (torch installed first).
The design choices (features, reward, teachers, why) are written up in ``train/RESULTS.md``.
"""
