# JSONL in the run folder plus TensorBoard event files in tensorboard/ (the same scalars);
# needs `pip install tensorboard` (optional, not a dependency). No wandb.
wandb: false
tensorboard: true
