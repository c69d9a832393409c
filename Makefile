# One-stop setup for a fresh headless machine (Python 3.10+).
# torch is installed first and pinned: a bare "torch" requirement would pull a
# multi-GB CUDA build where the CPU wheel is what this machine has.
# The install runs once: $(STAMP) records it, and only a change to pyproject.toml,
# constraints.txt, this Makefile, system_deps.sh or the TORCH / EXTRAS values
# below runs it again (force one with `make -B install`).
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
TORCH ?= torch==2.13.0
# The cluster extra (hydra-submitit-launcher, hydra-ray-launcher: ray is 246 MB
# and pins cloudpickle) is for sweeps past one machine; without it the two
# launcher tests skip. CI installs it (.ci/run: EXTRAS=dev,cluster).
EXTRAS ?= dev
STAMP := $(VENV)/.installed
INSTALL_KEY := $(VENV)/.install-key

.PHONY: install test drive lint benchmark clean FORCE

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

# Rewritten only when the values differ, so its time stamp moves only then.
$(INSTALL_KEY): FORCE | $(BIN)/python
	@echo "$(TORCH) [$(EXTRAS)]" | cmp -s - $@ || echo "$(TORCH) [$(EXTRAS)]" > $@

$(STAMP): pyproject.toml constraints.txt Makefile scripts/system_deps.sh $(INSTALL_KEY) | $(BIN)/python
	./scripts/system_deps.sh
	$(BIN)/pip install -q -c constraints.txt "$(TORCH)"
	$(BIN)/pip install -q -c constraints.txt -e ".[$(EXTRAS)]"
	touch $@

install: $(STAMP)

drive: install
	WANDB_MODE=$${WANDB_MODE:-offline} $(BIN)/python scripts/drive.py

test: install
	WANDB_MODE=disabled $(BIN)/python -m pytest -q

lint:
	$(BIN)/ruff check driving rewards autoencoder scripts tests

benchmark: install
	$(BIN)/python scripts/benchmark.py env

clean:
	rm -rf $(VENV) outputs multirun
