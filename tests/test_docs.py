"""The documentation: the README's examples and the tutorial run as written from a folder
outside the repository and print no warning; every generated table agrees with what it is
generated from (the code, the registry, the shipped results); the README's key results are
the shipped CSV's; the site builds with warnings as errors (``mkdocs build --strict``)."""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import mrta_env
import policies
from mrta_env.api.features import FEATURE_OWN_NAMES
from mrta_env.api.observations import MATE_FEATURES, TASK_FEATURES

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
TUTORIAL = DOCS / "tutorial.md"
EXAMPLE = re.compile(r"<!-- example: ([\w-]+) -->\s*```python\n(.*?)```", re.DOTALL)
PYTHON_BLOCK = re.compile(r"```python\n(.*?)```", re.DOTALL)
# examples that tests/integrations/ runs (they need the torchrl, supersuit or rllib extras)
INTEGRATIONS = {"gymnasium", "torchrl", "supersuit", "rllib"}
# pages whose Python blocks their own tests run (tests/policies/test_adding_an_allocator.py,
# tests/mrta_env/test_adding_a_motion_model.py: the worked example, from the guide's text)
GUIDES = {"adding-an-allocator.md", "adding-a-motion-model.md"}


def _hooks():
    """``docs/hooks.py``, the MkDocs hook that generates the tables."""
    spec = importlib.util.spec_from_file_location("mrta_docs_hooks", DOCS / "hooks.py")
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(module)
    return module


hooks = _hooks()


def _examples(path: Path) -> dict[str, str]:
    return dict(EXAMPLE.findall(path.read_text(encoding="utf-8")))


def _run_elsewhere(code: str, folder: Path, timeout: int = 600) -> subprocess.CompletedProcess:
    """``code`` in a fresh Python from ``folder`` (outside the repository), as a user who
    types ``python example.py`` would run it: no display and no ``SDL_VIDEODRIVER`` (the
    suite's own setting removed), Python's default warning filters."""
    (folder / "example.py").write_text(code, encoding="utf-8")
    env = {k: v for k, v in os.environ.items()
           if k not in ("SDL_VIDEODRIVER", "DISPLAY", "WAYLAND_DISPLAY", "PYTHONWARNINGS",
                        "PYTHONPATH")}
    return subprocess.run([sys.executable, "example.py"], cwd=folder, env=env,
                          capture_output=True, text=True, timeout=timeout)


def _doc_examples() -> list[tuple[str, str, str]]:
    """(page, name, code) of every marked example of the README and docs/ that this module
    runs (the integration ones run in tests/integrations/)."""
    out = []
    for page in [README, *sorted(DOCS.glob("*.md"))]:
        for name, code in _examples(page).items():
            if name not in INTEGRATIONS:
                out.append((page.name, name, code))
    return out


# ----------------------------------------------------------------- runnable as written
@pytest.mark.parametrize("page, name, code", _doc_examples(),
                         ids=[f"{p}:{n}" for p, n, _ in _doc_examples()])
def test_examples_run_as_written_elsewhere_without_warnings(tmp_path, page, name, code):
    ran = _run_elsewhere(code, tmp_path)
    assert ran.returncode == 0, ran.stderr[-3000:]
    assert ran.stdout.strip(), f"{page}:{name} printed nothing"
    assert ran.stderr == "", f"{page}:{name} wrote to stderr:\n{ran.stderr[-3000:]}"


def test_the_readme_examples_are_the_ones_documented():
    names = set(_examples(README))
    assert {"env", "allocators-readme"} <= names
    assert not names & INTEGRATIONS  # those live in docs/integrations.md


def test_the_tutorial_runs_as_written_from_a_folder_outside_the_repo(tmp_path):
    blocks = PYTHON_BLOCK.findall(TUTORIAL.read_text(encoding="utf-8"))
    assert len(blocks) >= 5
    ran = _run_elsewhere("\n".join(blocks), tmp_path)
    assert ran.returncode == 0, ran.stderr[-3000:]
    assert ran.stderr == "", ran.stderr[-3000:]
    lines = ran.stdout.splitlines()
    assert lines[0] == str([f"corobot_{i}" for i in range(5)])  # the default world's team
    assert any(line.startswith("4 runs; summary in tutorial-grid/summary.md") for line in lines)
    assert (tmp_path / "tutorial-grid" / "report.md").is_file()


