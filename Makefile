# uavmulti — two commands on a fresh machine: `make run` and `make test`.
PYTHON ?= python3.11
VENV ?= .venv
# The CPU build of torch, the version the suite is tested with (pyproject.toml has the floor).
# Where PyPI's torch is the CUDA build (Linux, about 6 GB with its libraries), take it from
# PyTorch's CPU wheel index: `make setup TORCH_INDEX=https://download.pytorch.org/whl/cpu`.
TORCH_SPEC ?= torch==2.13.0
TORCH_INDEX ?=
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# The suite's test files spread over this many processes (pytest-xdist, one file per process at a
# time, so a module's fixtures are built once); TEST_WORKERS=0 runs every test in one process.
TEST_WORKERS ?= 2
PYTEST := $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile

.PHONY: run test test-fast lint format bench mutate clean setup

setup: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q "$(TORCH_SPEC)" $(if $(TORCH_INDEX),--index-url "$(TORCH_INDEX)")
	# the extras may not pull another torch (BenchMARL's TorchRL would take the CUDA build)
	echo "$(TORCH_SPEC)" > $(VENV)/torch-constraint.txt
	$(PY) -m pip install -q -c $(VENV)/torch-constraint.txt -e ".[dev,ray,marl,maskable]"
	touch $(STAMP)

# The main job: train DQN on the default scenario beside the greedy and random baselines,
# then write the report and figures (prints where they are).
run: $(STAMP)
	$(PY) train/single_uav.py

# The whole suite (what CI runs): every test, the slow ones (training, scripts end to end) too.
test: $(STAMP)
	$(PYTEST)

# While editing: everything but the tests marked slow.
test-fast: $(STAMP)
	$(PYTEST) -m "not slow"

lint: $(STAMP)
	$(VENV)/bin/ruff check uavmulti tests train benchmarks
	$(VENV)/bin/ruff format --check uavmulti tests train benchmarks docs README.md

format: $(STAMP)
	$(VENV)/bin/ruff format uavmulti tests train benchmarks docs README.md
	$(VENV)/bin/ruff check --fix uavmulti tests train benchmarks

bench: $(STAMP)
	$(PY) benchmarks/env_throughput.py

# Mutation testing of the modules whose numbers users report (benchmarks/README.md): a
# deterministic sample of mutants, each run against the fast tests that reach it.
mutate: $(STAMP)
	$(PY) -m pip install -q -e ".[mutation]"
	$(PY) benchmarks/mutate.py --sample 200 --seed 0

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis
