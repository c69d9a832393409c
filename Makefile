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

.PHONY: install test drive agent agents encoded general heldout heldout_general lint benchmark clean FORCE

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

# A driving agent from nothing on 2 CPU cores: TD3 on the lane pose (the default run, 10,000
# steps), its 20 seeded evaluation episodes and an mp4/GIF of the best checkpoint.
SEED ?= 0
AGENT ?= outputs/agent/seed$(SEED)
DUCK := WANDB_MODE=$${WANDB_MODE:-offline} $(BIN)/duckdrive
agent: install
	$(DUCK) train seed=$(SEED) train.total_steps=10000 train.resume=true hydra.run.dir=$(AGENT)/td3
	$(DUCK) evaluate run=$(AGENT)/td3 episodes=20 out=$(AGENT)/eval
	$(DUCK) render checkpoint=$(AGENT)/td3 episodes=1 out=$(AGENT)/video

# The encoded headline row from nothing: 20,000 frames (30 % expert segments), the autoencoder
# (3 epochs), TD3 on its frozen 480-dim embeddings, 20 seeded evaluation episodes, a video.
# Every stage resumes: collection at its first missing shard, pretraining is skipped once it
# wrote probe.json (a stopped pretraining starts over), training continues its latest.pt.
# FRAMES=5000: the fast path (docs/results/encoded_fast), five shards of FRAMES / 5 (the fifth
# is the validation split), into outputs/encoded5000/seed$(SEED).
FRAMES ?=
ENCODED ?= outputs/encoded$(FRAMES)/seed$(SEED)
encoded: install
	$(DUCK) collect collect.out_dir=$(ENCODED)/frames seed=$(SEED) \
	    $(if $(FRAMES),collect.total_frames=$(FRAMES) collect.shard_size=$(shell expr $(FRAMES) / 5))
	test -f $(ENCODED)/autoencoder/probe.json || $(DUCK) pretrain seed=$(SEED) \
	    pretrain.data_dir=$(ENCODED)/frames hydra.run.dir=$(ENCODED)/autoencoder
	$(DUCK) train +recipe=encoded seed=$(SEED) train.resume=true hydra.run.dir=$(ENCODED)/td3 \
	    obs.checkpoint=$(ENCODED)/autoencoder/checkpoints/best.pt
	$(DUCK) evaluate run=$(ENCODED)/td3 episodes=20 out=$(ENCODED)/eval
	$(DUCK) render checkpoint=$(ENCODED)/td3 episodes=1 out=$(ENCODED)/video

# An encoded agent for any Duckietown (docs/results/heldout_general): 10,000 frames from
# large_loop and nine train-split maps with a new random look every segment, each pose also
# rendered in the plain look; an autoencoder that rebuilds the plain-look frame from the
# random-look one (TARGET=canonical) with a lane-pose head (LANE); TD3 with a new train-split
# map and look at every reset, evaluated during training on large_loop. Resumes as
# `make encoded` does; into outputs/general/seed$(SEED). The report's other rows:
# TARGET=frame LANE=0 (encoded_general), LANE=0 (canonical); NORM=grey_world and
# ACT='$${env.randomize_actuation}' are the two levers its notes found to hurt.
GENERAL ?= outputs/general/seed$(SEED)
GENERAL_MAPS := [large_loop,train:1,train:2,train:3,train:4,train:5,train:6,train:7,train:8,train:9]
TARGET ?= canonical
LANE ?= 0.1
NORM ?= none
ACT ?=
general: install
	$(DUCK) collect collect.out_dir=$(GENERAL)/frames seed=$(SEED) collect.total_frames=10000 \
	    collect.shard_size=2000 'collect.maps=$(GENERAL_MAPS)' env.kwargs.randomize.enabled=true \
	    collect.reset_every_segment=true $(if $(filter canonical,$(TARGET)),collect.canonical=true)
	test -f $(GENERAL)/autoencoder/probe.json || $(DUCK) pretrain seed=$(SEED) \
	    pretrain.data_dir=$(GENERAL)/frames pretrain.target=$(TARGET) pretrain.lane_head_weight=$(LANE) \
	    pretrain.input_norm=$(NORM) hydra.run.dir=$(GENERAL)/autoencoder
	$(DUCK) train +recipe=encoded seed=$(SEED) train.resume=true hydra.run.dir=$(GENERAL)/td3 \
	    obs.checkpoint=$(GENERAL)/autoencoder/checkpoints/best.pt 'env.kwargs.map={split:train}' \
	    env.kwargs.randomize.enabled=true $(if $(ACT),'env.kwargs.actuation=$(ACT)') \
	    '+eval.env_kwargs.map=large_loop'