def test_every_python_block_of_the_docs_is_run_by_some_test():
    """A Python block is an example some test runs: marked (this module or
    tests/integrations/), the tutorial's, or a guide's worked example."""
    unmarked = []
    for page in [README, *sorted(DOCS.glob("*.md"))]:
        if page == TUTORIAL or page.name in GUIDES:
            continue
        text = page.read_text(encoding="utf-8")
        if len(PYTHON_BLOCK.findall(text)) != len(EXAMPLE.findall(text)):
            unmarked.append(page.name)
    assert not unmarked, f"Python blocks without an example marker in {unmarked}"


# ----------------------------------------------------------------- the README
def test_the_readme_is_a_short_front_page():
    text = README.read_text(encoding="utf-8")
    lines = text.splitlines()
    assert len(lines) <= 300
    assert max(len(line) for line in lines) <= 200
    assert "December" not in text  # history is in CHANGELOG.md
    for heading in ("## The two commands", "## Install", "## The environment in ten lines",
                    "## Documentation", "## Key results", "## Citation"):
        assert heading in text
    assert "OpenAI Baselines" in text  # the baselines name note


def test_the_readmes_links_resolve():
    text = README.read_text(encoding="utf-8")
    for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", text):
        assert (ROOT / target).is_file(), target


def test_the_readmes_key_results_are_the_shipped_csvs():
    block = hooks.README_BLOCK.search(README.read_text(encoding="utf-8"))
    assert block is not None
    assert block.group(2).strip() == hooks.readme_results().strip()


def test_the_readmes_scale_table_is_the_shipped_scale_rows():
    block = hooks.README_SCALE.search(README.read_text(encoding="utf-8"))
    assert block is not None
    assert block.group(2).strip() == hooks.readme_scale().strip()


def test_the_results_prose_names_the_shipped_rows_fingerprint():
    """The analysis on the results page and the README's conditions were written for one set
    of rows: replacing the CSV makes this fail until they are read again."""
    fingerprint = json.loads(hooks.RESULTS_CONFIG.read_text())["code_fingerprint"]
    assert f"## Analysis (rows of fingerprint `{fingerprint}`)" in \
        (DOCS / "results.md").read_text(encoding="utf-8")
    assert f"`{fingerprint}`" in README.read_text(encoding="utf-8")
    rows = hooks.load_runs()
    assert len(rows) == 3200 and not any(r["error"] for r in rows)


# ----------------------------------------------------------------- generated tables
def test_every_marker_of_the_docs_is_known_and_expands():
    for page in sorted(DOCS.glob("*.md")):
        text = page.read_text(encoding="utf-8")
        for name, args in hooks.MARKER.findall(text):
            out = hooks.generate(name, *args.split())
            assert out.strip(), f"{page.name}: {name}{args} is empty"
        assert "<!-- mrta:" not in hooks.expand(text)
    with pytest.raises(KeyError, match="unknown docs marker 'nope'"):
        hooks.generate("nope")


def test_the_observation_table_is_the_envs_layout():
    env = mrta_env.parallel_env()
    layout = env.observation_layout
    table = hooks.generate("observations")
    own_rows = [r for r in table.splitlines()[2:] if "slot" not in r]
    assert "``ir_0`` .. ``ir_3``" in table  # four IR sensors in one row
    assert len(own_rows) == len(layout["own"]) - 3
    for name in (*layout["own"][:6], *layout["own"][10:]):
        assert f"``{name}``" in table
    for name in (*TASK_FEATURES, *MATE_FEATURES):
        assert f"``{name}``" in table
    assert f"| {len(layout['own'])} + 9 j + 0 |" in table
    assert len(layout["own"]) + 9 * env.max_tasks + 4 * 4 == layout["size"]


