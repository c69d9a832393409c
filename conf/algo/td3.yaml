# @package _global_
# TD3 (the paper's section 3.4): DDPG's networks with twin critics, target policy
# smoothing and a delayed actor.
defaults:
  - ddpg
  - _self_

algo:
  _target_: driving.agents.td3.TD3Agent
  # Std of the target policy smoothing noise and its clip, in normalised action units.
  policy_noise: 0.2
  noise_clip: 0.5
  # Actor and targets move once every policy_delay critic updates.
  policy_delay: 2