# Seeds of `make general` and of its two ablations, then the held-out suite over them with the
# appearance knobs one at a time, 2 episodes per condition (an encoded episode renders every
# frame: about 10 min per run here).
GENERAL_SEEDS ?= 0 1
ABLATION_SEEDS ?= 0 1 2
GENERAL_RUNS = $(call commas,$(foreach s,$(2),outputs/$(1)/seed$(s)/td3))
heldout_general: install
	for s in $(ABLATION_SEEDS); do $(MAKE) --no-print-directory general SEED=$$s \
	    GENERAL=outputs/encoded_general/seed$$s TARGET=frame LANE=0 || exit 1; done
	for s in $(GENERAL_SEEDS); do \
	    $(MAKE) --no-print-directory general SEED=$$s GENERAL=outputs/canonical/seed$$s LANE=0 || exit 1; \
	    $(MAKE) --no-print-directory general SEED=$$s GENERAL=outputs/canonical_lane/seed$$s || exit 1; done
	$(DUCK) evaluate suite=heldout suites.heldout.episodes=2 suites.heldout.appearance_knobs=true \
	    out=docs/results/heldout_general 'runs={encoded_general:[$(call GENERAL_RUNS,encoded_general,$(ABLATION_SEEDS))],canonical:[$(call GENERAL_RUNS,canonical,$(GENERAL_SEEDS))],canonical_lane:[$(call GENERAL_RUNS,canonical_lane,$(GENERAL_SEEDS))]}'

# Seeds of `make agent`: the time to a first clean lap across seeds (docs/results/agents).
SEEDS ?= 0 1 2 3 4
agents: install
	for s in $(SEEDS); do $(MAKE) --no-print-directory agent SEED=$$s || exit 1; done

# The held-out suite (docs/results/heldout): TD3 on the lane pose trained on the generated
# train split (a new map every episode, evaluated on large_loop), 20,000 steps per seed, then
# the suite over them and the large_loop agents of `make agents`, 5 episodes per condition.
HELDOUT ?= outputs/heldout
comma := ,
empty :=
space := $(empty) $(empty)
commas = $(subst $(space),$(comma),$(strip $(1)))
heldout: install
	for s in $(SEEDS); do $(DUCK) train seed=$$s train.total_steps=20000 train.resume=true \
	    'env.kwargs.map={split:train}' '+eval.env_kwargs.map=large_loop' \
	    hydra.run.dir=$(HELDOUT)/train_split/seed$$s || exit 1; done
	$(DUCK) evaluate suite=heldout suites.heldout.episodes=5 out=docs/results/heldout \
	    'runs={large_loop:[$(call commas,$(foreach s,$(SEEDS),outputs/agent/seed$(s)/td3))],train_split:[$(call commas,$(foreach s,$(SEEDS),$(HELDOUT)/train_split/seed$(s)))]}'

test: install
	WANDB_MODE=disabled $(BIN)/python -m pytest -q

lint:
	$(BIN)/ruff check driving rewards autoencoder scripts tests

benchmark: install
	$(BIN)/python scripts/benchmark.py env

clean:
	rm -rf $(VENV) outputs multirun
