# mrta: the two commands of the README, plus benchmarks and lint.
#   make run    - the main job (small defaults)
#   make test   - the test suite
# Each creates .venv when missing and installs what it needs, idempotently.

PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip --disable-pip-version-check
# torch is pinned and installed before the `train` extra: on the project machines this pin is a
# CPU build from local disk; any other route pulls a multi-GB CUDA build.
TORCH ?= torch==2.13.0
export SDL_VIDEODRIVER ?= dummy
export MPLBACKEND ?= Agg

.PHONY: run test test-all bench lint clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

# core + evaluation + video: what `make run` needs (no torch)
$(VENV)/.core: pyproject.toml | $(PY)
	$(PIP) install -q -e '.[eval,video]'
	touch $@

# everything the tests need: torch first, then the train extra and dev tools
$(VENV)/.full: pyproject.toml | $(PY)
	$(PIP) install -q '$(TORCH)'
	$(PIP) install -q -e '.[eval,video,train,ray,dev,optimal]'
	touch $(VENV)/.core $@

# the small grid (5 allocators x robots 5,10 x tasks 6,12 x 2 worlds = 40 runs); prints the
# summary table and where the report and figures are. Resumable: rerun after an interrupt.
run: $(VENV)/.core
	$(VENV)/bin/mrta evaluate --grid small --jobs 2 --out out/eval-small

test: $(VENV)/.full
	$(PY) -m pytest -q -n 2

test-all: $(VENV)/.full
	$(PY) -m pytest -q -n 2 -m ''

bench: $(VENV)/.core
	$(VENV)/bin/mrta bench env
	$(VENV)/bin/mrta bench allocators

lint: $(VENV)/.full
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache
