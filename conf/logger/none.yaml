# JSONL in the run folder only.
wandb: false
