# mrta: the two commands of the README, plus benchmarks and lint.
#   make run        - the main job (small defaults)
#   make test       - the test suite (the TorchRL and SuperSuit integrations, the wheel check
#                     and the documentation's strict build included: tests/test_docs.py)
#   make docs       - the documentation site in site/ (mkdocs build --strict)
#   make test-rllib - the RLlib integration, in .venv-rllib (ray[rllib] pins gymnasium 1.2.2)
# Each creates its venv when missing and installs what it needs, idempotently.

PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip --disable-pip-version-check
# torch is pinned and installed before the `train` extra: on the project machines this pin is a
# CPU build from local disk; any other route pulls a multi-GB CUDA build.
TORCH ?= torch==2.13.0
export SDL_VIDEODRIVER ?= dummy
export MPLBACKEND ?= Agg
# mkdocs-material prints a banner about MkDocs 2 on every build unless this is set
export NO_MKDOCS_2_WARNING ?= 1

RLLIB_VENV ?= .venv-rllib

.PHONY: run test test-all test-rllib bench lint wheel docs clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

# core + evaluation + video: what `make run` needs (no torch)
$(VENV)/.core: pyproject.toml | $(PY)
	$(PIP) install -q -e '.[eval,video]'
	touch $@

# the documentation tools (mkdocs, material, mkdocstrings) beside the core
$(VENV)/.docs: pyproject.toml | $(PY)
	$(PIP) install -q -e '.[docs]'
	touch $@

# everything the tests need: torch first, then the extras that use it (they find it installed
# and leave it alone), the integrations, the docs tools and the dev tools
$(VENV)/.full: pyproject.toml | $(PY)
	$(PIP) install -q '$(TORCH)'
	$(PIP) install -q -e '.[eval,video,train,ray,torchrl,supersuit,dev,optimal,docs]'
	touch $(VENV)/.core $(VENV)/.docs $@

# RLlib in a venv of its own: torch first, then ray[rllib] (which moves gymnasium to 1.2.2)
$(RLLIB_VENV)/.rllib: pyproject.toml
	$(PYTHON) -m venv $(RLLIB_VENV)
	$(RLLIB_VENV)/bin/python -m pip --disable-pip-version-check install -q --upgrade pip
	$(RLLIB_VENV)/bin/python -m pip --disable-pip-version-check install -q '$(TORCH)'
	$(RLLIB_VENV)/bin/python -m pip --disable-pip-version-check install -q -e '.[rllib,dev]'
	touch $@

# the small grid (5 allocators x robots 5,10 x tasks 6,12 x 2 worlds = 40 runs); prints the
# summary table and where the report and figures are. Resumable: rerun after an interrupt.
run: $(VENV)/.core
	$(VENV)/bin/mrta evaluate --grid small --jobs 2 --out out/eval-small

test: $(VENV)/.full
	$(PY) -m pytest -q -n 2

test-all: $(VENV)/.full
	$(PY) -m pytest -q -n 2 -m ''

test-rllib: $(RLLIB_VENV)/.rllib
	$(RLLIB_VENV)/bin/python -m pytest -q -m slow tests/integrations/test_rllib.py

# the documentation site in site/; warnings (a broken link, anchor or reference) are errors.
# The tables are generated at build time (docs/hooks.py). make test builds it too.
docs: $(VENV)/.docs
	$(VENV)/bin/mkdocs build --strict

# the wheel and sdist in dist/ (tests/test_wheel.py installs the wheel into a fresh venv)
wheel: $(VENV)/.full
	$(PY) -m build --no-isolation --outdir dist .

bench: $(VENV)/.core
	$(VENV)/bin/mrta bench env
	$(VENV)/bin/mrta bench motion
	$(VENV)/bin/mrta bench coordination
	$(VENV)/bin/mrta bench allocators

lint: $(VENV)/.full
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) $(RLLIB_VENV) build dist site *.egg-info .pytest_cache .ruff_cache
