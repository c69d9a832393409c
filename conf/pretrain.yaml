# duckdrive pretrain pretrain.data_dir=DATA/frames
# Autoencoder pretraining as behind the encoded result: MSE, Adam at 1e-3, 3 epochs of the
# collection preset's 20,000 frames (the paper, seed 003 section 4.2: 2e-4 and 15 epochs of
# 50,000, about 6 h here: `pretrain.lr=2e-4 pretrain.epochs=15`). The best checkpoint (lowest
# validation MSE) is <run dir>/checkpoints/best.pt: pass it as obs.checkpoint to
# `duckdrive train +recipe=encoded`.
defaults:
  - logger: offline
  - _self_

seed: 0
# cpu or cuda[:N].
device: cpu

pretrain:
  # A folder written by scripts/collect_frames.py (train/ and val/ shards). Required.
  data_dir: ???
  # null: every frame of the split.
  max_train_frames: null
  max_val_frames: null
  # Table 2's encoder channels (3 -> 8 -> 16 -> 16 -> 32 -> 32).
  channels: [8, 16, 16, 32, 32]
  epochs: 3
  batch_size: 64
  lr: 1.0e-3
  # Validation runs in inference mode; larger batches are cheaper there.
  eval_batch_size: 256
  # bf16 autocast and channels_last (see scripts/benchmark.py autoencoder for whether they help).
  # channels_last measured ~3x faster for fp32 training on this CPU.
  # auto: on where the CPU or GPU runs bf16 natively (AMX, AVX512-BF16), off where it would be
  # emulated (several times slower).
  bf16: auto
  channels_last: true
  # torch.set_num_threads for this job (one: the measured default on these 2 shared cores);
  # null: leave torch's default.
  num_threads: 1
  # Flush denormal floats to zero (torch.set_flush_denormal): x86 arithmetic on them is slow,
  # and Adam's moments of often-zero activations decay into them.
  flush_denormal: true
  # Weight of an auxiliary lane-pose head on the embedding (predicts lane distance / 0.1 m,
  # sin and cos of the heading error from the shards' lane records); 0: the paper's plain
  # reconstruction. The head is dropped after pretraining (agents read the embedding).
  lane_head_weight: 0.0
  # Input normalisation inside the model (autoencoder/model.py): none (the paper) or
  # grey_world (each frame's channel means scaled to one value: a light's intensity and colour,
  # a ground tint and a camera gain cancel). Stored in the checkpoint; the env wrapper uses it.
  input_norm: none
  # What the decoder rebuilds: frame (the input itself, the paper) or canonical (the same
  # pose in the plain look, from shards collected with collect.canonical=true: the encoder must
  # map every look to one, so the embedding drops the look; validation MSE is then against the
  # canonical frames too).
  target: frame
  # After training: a linear (ridge) probe of the best encoder's embedding for lane distance
  # and heading on this many train and validation frames, R^2 logged; 0: off.
  probe_frames: 2500
  # Validation frames in each epoch's reconstruction grid (recon/epoch_001.png, ...).
  grid_frames: 16
  grid_columns: 8
  # A tqdm bar with images/s.
  progress: true

logger:
  group: autoencoder

hydra:
  run:
    dir: outputs/pretrain/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