def test_the_feature_table_is_the_features_layout():
    table = hooks.generate("features")
    assert all(f"own: ``{name}``" in table for name in FEATURE_OWN_NAMES)
    assert "| 64 + 6 k + 0 |" in table  # 10 + 9 * 6: the first teammate slot
    assert mrta_env.FeatureConfig().size == 82


def test_the_reward_and_config_tables_follow_the_config():
    rewards = hooks.generate("rewards")
    for term, weight in mrta_env.RewardConfig().__dict__.items():
        assert f"``{term}``" in rewards and f"| {weight:+g} |" in rewards
    keys = hooks.generate("config", "EnvConfig")
    assert "| ``max_cycles`` | ``int | None`` | ``None`` |" in keys
    assert "| ``invalid_action`` | ``str`` | ``'ignore'`` |" in keys


def test_the_env_docstring_holds_the_generated_tables():
    doc = mrta_env.MRTAParallelEnv.__doc__
    assert "{{" not in doc
    for table in ("actions", "observations", "features", "rewards"):
        first_row = hooks.generate(table).splitlines()[2]
        assert first_row in doc


def test_the_allocator_page_lists_every_registered_allocator():
    table = hooks.generate("allocators")
    docs = hooks.generate("allocator-docs")
    for spec in policies.specs():
        row = next(r for r in table.splitlines() if r.startswith(f"| ``{spec.name}`` |"))
        assert f"| {spec.style.label} |" in row and f"| {spec.retire} |" in row
        assert ("| yes |" if spec.distributed else "| ideal only |") in row
        assert f"::: {spec.build.__module__}" in docs
    messages = hooks.generate("allocator-messages")
    assert "| ``BID`` | task: uint16, value: float32 |" in messages
    assert "| ``PLAN`` | robot: uint16, tasks: uint16[] |" in messages


def test_the_results_tables_are_computed_from_the_rows():
    physics = hooks.generate("results", "physics")
    assert "| 5 x 6 | 132.3 | 142.6 | 138.2 | 123.9 | 126.1 | 96.6 | H 123.9 | +22.0% |" in \
        physics
    rows = [r for r in hooks.load_runs() if r["motion"] == "physics"
            and r["allocator"] == "lookahead" and r["robots"] == "5" and r["tasks"] == "6"]
    mean = sum(float(r["completion_time"]) for r in rows) / len(rows)
    assert len(rows) == 10 and f"{mean:.1f}" == "96.6"
    kinematic = hooks.generate("results", "kinematic")
    assert "gap to the env rule" in kinematic and "(opt)" in kinematic


def test_no_install_hint_says_from_the_clone():
    """A wheel install has no clone: hints give the packages and extras."""
    bad = [f"{p.relative_to(ROOT)}" for pkg in ("mrta_env", "policies", "baselines", "train")
           for p in (ROOT / pkg).rglob("*.py") if "from the clone" in p.read_text("utf-8")]
    assert not bad, bad


# ----------------------------------------------------------------- the site
def test_the_site_builds_with_warnings_as_errors(tmp_path):
    pytest.importorskip("mkdocs", reason="the docs extra: pip install -e '.[docs]'")
    pytest.importorskip("mkdocstrings")
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    built = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict",
                            "--site-dir", str(site)], cwd=ROOT, env=env,
                           capture_output=True, text=True, timeout=600)
    assert built.returncode == 0, built.stdout[-3000:] + built.stderr[-3000:]
    page = (site / "env" / "index.html").read_text(encoding="utf-8")
    assert "own GPS position x" in page and "{{" not in page  # the docstring's tables
    assert ":class:" not in page
    results = (site / "results" / "index.html").read_text(encoding="utf-8")
    assert "12 of 16 points (physics)" in results
    allocators = (site / "allocators" / "index.html").read_text(encoding="utf-8")
    assert all(spec.name in allocators for spec in policies.specs())
