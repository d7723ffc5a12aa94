# The two commands a newcomer needs: `make demo` (the main job) and `make test`.
# Both create .venv and install everything on first use; later runs reuse it.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.mjnav-installed
export MUJOCO_GL ?= egl
SUDO   := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: setup demo test test-all fuzz soak viewer-check lint format train bench clean

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q torch==2.13.0
	$(BIN)/python -m pip install -q -e '.[all]'
	@touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)  ## the main job: scenes, reference agents, Rerun recordings, a short training run
	$(BIN)/mjnav demo --out runs/demo

test: $(STAMP)  ## the test suite (slow tests excluded; `make test-all` runs them too)
	$(BIN)/python -m pytest -q

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -m ""

fuzz: $(STAMP)  ## the env fuzzed against its invariants for hours (Hypothesis' long profile)
	HYPOTHESIS_PROFILE=long $(BIN)/python -m pytest -q tests/mjnav/test_env_fuzz.py

soak: $(STAMP)  ## 50 SIGKILLs each of training, mjnav record, the dataset writer; 10 000 episodes
	MJNAV_KILLS=50 $(BIN)/python -m pytest -q -s -p no:cacheprovider --basetemp=runs/soak/kills \
	  tests/agents/crest/rl/test_faults.py -k sigkill
	MJNAV_KILLS=50 $(BIN)/python -m pytest -q -s -p no:cacheprovider --basetemp=runs/soak/record \
	  tests/mjnav/commands/test_record_command.py -k sigkills
	MJNAV_KILLS=50 $(BIN)/python -m pytest -q -s -p no:cacheprovider --basetemp=runs/soak/dataset \
	  tests/agents/crest/perception/test_dataset_kills.py
	$(BIN)/python tests/proofs/soak.py --episodes 10000 --json runs/soak/soak.json

viewer-check: $(STAMP)  ## the real Rerun viewer (headless) opens an episode and a training run
	@command -v Xvfb >/dev/null && ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || { \
	  echo "installing xvfb and mesa-vulkan-drivers (the headless viewer's display and Vulkan)"; \
	  $(SUDO) apt-get update -qq && \
	  $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq xvfb mesa-vulkan-drivers; }
	$(BIN)/python -m pytest -q -m slow tests/viz/test_viewer.py

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(STAMP)
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

train: $(STAMP)  ## CResT, quick preset (agents/crest/README.md; docs/results.md)
	$(BIN)/mjnav train --preset quick --variant crest --out runs/quick-crest

bench: $(STAMP)  ## env speed vs the raw renderer and Miniworld (docs/performance.md)
	$(BIN)/python -m pip install -q 'miniworld>=2.1'
	$(BIN)/mjnav bench --json runs/bench.json

clean:
	rm -rf runs build dist *.egg-info
