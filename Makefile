# One-stop setup for a fresh headless machine (Python 3.10+).
# torch is installed first and pinned: a bare "torch" requirement would pull a
# multi-GB CUDA build where the CPU wheel is what this machine has.
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
TORCH ?= torch==2.13.0

.PHONY: install test drive lint benchmark clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

install: $(BIN)/python
	./scripts/system_deps.sh
	$(BIN)/pip install -q "$(TORCH)"
	$(BIN)/pip install -q -e ".[dev,cluster]"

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
