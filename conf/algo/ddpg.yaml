# @package _global_
# DDPG as gym-duckietown's baseline runs it (the paper's section 3.2).
# This file sets the algo node and the replay size that goes with it.
algo:
  _target_: driving.agents.ddpg.DDPGAgent
  # Filled in by the workspace from the env's spaces.
  obs_shape: ???
  obs_kind: ???
  action_low: ???
  action_high: ???
  device: ${device}
  actor_lr: 1.0e-4
  critic_lr: 1.0e-3
  # Polyak rate of the target networks.
  tau: 0.005
  # The TD discount (named so to keep it apart from the reward's gamma).
  discount: 0.99
  # Std of the Gaussian exploration noise, in normalised action units.
  exploration_noise: 0.1
  batch_size: 64
  # One CNN for actor and critic (the critic trains it); false: the paper's separate CNNs.
  shared_encoder: false
  # Dropout between the CNN and the heads (pixels only).
  dropout: 0.5
  # The paper's modified critic: a fully connected layer of action_hidden on the action.
  modified_critic: false
  action_hidden: 64
  # MLP widths for vector observations (null: the paper's 400-300).
  vector_hidden: null
  # bf16 autocast (CPU with AMX, or GPU) and channels_last convolutions.
  bf16: false
  channels_last: false

replay:
  capacity: 10000
