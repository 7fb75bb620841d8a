"""Baseline evaluation: the thesis's experiment grid (4.3) and its metrics and figures (4.4),
and the ``mrta`` command line.

The layer above :mod:`policies`: may import :mod:`mrta_env` and :mod:`policies`; never
:mod:`train` (the ``mrta train`` command imports it lazily, inside :mod:`baselines.cli`).

| module | holds |
|--------|-------|
| ``grid`` | grid and run specifications, seeds, keys, the code fingerprint |
| ``runner`` | one episode per run, in parallel (process pool or Ray), resumable |
| ``results`` | the row schema, atomic shards, ``runs.csv`` / ``robots.csv`` |
| ``summary``, ``versus``, ``figures`` | tables and the thesis's figures |
| ``stats`` | per-world values, 95% bootstrap intervals, the tests behind the verdicts |
| ``styles`` | each allocator's label, legend text, colour and marker (the one lookup point) |
| ``claims``, ``explain``, ``report`` | the report: claims of 4.4, verdicts, diagnostics |
| ``axes_report``, ``gap_report`` | report sections: scenario axes, optimality gap |
| ``report_tables`` | the table helpers those sections share |
| ``evaluate`` | the pipeline: run, then write every output |
| ``episode`` | one episode of a named allocator, optionally rendered (``mrta run``) |
| ``worlds`` | the shipped worlds (re-exported from :mod:`mrta_env.worlds`) |
| ``cli``, ``cli_eval``, ``cli_types`` | the ``mrta`` command line |

The import name ``baselines`` is also OpenAI Baselines': the two cannot share an
environment. :data:`MRTA_PACKAGE` marks this package as mrta's, and the ``mrta`` command
(:mod:`train.launch`) checks it first, so that it fails with a message that says so.
"""

MRTA_PACKAGE = "mrta"  # marks this `baselines` as mrta's (OpenAI Baselines has the same name)
