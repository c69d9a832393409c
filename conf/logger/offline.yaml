# JSONL in the run folder, and wandb. WANDB_MODE from the environment wins over mode.
wandb: true
mode: offline
project: duckdrive
entity: null
group: null
name: null
tags: []
